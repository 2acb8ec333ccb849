"""A problem of your own (issue 25, docs/own_problem.md): a forager and a predator, as two selfish agents.

The env is an ordinary Gymnasium env, written here in a few lines as a user would: an 8 x 8 torus,
one piece of food (it reappears elsewhere when eaten) and a predator that steps toward the forager
on 3 steps of 4 [ours]. The env's reward: +1 for eating, -10 when caught (the forager then restarts
at a random cell). Its observation is four numbers: the food's direction and distance band, the
predator's. Two agents each sense half of it:

- *eat* senses the food (direction, near or far): rewarded when it eats;
- *flee* senses the predator (direction, near or far): rewarded every step it is not caught (the
  house robot's A_m has this form).

The best arbitration is plain to see: flee when the predator is near, eat otherwise. The plain
program that does exactly that is `PROGRAM`, the problem's calibrating program.

Run: .venv/bin/python studies/own_problem/own_problem.py          (about 30 s on one core)
or:  .venv/bin/wl problem studies/own_problem/own_problem.py
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from wlcli.defaults import PROBLEM_BEFORE_ISSUE_36
from wlcli.problems import Agent, Problem

SIZE = 8
MOVES = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (0, 0))  # N, NE, ..., stay
FOOD_DIR, FOOD_NEAR, PREDATOR_DIR, PREDATOR_NEAR = range(4)


def _offset(a, b):
    """The shortest (row, col) offset from a to b on the torus."""
    d = (np.asarray(b) - np.asarray(a) + SIZE // 2) % SIZE - SIZE // 2
    return int(d[0]), int(d[1])


def _direction(d) -> int:
    """0-7 the compass direction of an offset (the nearest of the eight), 8 on the same cell."""
    if d == (0, 0):
        return 8
    angles = [np.dot(d, m) / (np.hypot(*d) * np.hypot(*m)) for m in MOVES[:8]]
    return int(np.argmax(angles))


class Forager(gym.Env):
    """An 8 x 8 torus with one food and one predator; actions are the 8 moves and stay."""

    def __init__(self, chase: float = 0.75) -> None:
        self.chase = chase
        self.action_space = gym.spaces.Discrete(9)
        self.observation_space = gym.spaces.MultiDiscrete([9, 2, 9, 2])

    def _obs(self):
        food, pred = _offset(self.me, self.food), _offset(self.me, self.pred)
        return np.array(
            [_direction(food), int(max(map(abs, food)) <= 2), _direction(pred), int(max(map(abs, pred)) <= 2)]
        )

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        g = self.np_random
        self.me, self.food, self.pred = (tuple(g.integers(SIZE, size=2)) for _ in range(3))
        return self._obs(), {}

    def step(self, action):
        g, reward = self.np_random, 0.0
        self.me = tuple((np.add(self.me, MOVES[action])) % SIZE)
        if self.me == self.food:
            reward += 1.0
            self.food = tuple(g.integers(SIZE, size=2))
        d = _offset(self.pred, self.me)
        step = (int(np.sign(d[0])), int(np.sign(d[1]))) if g.random() < self.chase else MOVES[g.integers(9)]
        self.pred = tuple(np.add(self.pred, step) % SIZE)
        caught = self.pred == self.me
        if caught:
            reward -= 10.0
            self.me = tuple(g.integers(SIZE, size=2))
        return self._obs(), reward, False, False, {"caught": caught}


def program(x: tuple[int, ...]) -> int:
    """The plain strict hierarchy: away from a near predator, else toward the food."""
    if x[PREDATOR_NEAR] and x[PREDATOR_DIR] != 8:
        return (x[PREDATOR_DIR] + 4) % 8
    return x[FOOD_DIR]


PROBLEM = Problem(
    name="forager",
    make_env=lambda: gym.wrappers.TimeLimit(Forager(), max_episode_steps=200),
    components=(9, 2, 9, 2),
    observe=lambda obs, env: tuple(int(v) for v in obs),
    agents=(
        # Strengths in the ratio of the env's points (+1 a food, -10 a catch). The paper searches
        # them with a genetic algorithm; with eat at 1 and flee at 0.5, W-learning and negotiated
        # are caught far more often than the plain program.
        Agent("eat", senses=(FOOD_DIR, FOOD_NEAR), reward=lambda s: s.env_reward > 0, strength=0.1),
        Agent("flee", senses=(PREDATOR_DIR, PREDATOR_NEAR), reward=lambda s: not s.info.get("caught", False)),
    ),
    gamma=0.6,
    q_steps=20_000,
    w_steps=10_000,
    # The problem interface's own defaults when this problem's tables were made, kept so that the
    # committed tables stand (a problem that sets none learns with the house robot's).
    **PROBLEM_BEFORE_ISSUE_36,
    program=program,
)

if __name__ == "__main__":
    from wlcli.experiment.problem_compare import main

    main(PROBLEM, spec=__file__, workers=2)  # --all: every method (about 2.5 min)
