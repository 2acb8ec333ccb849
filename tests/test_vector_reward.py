"""An env with a vector reward (MO-Gymnasium's convention: a `reward_space` Box, one value per objective)
is a problem without glue: an agent names the objective it is rewarded by (`Agent(reward=j)`), the
problem's `weights` make the env's reward of the learners over the whole observation and the score."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from test_problem_inputs import problem_file, refused
from test_problems import Corridor, corridor

from wlcli.problems import METHODS, Agent, ProblemError, evaluate, learn
from wlcli.problems.core import _Env

ROOT = Path(__file__).resolve().parents[1]


class VectorCorridor(Corridor):
    """The corridor of tests/test_problems.py with its reward split into two objectives: reaching the
    left end (1) and reaching the right end (1)."""

    def __init__(self, reward_shape=(2,), bad=None):
        super().__init__()
        self.reward_space = gym.spaces.Box(0.0, 1.0, shape=reward_shape, dtype=np.float32)
        self.bad = bad

    def step(self, action):
        obs, _, terminated, truncated, info = super().step(action)
        vector = np.array([info["end"] == "left", info["end"] == "right"], dtype=np.float32)
        return obs, (vector if self.bad is None else self.bad), terminated, truncated, info


def vector_corridor(**over):
    """The corridor as a vector-reward problem: each agent rewarded by its objective, weighed as the
    scalar corridor's reward is (1 for the left end, 0.05 for the right)."""
    base = {
        "make_env": lambda: gym.wrappers.TimeLimit(VectorCorridor(), max_episode_steps=50),
        "agents": (Agent("left", senses=(0,), reward=0), Agent("right", senses=(0,), reward=1, strength=0.05)),
        "weights": (1.0, 0.05),
    }
    return corridor(**{**base, **over})


def test_the_wrapped_envs_objectives_are_read_and_each_agent_gets_its_own():
    env = _Env(vector_corridor(), seed=1)
    assert env.objectives == 2  # read through Gymnasium's TimeLimit
    ends, rng = {}, np.random.default_rng(0)
    for _ in range(300):
        s = env.step(int(rng.integers(3)))
        ends.setdefault(s.info["end"], (s.vector, s.env_reward, env.signals(s)))
    assert ends["left"] == ((1.0, 0.0), 1.0, [1.0, 0.0])
    assert ends["right"] == ((0.0, 1.0), 0.05, [0.0, 1.0])
    assert ends[None] == ((0.0, 0.0), 0.0, [0.0, 0.0])


@pytest.mark.parametrize("method", METHODS)
def test_a_vector_reward_learns_and_scores_as_the_same_rewards_given_as_functions(method):
    # The scalar corridor's agents are rewarded by functions of the step, its env by 1 or 0.05; the vector
    # corridor gives the same numbers as objectives and weights: every method's tables and scores agree.
    small = {"q_steps": 600, "w_steps": 300, "full_steps": 400, "trial_steps": 100, "sweeps": 1}
    scalar, vector = corridor(**small), vector_corridor(**small)
    a, b = learn(scalar, method, seed=4), learn(vector, method, seed=4)
    for qa, qb in zip(a.q + a.w, b.q + b.w, strict=True):
        np.testing.assert_array_equal(qa, qb)
    if a.table is not None:
        np.testing.assert_array_equal(a.table, b.table)
    ea, eb = evaluate(scalar, a, seed=5, episodes=3), evaluate(vector, b, seed=5, episodes=3)
    assert ea["returns"] == eb["returns"] and ea["win_share"] == eb["win_share"]


def test_the_weights_decide_the_score():
    p = vector_corridor(q_steps=600, w_steps=300)
    learnt = learn(p, "negotiated", seed=2)
    base = evaluate(p, learnt, seed=3, episodes=2)
    doubled = evaluate(dataclasses.replace(p, weights=(2.0, 0.1)), learnt, seed=3, episodes=2)
    assert base["mean_return"] > 0
    assert doubled["returns"] == pytest.approx([2 * r for r in base["returns"]])


