"""The house robot behind the problem interface (issue 25; wlcli/experiment/house_problem.py): on one trajectory of
the Gymnasium env, its agents' subspaces and rewards are the compiled engine's, the interface's
Python Q update is the compiled one, and its program is the compiled hand-coded program."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from wlcli.agents.collection import N_AGENTS, N_STATES, Q_OFFSET, Q_SIZE, agent_signal, agent_state, q_update
from wlcli.agents.layout import places, states_of
from wlcli.experiment.house_problem import hand_coded, house_problem
from wlcli.problems import learn
from wlcli.problems.core import _layout
from wlcli.world.engine import EVENT_NAMES, N_ACTIONS

STEPS = 3000


@pytest.fixture(scope="module")
def trajectory():
    """(x, action, y, events) of STEPS uniform random actions in a seeded house."""
    env = gym.make("wl/HouseRobot-v0")
    obs, _ = env.reset(seed=11)
    g = np.random.default_rng(4)
    steps = []
    for _ in range(STEPS):
        a = int(g.integers(N_ACTIONS))
        y, _r, _term, trunc, info = env.step(a)
        steps.append((tuple(int(v) for v in obs), a, tuple(int(v) for v in y), info))
        obs = y
        if trunc:
            obs, _ = env.reset()
    return steps


def test_the_agents_sense_and_are_rewarded_as_the_compiled_agents_are(trajectory):
    from wlcli.problems.core import Step

    p = house_problem()
    lay = _layout(p, N_ACTIONS)
    seen = np.zeros(N_AGENTS)
    for x, a, y, info in trajectory:
        obs = np.array([x], dtype=np.int64)
        events = np.array([[info[name] for name in EVENT_NAMES]], dtype=np.int64)
        s = Step(x, a, y, 0.0, False, False, info)
        for i, agent in enumerate(p.agents):
            assert states_of(places(lay), x)[i] == agent_state(i, obs, 0)
            signal = float(agent.reward(s))
            assert signal == agent_signal(i, events, 0)
            seen[i] += signal
    assert (p.subspace_sizes() == N_STATES).all()
    assert seen[[0, 3, 6]].min() > 0  # rewarded on this walk (the others may not be)


def test_the_python_q_update_is_the_compiled_one(trajectory):
    p = house_problem()
    lay, r, alpha, gamma = _layout(p, N_ACTIONS), np.array([a.strength for a in p.agents]), 0.1, 0.6
    g = np.random.default_rng(2)
    tables = [g.uniform(0, 0.1, (n, N_ACTIONS)) for n in N_STATES]
    start = [t.copy() for t in tables]
    flat = np.concatenate([t.ravel() for t in tables])[None, :].copy()
    assert flat.shape == (1, Q_SIZE)
    from wlcli.problems.core import Step

    for x, a, y, info in trajectory:
        s = Step(x, a, y, 0.0, False, False, info)
        xs, ys = states_of(places(lay), x), states_of(places(lay), y)
        signals = [float(agent.reward(s)) for agent in p.agents]
        for i, t in enumerate(tables):  # the update as the paper writes it, in numpy (the reference)
            t[xs[i], a] += alpha * (r[i] * signals[i] + gamma * t[ys[i]].max() - t[xs[i], a])
        for i in range(N_AGENTS):
            q_update(flat, 0, i, xs[i], a, r[i] * signals[i], ys[i], alpha, gamma)
    for i in range(N_AGENTS):
        compiled = flat[0, Q_OFFSET[i] : Q_OFFSET[i] + N_STATES[i] * N_ACTIONS].reshape(-1, N_ACTIONS)
        np.testing.assert_allclose(tables[i], compiled, rtol=0, atol=1e-12)
    assert all(not np.array_equal(t, t0) for t, t0 in zip(tables, start, strict=True))  # every agent learnt


def test_the_program_and_the_fixed_switch_are_the_compiled_ones(trajectory):
    from wlcli.selection import hand_coded as compiled

    class NoDraw:
        def integers(self, n):
            raise AssertionError("a draw where the compiled program makes none")

    def draws(x):  # where the program moves at random (SPEC §8): else its move is fixed by x
        d, i, p, _w, h, c, f, _wf = x
        if f != 9:
            return False
        if h != 9:
            return c == 1 and h == 8
        return p >= 8 if i == 1 else d >= 8

    from wlcli.experiment.house_problem import agent_order
    from wlcli.selection import agent_hierarchy

    checked = 0
    for x, _a, _y, _info in trajectory:
        assert agent_order(x) == agent_hierarchy.winner(np.array([x], dtype=np.int64), 0)
        want, goal = compiled.choose(np.array([x], dtype=np.int64), 0, np.zeros(1, dtype=np.uint64))
        if not draws(x):
            assert hand_coded(x, NoDraw()) == (want, goal), x
            checked += 1
    assert checked > STEPS // 2


def test_the_house_problem_counts_memory_as_the_compiled_methods_do():
    # SPEC §6: the agents' 1,440 Q values, their 160 W; Hierarchical Q-learning's switch among 5
    # agents, 990 + 5 x 1,200,000; the full space 1,200,000 x 9.
    from wlcli.problems.core import memory

    p = house_problem()
    assert memory(p, "wq", 9) == 1440 and memory(p, "w-learning", 9) == 1600
    assert memory(p, "hierarchical", 9) == 6_000_990 and memory(p, "q", 9) == 10_800_000
    assert p.switch == (0, 1, 5, 6, 7)
    # and every method the two share counts the same through the house's families (one rule,
    # wlcli.selection.memory), the fixed program named `program` on a problem, `hand-coded` here
    from wlcli.experiment.collection import family_of
    from wlcli.problems import METHODS
    from wlcli.selection.registry import get_method

    for name in METHODS:
        m = get_method("hand-coded" if name == "program" else name)
        assert family_of(m).memory(m, None) == memory(p, name, 9), name


def test_a_memory_count_names_what_it_cannot_count():
    from wlcli.selection.memory import stored_values

    with pytest.raises(ValueError, match="no memory count"):
        stored_values("telepathy", states=[2], n_actions=2, full_states=2, switch=[0])


def test_the_house_problem_learns_through_the_interface():
    import dataclasses

    p = dataclasses.replace(house_problem(), q_steps=600, w_steps=200)
    a, b = learn(p, "w-learning", seed=1), learn(p, "w-learning", seed=1)
    assert all(np.array_equal(x, y) for x, y in zip(a.q + a.w, b.q + b.w, strict=True))
    assert a.steps == 800 and len(a.w) == N_AGENTS
