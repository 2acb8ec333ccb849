"""The compiled driver (issue 36, `wlcli.problems.compiled`) against the Python loops it stands in for:
on Ant World, every method it covers learns the same tables and scores the same episodes, to the bit;
the problem's kernels are checked before any work, and a kernel's value out of bounds stops it."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding
from numba import njit

from wlcli.problems import ant_kernels, compiled, core
from wlcli.problems.ant import ANT
from wlcli.problems.core import Agent, Problem, ProblemError, StepKernels, evaluate, learn

SMALL = dataclasses.replace(ANT, q_steps=700, w_steps=300)
"""Learning crosses the env's 500-step TimeLimit (a reset mid-phase); so do the first scorings' episodes."""


def _no_python_env(monkeypatch):
    """Make the Python loops' env unbuildable: a run that still works took the compiled driver."""

    def refuse(*args, **kwargs):
        raise AssertionError("the Python loop ran")

    monkeypatch.setattr(core, "_Env", refuse)


def test_seed_into_starts_where_numpy_and_gymnasium_seeding_start():
    rng = np.zeros(ant_kernels.RNG_SIZE, np.uint64)
    words = [0, 1, 2**31, 2**32 - 1, *np.random.default_rng(0).integers(0, 2**32, 300).tolist()]
    for word in words:
        ant_kernels.seed_into(rng, word)
        assert (rng == ant_kernels.new_rng(word)).all(), word
        assert (rng == ant_kernels.rng_from(seeding.np_random(word)[0])).all(), word
        assert ant_kernels.random(rng) == np.random.default_rng(word).random()


@pytest.mark.parametrize("method", compiled.COVERED)
def test_both_drivers_learn_the_same_tables_and_score_the_same_episodes(method, monkeypatch):
    for seed in (1, 2, 7):
        py = learn(SMALL, method, seed=seed, driver="python")
        scored_py = [evaluate(SMALL, py, seed=seed + 10, episodes=3, max_steps=510, driver="python"),
                     evaluate(SMALL, py, seed=seed + 20, episodes=2, max_steps=40, driver="python")]  # fmt: skip
        with monkeypatch.context() as m:
            _no_python_env(m)
            fast = learn(SMALL, method, seed=seed)  # auto: the compiled driver covers it
            scored = [evaluate(SMALL, fast, seed=seed + 10, episodes=3, max_steps=510),
                      evaluate(SMALL, fast, seed=seed + 20, episodes=2, max_steps=40)]  # fmt: skip
        assert (fast.steps, fast.updates) == (py.steps, py.updates)
        for a, b in zip(fast.q + fast.w, py.q + py.w, strict=True):
            assert a.tobytes() == b.tobytes()
        assert scored == scored_py
        assert scored[0]["steps"] == 3 * 500 and scored[1]["steps"] == 2 * 40  # the TimeLimit, then max_steps
    if method in ("wq", "w-learning", "negotiated", "collective-happiness", "collective-unhappiness"):
        assert py.updates >= SMALL.q_steps and any(w > 0 for w in scored[0]["win_share"].values())
    if method == "negotiated":
        assert scored[0]["rounds_per_step"] >= 1
    assert len(compiled.learn_loop.signatures) == len(compiled.evaluate_loop.signatures) == 1  # compiled once


def test_a_w_phase_from_given_tables_is_the_same_in_both_drivers():
    start = learn(SMALL, "wq", seed=3).q
    for method in ("w-learning", "collective-unhappiness"):
        py = learn(SMALL, method, seed=4, start_q=start, driver="python")
        fast = learn(SMALL, method, seed=4, start_q=start, driver="compiled")
        assert fast.steps == py.steps == SMALL.w_steps and fast.updates == py.updates
        assert all(a.tobytes() == b.tobytes() for a, b in zip(fast.q + fast.w, py.q + py.w, strict=True))