@pytest.mark.parametrize(
    "over, message",
    [
        ({"agents": (Agent("a", senses=(0,), reward=True),)}, "agent a's reward is True; allowed is a function"),
        ({"agents": (Agent("a", senses=(0,), reward=-1),)}, "agent a's reward is -1; allowed is a function"),
        ({"agents": (Agent("a", senses=(0,), reward=1.0),)}, "agent a's reward is 1.0; allowed is a function"),
        ({"weights": ()}, "weights is a 0-tuple; allowed is one number per objective"),
        ({"weights": (1.0, float("nan"))}, "weights[1] is nan; allowed is a finite number"),
        ({"weights": (1.0, "x")}, "weights[1] is 'x'; allowed is a finite number"),
    ],
)
def test_a_bad_objective_or_weight_is_one_clear_error(over, message):
    with pytest.raises(ProblemError) as err:
        vector_corridor(**over).check()
    assert message in str(err.value), str(err.value)


@pytest.mark.parametrize(
    "body, parts",
    [
        # an objective of a scalar env, an objective past the env's, weights of the wrong length
        ("PROBLEM = corridor(agents=(Agent('a', senses=(0,), reward=0),))", ("agent a's reward is objective 0",
                                                                           "no reward_space")),
        ("PROBLEM = vector_corridor(agents=(Agent('a', senses=(0,), reward=2),), weights=None)",
         ("agent a's reward is objective 2", "has 2 objectives, allowed are 0-1")),
        ("PROBLEM = vector_corridor(weights=(1.0, 1.0, 1.0))", ("weights gives 3 weights", "allowed are 2 weights")),
        ("PROBLEM = corridor(weights=(1.0,))", ("weights gives 1 weights", "allowed is weights=None")),
    ],
)  # fmt: skip
def test_an_objective_the_env_does_not_have_is_refused_before_any_work(tmp_path, body, parts):
    f = problem_file(tmp_path, "from test_vector_reward import *\n" + body)
    refused(["methods", "--problem", f], *parts)
    refused(["problem", f, "--method", "negotiated", "--seeds", "1", "--out", str(tmp_path / "o.csv")], *parts)
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize(
    "bad, shown",
    [("np.array([1.0])", "an array of shape (1,)"), ("np.array([1.0, float('nan')])", "an array of shape (2,)"),
     ("'ab'", "'ab'"), ("1.0", "1.0")],
)  # fmt: skip
def test_a_vector_reward_of_the_wrong_shape_or_not_finite_is_refused_at_its_step(tmp_path, bad, shown):
    body = (
        "from test_vector_reward import *\n"
        f"PROBLEM = vector_corridor(make_env=lambda: VectorCorridor(bad={bad}), q_steps=300, w_steps=100)"
    )
    f = problem_file(tmp_path, body)
    refused(["problem", f, "--method", "negotiated", "--seeds", "1", "--out", str(tmp_path / "o.csv")],
            f"gave the reward {shown}", "allowed is an array of 2 finite numbers")  # fmt: skip
    assert not (tmp_path / "o.csv").exists()


def test_an_objective_with_the_compiled_kernels_is_refused():
    from wlcli.problems.ant import ANT

    ant = dataclasses.replace(ANT, agents=(dataclasses.replace(ANT.agents[0], reward=0), *ANT.agents[1:]))
    with pytest.raises(ProblemError, match="its kernels compute the agents' rewards"):
        ant.check()


@pytest.mark.skipif(importlib.util.find_spec("mo_gymnasium") is None, reason="the mo extra is not installed")
def test_mo_gymnasiums_resource_gathering_runs_as_a_problem_file():
    # The example of docs/own_problem.md: the problem file as it is, one learning of a method whose agents
    # are each rewarded by an objective, scored on the objectives' sum.
    from wlcli.problems.registry import load_file

    p = load_file(ROOT / "studies" / "own_problem" / "resource_gathering.py")
    small = dataclasses.replace(p, q_steps=3000, w_steps=1000)
    learnt = learn(small, "w-learning", seed=1)
    assert all(np.isfinite(q).all() for q in learnt.q)
    assert learnt.q[1].max() > 0 and learnt.q[2].max() > 0  # gold and gem were each brought home
    result = evaluate(small, learnt, seed=2, episodes=5)
    assert len(result["returns"]) == 5 and all(np.isfinite(result["returns"]))
