"""A user's problem checked at its boundary, and the problem commands' inputs (issue 34): each bad
input is one line and exit 2, before any learning, or gives the right answer.

The problem files are written in tmp_path and build on the corridor of tests/test_problems.py. A
problem whose make_env raises ("the env was built") shows that a bound is checked before any work:
a command that got as far as building the env would say so instead."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from test_problems import Corridor, corridor
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.errors import WlError
from wlcli.problems import Agent, ProblemError, learn
from wlcli.problems.core import MAX_STEPS, open_env

TESTS = Path(__file__).resolve().parent
runner = CliRunner()


def tiny(**over):
    """The corridor, learnt and scored in a few hundred steps."""
    small = {"q_steps": 300, "w_steps": 100, "full_steps": 200, "trial_steps": 100, "sweeps": 1, "episode_steps": 10}
    return corridor(**{**small, **over})


def problem_file(tmp_path: Path, body: str, name: str = "p") -> str:
    """A problem file: `body` defines PROBLEM, with this module's names at hand."""
    f = tmp_path / f"{name}.py"
    f.write_text(
        f"import sys\nsys.path.insert(0, {str(TESTS)!r})\n"
        "import dataclasses\nimport numpy as np\nfrom test_problem_inputs import *\n" + body + "\n"
    )
    return str(f)


def refused(args: list[str], *parts: str) -> str:
    """Run wl with args: exit 2, one line, no traceback, holding every part; the line."""
    r = runner.invoke(app, args)
    assert r.exit_code == 2, (args, r.output)
    assert isinstance(r.exception, SystemExit), r.exception  # not a traceback
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), r.output
    for part in parts:
        assert part in lines[0], (part, lines[0])
    return lines[0]


