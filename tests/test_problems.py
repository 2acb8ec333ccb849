"""A problem of your own (issue 25; docs/own_problem.md): the interface, its checks, and a toy problem
whose best arbitration is known."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.problems import METHODS, Agent, Problem, ProblemError, evaluate, learn
from wlcli.problems.compare import compare
from wlcli.problems.core import choose

ROOT = Path(__file__).resolve().parent.parent
LEFT, RIGHT, STAY = 0, 1, 2


class Corridor(gym.Env):
    """Cells 0..4; left, right or stay; reaching an end scores (+1 left, +0.05 right) and puts the
    walker back on the cell beside it."""

    def __init__(self):
        self.action_space = gym.spaces.Discrete(3)
        self.observation_space = gym.spaces.Discrete(5)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = int(self.np_random.integers(5))
        return self.pos, {}

    def step(self, action):
        self.pos = min(4, max(0, self.pos + (-1, 1, 0)[action]))
        reward, end = (1.0, "left") if self.pos == 0 else (0.05, "right") if self.pos == 4 else (0.0, None)
        if end:
            self.pos = 1 if end == "left" else 3
        return self.pos, reward, False, False, {"end": end}


def corridor(**over) -> Problem:
    base = Problem(
        name="corridor",
        make_env=lambda: gym.wrappers.TimeLimit(Corridor(), max_episode_steps=50),
        components=(5,),
        observe=lambda obs, env: (int(obs),),
        agents=(
            Agent("left", senses=(0,), reward=lambda s: s.info["end"] == "left"),
            Agent("right", senses=(0,), reward=lambda s: s.info["end"] == "right", strength=0.05),
        ),
        q_steps=4000,
        w_steps=2000,
        program=lambda x: LEFT,
    )
    return dataclasses.replace(base, **over)


@pytest.mark.parametrize("method", ["wq", "w-learning", "negotiated", "collective-happiness", "q-table"])
def test_the_toy_problems_known_best_arbitration(method):
    # The left agent's goal is worth 20 times the right's and is as near: every arbiter should obey
    # it in cells 1-3, so each method walks left there, as the program does. (In cell 4 the left
    # agent is indifferent, a move right also lands on 3, and the right agent's +0.05 may be taken.)
    # On the same episodes each method scores at least what the program does.
    p = corridor()
    learnt = learn(p, method, seed=3)
    rng = np.random.default_rng(0)
    assert [choose(p, learnt, (pos,), rng, 3)[0] for pos in range(1, 4)] == [LEFT] * 3
    ev = evaluate(p, learnt, seed=9, episodes=20)
    best = evaluate(p, learn(p, "program", seed=3), seed=9, episodes=20)
    assert all(a >= b - 1e-9 for a, b in zip(ev["returns"], best["returns"], strict=True))
    assert ev["mean_return"] > 40 and ev["mean_return"] - best["mean_return"] < 0.2
    if method in ("wq", "w-learning", "negotiated"):
        assert ev["win_share"]["left"] > 0.9


def test_w_learning_learns_what_the_loser_loses():
    # In the corridor the right agent, not obeyed, learns a W near what it loses; the left agent,
    # obeyed almost always, keeps a W near its start: it wins every cell.
    p = corridor(w_steps=6000)
    learnt = learn(p, "w-learning", seed=1)
    assert (learnt.w[0][1:4] > learnt.w[1][1:4]).all()


def test_learning_is_repeatable_and_seeds_differ():
    p = corridor()
    a, b, c = learn(p, "w-learning", seed=4), learn(p, "w-learning", seed=4), learn(p, "w-learning", seed=5)
    assert all(np.array_equal(x, y) for x, y in zip(a.q + a.w, b.q + b.w, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a.q, c.q, strict=True))


@pytest.mark.parametrize(
    "over, message",
    [
        ({"agents": ()}, "no agents"),
        ({"components": ()}, "components"),
        ({"components": (5, 0)}, "components"),
        (
            {"agents": (Agent("a", senses=(1,), reward=lambda s: 1),)},
            "senses (1,); allowed are distinct component indices 0-0",
        ),
        ({"agents": (Agent("a", senses=(), reward=lambda s: 1),)}, "senses nothing"),
        ({"agents": (Agent("a", senses=(0,), reward=1),)}, "reward must be a function"),
        ({"agents": (Agent("a", senses=(0,), reward=lambda s: 1, strength=1.5),)}, "outside (0, 1]"),
        ({"agents": (Agent("a", senses=(0,), reward=lambda s: 1),) * 2}, "names repeat"),
        ({"gamma": 1.0}, "gamma"),
        ({"make_env": None}, "make_env"),
    ],
)
def test_a_problem_with_a_missing_or_inconsistent_part_is_one_clear_error(over, message):
    with pytest.raises(ProblemError, match=None) as err:
        learn(corridor(**over), "wq", seed=1)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_observations_outside_the_components_are_refused():
    p = corridor(components=(3,))  # the corridor has 5 cells
    with pytest.raises(ProblemError, match="observe gave"):
        learn(p, "wq", seed=1)
    with pytest.raises(ProblemError, match="program"):
        learn(corridor(program=None), "program", seed=1)


def test_the_command_runs_a_problem_file_and_refuses_broken_ones(tmp_path):
    runner = CliRunner()
    good = tmp_path / "good.py"
    good.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(ROOT / 'tests')!r})\n"
        "from test_problems import corridor\n"
        "PROBLEM = corridor()\n"
    )
    r = runner.invoke(app, ["problem", str(good), "--method", "wq", "--method", "program", "--seeds", "1",
                            "--episodes", "5", "--out", str(tmp_path / "t.csv")])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert (tmp_path / "t.csv").read_text().count("\n") == 3  # a header and 2 rows
    cases = [
        ("none.py", "X = 1\n", "defines no PROBLEM"),
        ("boom.py", "raise RuntimeError('no')\n", "importing it failed: RuntimeError: no"),
    ]
    for name, text, message in cases:
        (tmp_path / name).write_text(text)
        r = runner.invoke(app, ["problem", str(tmp_path / name)])
        assert r.exit_code == 2 and message in r.output and "Traceback" not in r.output
    r = runner.invoke(app, ["problem", str(good), "--method", "ppo"])
    assert r.exit_code == 2 and "allowed are" in r.output
    r = runner.invoke(app, ["problem", str(tmp_path / "missing.py")])
    assert r.exit_code == 2 and "no such file" in r.output


def test_the_documented_example_runs_and_its_program_beats_random():
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        from own_problem import PROBLEM
    finally:
        sys.path.pop(0)
    small = dataclasses.replace(PROBLEM, q_steps=3000, w_steps=1000)
    tidy = compare(small, METHODS, seeds=(1,), episodes=3, max_steps=100)
    assert list(tidy.method) == list(METHODS)
    got = dict(zip(tidy.method, tidy.mean_return, strict=True))
    assert got["program"] > got["random"]