# --- a second problem: episodes that terminate, two components, rewards read from x and y ---------
class Slope(gym.Env):
    """Cells 0..5 and a wind (0/1) drawn each step; left, right or stay, the wind blowing the walker
    back one cell with chance 0.3 where it blows; cell 5 ends the episode (+1), cell 0 costs 0.1."""

    def __init__(self):
        self.action_space = gym.spaces.Discrete(3)
        self.observation_space = gym.spaces.MultiDiscrete((6, 2))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos, self.wind = int(self.np_random.integers(5)), 0
        return np.array([self.pos, self.wind]), {}

    def step(self, action):
        pos = min(5, max(0, self.pos + (-1, 1, 0)[action]))
        if self.wind and self.np_random.random() < 0.3:
            pos = max(0, pos - 1)
        self.pos, self.wind = pos, int(self.np_random.integers(2))
        reward = 1.0 if pos == 5 else -0.1 if pos == 0 else 0.0
        return np.array([self.pos, self.wind]), reward, pos == 5, False, {"top": pos == 5}


@njit(cache=True)
def _slope_reset(state, rng):
    state[0], state[1] = ant_kernels.integers(rng, 5), 0


@njit(cache=True)
def _slope_step(state, rng, action, events):
    pos = min(5, max(0, state[0] + (-1, 1, 0)[action]))
    if state[1] == 1 and ant_kernels.random(rng) < 0.3:
        pos = max(0, pos - 1)
    state[0], state[1] = pos, ant_kernels.integers(rng, 2)
    events[0] = 1.0 if pos == 5 else 0.0
    return (1.0 if pos == 5 else -0.1 if pos == 0 else 0.0), pos == 5


@njit(cache=True)
def _slope_observe(state, x):
    x[0], x[1] = state[0], state[1]


@njit(cache=True)
def _slope_signals(events, x, y, out):
    out[0] = events[0]
    out[1] = 1.0 if y[0] > x[0] else 0.0


@njit(cache=True)
def _slope_program(x, rng):
    return 1 if x[1] == 0 else ant_kernels.integers(rng, 3)


@njit(cache=True)
def _slope_hierarchy(x):
    return 1 if x[1] == 1 else 0


SLOPE = Problem(
    name="slope",
    make_env=lambda: gym.wrappers.TimeLimit(Slope(), max_episode_steps=30),
    components=(6, 2),
    observe=lambda obs, env: tuple(int(v) for v in obs),
    agents=(
        Agent("top", senses=(0,), reward=lambda s: s.info["top"]),
        Agent("climb", senses=(1, 0), reward=lambda s: s.y[0] > s.x[0], strength=0.4),
    ),
    q_steps=600,
    w_steps=300,
    episode_steps=30,
    program=lambda x, rng: 1 if x[1] == 0 else int(rng.integers(3)),
    hierarchy=lambda x: 1 if x[1] == 1 else 0,
    kernels=StepKernels(
        _slope_reset,
        _slope_step,
        _slope_observe,
        _slope_signals,
        state_size=2,
        events=1,
        episode_limit=30,
        program=_slope_program,
        hierarchy=_slope_hierarchy,
    ),  # fmt: skip
)


@pytest.mark.parametrize("method", compiled.COVERED)
def test_a_problem_whose_episodes_terminate_is_the_same_in_both_drivers(method, monkeypatch):
    for seed in (1, 5):
        py = learn(SLOPE, method, seed=seed, driver="python")
        scored_py = evaluate(SLOPE, py, seed=seed, episodes=20, max_steps=40, driver="python")
        with monkeypatch.context() as m:
            _no_python_env(m)
            fast = learn(SLOPE, method, seed=seed)
            scored = evaluate(SLOPE, fast, seed=seed, episodes=20, max_steps=40)
        assert (fast.steps, fast.updates) == (py.steps, py.updates)
        assert all(a.tobytes() == b.tobytes() for a, b in zip(fast.q + fast.w, py.q + py.w, strict=True))
        assert scored == scored_py
        assert 20 < scored["steps"] < 20 * 30  # some episodes ended at the top, some at the TimeLimit
    assert len(compiled.learn_loop.signatures) == 1  # the loops compiled once, for both problems