def written(folder: Path) -> list[str]:
    """Every file under folder (Python's bytecode cache aside)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and p.suffix != ".pyc")


def boom():
    raise RuntimeError("the env was built")


# -- a user's reward ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value, shown",
    [("None", "returned None"), ("'yes'", "returned 'yes'"), ("float('nan')", "returned nan"),
     ("float('inf')", "returned inf"), ("-float('inf')", "returned -inf"),
     ("np.array([1.0, 0.0])", "returned an array of shape (2,)"), ("1j", "returned 1j")],
)  # fmt: skip
def test_a_reward_that_is_not_a_finite_real_number_is_refused_at_the_first_step(tmp_path, value, shown):
    f = problem_file(
        tmp_path, f"PROBLEM = tiny(agents=(Agent('left', senses=(0,), reward=lambda s: 0.0), "
        f"Agent('right', senses=(0,), reward=lambda s: {value})))",
    )  # fmt: skip
    refused(["problem", f, "--method", "wq", "--seeds", "1", "--episodes", "2"],
            "agent right's reward", shown, "at the env's step 1", "allowed is a finite real number")  # fmt: skip


def test_a_reward_of_a_numpy_scalar_bool_or_one_element_array_is_the_number_it_holds():
    def with_reward(f):
        return tiny(agents=(Agent("left", senses=(0,), reward=f), Agent("right", senses=(0,), reward=lambda s: 0)))

    plain = learn(with_reward(lambda s: float(s.info["end"] == "left")), "wq", seed=2).q
    left = lambda s: s.info["end"] == "left"  # noqa: E731
    for f in (left, lambda s: np.bool_(left(s)), lambda s: np.float32(left(s)), lambda s: np.array([left(s)], float)):
        got = learn(with_reward(f), "wq", seed=2).q
        assert all(np.array_equal(a, b) for a, b in zip(plain, got, strict=True))
    assert plain[0].max() > 0.1  # it learnt from the reward


# -- a user's env ------------------------------------------------------------------------------------


class OldReset(Corridor):
    """The old Gym API: reset gives the observation alone."""

    def reset(self, *, seed=None, options=None):
        return super().reset(seed=seed)[0]


class OldStep(Corridor):
    """The old Gym API: step gives (obs, reward, done, info)."""

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, reward, terminated or truncated, info


class BoxActions(Corridor):
    def __init__(self):
        super().__init__()
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,))


class NanReward(Corridor):
    def step(self, action):
        obs, _, terminated, truncated, info = super().step(action)
        return obs, float("nan"), terminated, truncated, info


class IntDone(Corridor):
    def step(self, action):
        obs, reward, _, truncated, info = super().step(action)
        return obs, reward, 0, truncated, info


class PairObservation(Corridor):
    """reset gives a 2-element observation and no info: it must not be read as (obs, info)."""

    def reset(self, *, seed=None, options=None):
        return np.array([super().reset(seed=seed)[0], 0])


@pytest.mark.parametrize(
    "make_env, parts",
    [
        ("OldReset", ["the env's reset returned ", "reset(seed=...) -> (observation, info)", "old Gym API"]),
        ("PairObservation", ["the env's reset returned an array of shape (2,)", "(observation, info)"]),
        ("OldStep", ["the env's step returned a 4-tuple", "(observation, reward, terminated, truncated, info)",
                     "old Gym API"]),
        ("NanReward", ["the env's step 1 gave the reward nan", "allowed is a finite real number"]),
        ("IntDone", ["gave terminated 0", "allowed is a bool"]),
        ("lambda: 42", ["make_env returned 42, not a Gymnasium env"]),
        ("lambda: Corridor", ["make_env returned the class Corridor", "lambda: MyEnv(), not lambda: MyEnv"]),
        ("BoxActions", ["action space must be Discrete from 0", "Box(-1.0, 1.0"]),
    ],
)  # fmt: skip
def test_an_env_off_gymnasiums_api_is_refused_in_one_line_before_any_learning(tmp_path, make_env, parts):
    f = problem_file(tmp_path, f"PROBLEM = tiny(make_env={make_env})")
    refused(["problem", f, "--method", "wq", "--seeds", "1", "--episodes", "2"], "problem corridor: ", *parts)


def test_wl_problem_and_wl_bench_refuse_a_box_action_space_with_the_one_check(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = tiny(make_env=BoxActions)")
    a = refused(["problem", f, "--method", "wq", "--seeds", "1"], "Discrete from 0")
    b = refused(["bench", "--problem", f, "--repeats", "1"], "Discrete from 0")
    c = refused(["methods", "--problem", f], "Discrete from 0")
    assert a == b == c
    with pytest.raises(ProblemError) as err:
        open_env(tiny(make_env=BoxActions))
    assert a == f"error: {err.value}"


# -- the problem's own settings ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "field, value, allowed",
    [("alpha", float("nan"), "(0, 1]"), ("alpha", 0.0, "(0, 1]"), ("beta", float("inf"), "(0, 1]"),
     ("gamma", -0.1, "[0, 1)"), ("gamma", float("nan"), "[0, 1)"), ("epsilon", float("nan"), "[0, 1]"),
     ("epsilon", 1.5, "[0, 1]"), ("net_lr", float("inf"), "(0, inf)"), ("net_lr", 0.0, "(0, inf)"),
     ("q_init", float("nan"), "[0, inf)"), ("q_init", -1.0, "[0, inf)"), ("w_init", float("inf"), "[0, inf)"),
     ("alpha", "0.1", "(0, 1]")],
)  # fmt: skip
def test_a_float_setting_that_is_nan_inf_or_out_of_range_is_refused(field, value, allowed):
    with pytest.raises(ProblemError) as err:
        learn(tiny(**{field: value}), "wq", seed=1)
    text = str(err.value)
    assert f"problem corridor: {field}" in text and allowed in text and "finite number" in text


def test_a_strength_of_nan_and_a_nan_setting_in_a_file_are_exit_2(tmp_path):
    with pytest.raises(ProblemError, match=r"strength nan is outside \(0, 1\]"):
        tiny(agents=(Agent("a", senses=(0,), reward=lambda s: 1, strength=float("nan")),)).check()
    f = problem_file(tmp_path, "PROBLEM = tiny(alpha=float('nan'), make_env=boom)")
    refused(["problem", f], "alpha nan is outside (0, 1]; allowed is a finite number in it")


@pytest.mark.parametrize(
    "field, value",
    [("q_steps", 10**12), ("w_steps", -1), ("full_steps", 10**9), ("episode_steps", 0), ("trial_steps", 10**10),
     ("sweeps", 10**6), ("net_hidden", 10**7), ("q_steps", 1.5)],
)  # fmt: skip
def test_a_problems_step_counts_are_bounded(field, value):
    with pytest.raises(ProblemError) as err:
        tiny(**{field: value}).check()
    assert f"{field} {value!r}: allowed is a whole number from" in str(err.value)
    assert f"q_steps {MAX_STEPS + 1}: allowed is a whole number from 1 to {MAX_STEPS:,}" in _message(
        q_steps=MAX_STEPS + 1
    )


def _message(**over) -> str:
    try:
        tiny(**over).check()
    except ProblemError as err:
        return str(err)
    return ""


def test_tables_too_large_for_memory_are_refused_before_they_are_made():
    huge = tiny(components=(10**6, 10**6), agents=(Agent("a", senses=(0, 1), reward=lambda s: 1),))
    assert "senses 1,000,000,000,000 states; its table would take over 8.0 TB" in _message(
        components=huge.components, agents=huge.agents
    )
    # Small subspaces, a whole observation of 10^8 states: the agents' tables are fine, q-table's is not.
    wide = tiny(components=(5, 1000, 20_000), observe=lambda obs, env: (int(obs), 0, 0))
    tracemalloc.start()
    with pytest.raises(ProblemError, match=r"method q-table would take about 2\.4 GB .*allowed is up to 2\.0 GB"):
        learn(wide, "q-table", seed=1)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 50e6  # refused before the table was made
    assert learn(wide, "wq", seed=1).q[0].shape == (5, 3)


# -- the commands' options ---------------------------------------------------------------------------


def test_episodes_steps_seeds_and_sizes_of_the_problem_commands_are_bounded_before_any_work(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = tiny(make_env=boom)")
    cases = [
        (["problem", f, "--episodes", "1000000000"], "--episodes 1,000,000,000: allowed are 1 to 1,000,000"),
        (["problem", f, "--episodes", "0"], "--episodes 0: allowed is a whole number, 1 or more"),
        (["problem", f, "--max-steps", "1000000000000"], "--max-steps 1,000,000,000,000: up to"),
        (["problem", f, "--episodes", "1000", "--max-steps", "100000"], "allowed are up to 10,000,000 steps"),
        (["problem", f, "--seeds", "1-1000000000"], "allowed are at most 1,000 seeds"),
        (["problem", f, "--method", "wq", "--method", "wq"], "--method wq is given twice"),
        (["evaluate", "--problem", f, "--method", "wq", "--episodes", "1000000", "--steps", "1000000"],
         "--episodes 1,000,000 x --steps 1,000,000: up to 1,000,000,000,000 steps (about"),
        (["evaluate", "--problem", f, "--method", "wq", "--steps", "-3"], "--steps -3: allowed is a whole number"),
        (["evolve", "--problem", f, "--method", "wq", "--population", "1000000000"],
         "--population 1,000,000,000 is out of range: allowed is 2 to 10,000"),
        (["evolve", "--problem", f, "--method", "wq", "--population", "10000", "--generations", "10000"],
         "this search would run 5e+09 world steps (10,000 x 10,000 generations, about"),
        (["watch", "--problem", f, "--method", "wq", "--steps", "1000000000000"], "--steps 1,000,000,000,000"),
        (["watch", "--problem", f, "--method", "wq", "--fps", "nan"], "--fps nan is out of range"),
    ]  # fmt: skip
    for args, message in cases:
        refused(args, message)


def test_every_out_of_the_problem_commands_is_checked_before_any_work(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = tiny(make_env=boom)")
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    under = str(a_file / "sub")
    refused(["problem", f, "--out", ""], "--out is empty")
    refused(["problem", f, "--out", str(tmp_path)], "is a folder")
    refused(["problem", f, "--out", str(a_file / "t.csv")], "a_file: is a file")
    for command in (["evaluate", "--method", "wq"], ["evolve", "--method", "wq"], ["compare"]):
        refused([command[0], "--problem", f, *command[1:], "--out", under], f"--out {under}", "is a file")
    refused(["evaluate", "--problem", f, "--method", "wq", "--out", str(a_file)], "is a file, not a folder")
    assert a_file.read_text() == "x" and written(tmp_path) == ["a_file", "p.py"]


def test_a_finished_problem_search_is_not_overwritten(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = tiny()")
    out = tmp_path / "evo"
    args = ["evolve", "--problem", f, "--method", "wq", "--population", "4", "--generations", "1", "--out", str(out)]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"config.json", "generations.csv", "checkpoint.json", "result.json"}
    assert json.loads(before["result.json"])["method"] == "wq"
    refused(args, f"--out {out} exists and is not empty; use --resume {out} to continue it")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_problem_named_to_climb_out_of_out_writes_inside_it(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = dataclasses.replace(tiny(), name='../../x')")
    out = tmp_path / "a" / "b" / "tables"
    r = runner.invoke(app, ["compare", "--problem", f, "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir()) == ["x_world.csv", "x_world.md"]
    assert written(tmp_path) == ["a/b/tables/x_world.csv", "a/b/tables/x_world.md", "p.py"]


# -- the crowd and the ecosystem (issue 24's probes) ---------------------------------------------------


def test_a_crowd_of_a_billion_is_refused_with_its_memory_before_any_allocation():
    from wlcli.experiment.crowd import MAX_CROWD, crowd_spec

    tracemalloc.start()
    with pytest.raises(WlError, match=r"size 1,000,000,000 would take about 28\.5 TB; allowed is 1 or more agents, at"):
        crowd_spec(10**9, np.random.default_rng(0))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 1e6
    for n in (0, -5, MAX_CROWD + 1):
        with pytest.raises(WlError, match="allowed is 1 or more agents, at most 10,000"):
            crowd_spec(n, np.random.default_rng(0))
    assert crowd_spec(MAX_CROWD, np.random.default_rng(0)).n == MAX_CROWD
    refused(["probe", "crowd", "--size", "1000000000"], "28.5 TB")


def test_the_ecosystem_probes_sizes_are_bounded_before_the_learning(monkeypatch):
    import wlcli.experiment.collection as collection

    def no_learning(*args, **kw):
        raise AssertionError("learnt before the sizes were checked")

    monkeypatch.setattr(collection, "learn", no_learning)
    refused(["probe", "ecosystem", "--method", "wq", "--houses", "1000000", "--steps", "1000000"],
            "houses 1,000,000 x steps 1,000,000: allowed are up to 100,000,000 house-steps")  # fmt: skip
    refused(["probe", "ecosystem", "--method", "wq", "--houses", "10000", "--steps", "3000", "--window", "1"],
            "the curves would take 1.0 GB")  # fmt: skip
    refused(["probe", "ecosystem", "--method", "wq", "--houses", "0"], "allowed are at least 1 house")