def test_the_full_space_methods_stay_on_the_python_driver_and_a_driver_is_checked_first(monkeypatch):
    assert not core._compiled(ANT, "q-table", "auto") and core._compiled(ANT, "wq", "auto")
    no_program = dataclasses.replace(ANT, kernels=dataclasses.replace(ANT.kernels, program=None))
    assert not core._compiled(no_program, "program", "auto") and core._compiled(no_program, "wq", "auto")
    _no_python_env(monkeypatch)
    with pytest.raises(ProblemError, match="method q-table has no compiled loop.*its kernels cover random"):
        learn(SMALL, "q-table", driver="compiled")
    with pytest.raises(ProblemError, match="method wq has no compiled loop .it gives no kernels"):
        learn(dataclasses.replace(SMALL, kernels=None), "wq", driver="compiled")
    with pytest.raises(ProblemError, match="driver 'gpu': allowed are auto, compiled, python"):
        evaluate(SMALL, learn(SMALL, "random"), driver="gpu")


def _with(**parts) -> core.Problem:
    return dataclasses.replace(SMALL, kernels=dataclasses.replace(ANT.kernels, **parts))


@pytest.mark.parametrize(
    ("parts", "message"),
    [
        (
            {"step": lambda state, rng, action, events: (0.0, False)},
            "kernels.step is a Python function, not compiled; allowed is a numba njit",
        ),
        ({"state_size": 0}, "kernels.state_size 0: allowed is a whole number, 1 or more"),
        ({"episode_limit": 400}, "episode_limit is 400, but its env's TimeLimit ends an episode at 500 steps"),
        ({"step": ant_kernels.step}, r"kernels.step does not compile as step\(state int64"),
    ],
)
def test_the_kernels_are_checked_before_any_work(parts, message, monkeypatch):
    _no_python_env(monkeypatch)
    monkeypatch.setattr(compiled, "learn_loop", None)  # nothing may start
    with pytest.raises(ProblemError, match=message) as err:
        learn(_with(**parts), "wq")
    assert "\n" not in str(err.value)


@njit(cache=True)
def _observe_off_the_table(state, x):
    ant_kernels.observe(state, x)
    x[3] = 10


@njit(cache=True)
def _nan_signals(events, x, y, out):
    ant_kernels.signals(events, x, y, out)
    out[1] = np.nan


@njit(cache=True)
def _program_off_the_actions(x, rng):
    return 9


def test_a_kernels_value_out_of_bounds_stops_the_loop_with_one_line():
    cases = [
        (_with(observe=_observe_off_the_table), "wq", "observe gave 10 for component 3 after step 0; allowed are 0-9"),
        (_with(signals=_nan_signals), "wq", "signals gave agent A_home nan at step 1; allowed is a finite"),
    ]
    for problem, method, message in cases:
        with pytest.raises(ProblemError, match=message):
            learn(problem, method)
    learnt = learn(SMALL, "program")
    with pytest.raises(ProblemError, match="its kernels' program chose 9; allowed are 0-8"):
        evaluate(_with(program=_program_off_the_actions), learnt, episodes=1, max_steps=5)


def test_the_bench_times_the_compiled_loops_where_the_problem_has_kernels():
    from wlcli.problems.bench import COMPILED_FACTOR, bench_problem

    out = bench_problem(SMALL, steps=200, repeats=1)
    assert out["compiled_steps"] == 200 * COMPILED_FACTOR
    for key in ("compiled_q_phase_steps_per_s", "compiled_held_out_steps_per_s"):
        assert np.isfinite(out[key]) and out[key] > 0
    assert out["compiled_q_phase_over_python"] == pytest.approx(
        out["compiled_q_phase_steps_per_s"] / out["q_phase_steps_per_s"]
    )
    bare = bench_problem(dataclasses.replace(SMALL, kernels=None), steps=200, repeats=1)
    assert bare["compiled_steps"] is None and bare["compiled_q_phase_steps_per_s"] is None
