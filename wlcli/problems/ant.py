"""Ant World (issue 25; the paper's closing movie: "an animat must collect food while avoiding moving
predators"), as a problem behind `wlcli.problems` (docs/antworld.md; every choice here is [ours]).

    env = gymnasium.make("wl/AntWorld-v0")       # or AntWorldEnv()
    ANT.check(); learnt = learn(ANT, "negotiated", seed=1)

A 12 x 12 torus with a nest at its centre, 3 pieces of food and one predator. The ant moves one cell
in one of 8 directions or stays. Stepping on food while carrying nothing picks it up (a new piece
appears on a random free cell); stepping on the nest while carrying delivers it: +1. The predator
then steps one cell toward the ant with chance 0.7, else a random step; if it reaches the ant's
cell, the ant is caught: -10, the food it carried is lost, and it is back on the nest.

It senses (the observation, 5 components): the nearest food within Chebyshev distance 5 (its
direction 0-7, 8 on it, 9 none), whether it carries, the nest's direction (0-7, 8 on it; always
known), the predator within distance 4 (0-7, 8, 9 none), and whether the predator is within 2.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from wlcli.problems.core import Agent, Problem

SIZE = 12
NEST = (6, 6)
N_FOOD = 3
FOOD_SIGHT = 5
PREDATOR_SIGHT = 4
NEAR = 2
CHASE = 0.7
DELIVERY, CAUGHT = 1.0, -10.0
MOVES = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (0, 0))  # N, NE, ..., stay
FOOD_DIR, CARRYING, NEST_DIR, PREDATOR_DIR, PREDATOR_NEAR = range(5)
COMPONENTS = (10, 2, 9, 10, 2)


def offset(a, b) -> tuple[int, int]:
    """The shortest (row, col) offset from cell a to cell b on the torus."""
    return ((b[0] - a[0] + SIZE // 2) % SIZE - SIZE // 2, (b[1] - a[1] + SIZE // 2) % SIZE - SIZE // 2)


def _direction(d: tuple[int, int]) -> int:
    if d == (0, 0):
        return 8
    cos = [(d[0] * m[0] + d[1] * m[1]) / (np.hypot(*d) * np.hypot(*m)) for m in MOVES[:8]]
    return int(np.argmax(cos))


_HALF = SIZE // 2
_DIRECTIONS = [[_direction((dr, dc)) for dc in range(-_HALF, _HALF)] for dr in range(-_HALF, _HALF)]
"""Every torus offset's direction, worked out once (the same arithmetic, looked up per step)."""


def direction(d: tuple[int, int]) -> int:
    """0-7 the compass direction nearest an offset's (45° sectors, N first, rows grow south), 8 on the cell."""
    return _DIRECTIONS[d[0] + _HALF][d[1] + _HALF]


def chebyshev(d) -> int:
    return max(abs(d[0]), abs(d[1]))


class AntWorldEnv(gym.Env):
    """Ant World as a Gymnasium env (`wl/AntWorld-v0`): Discrete(9) actions, MultiDiscrete observations."""

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, render_mode: str | None = None, chase: float = CHASE) -> None:
        self.chase = chase
        self.action_space = gym.spaces.Discrete(9)
        self.observation_space = gym.spaces.MultiDiscrete(COMPONENTS)
        self.render_mode = render_mode

    # -- state ---------------------------------------------------------------------------------
    def _free_cell(self) -> tuple[int, int]:
        while True:
            cell = (int(self.np_random.integers(SIZE)), int(self.np_random.integers(SIZE)))
            if cell != NEST and cell not in self.food and cell != self.ant and cell != self.predator:
                return cell

    def observe(self) -> np.ndarray:
        seen = [offset(self.ant, f) for f in self.food if chebyshev(offset(self.ant, f)) <= FOOD_SIGHT]
        food = direction(min(seen, key=lambda d: (d[0] ** 2 + d[1] ** 2, d))) if seen else 9
        p = offset(self.ant, self.predator)
        pred = direction(p) if chebyshev(p) <= PREDATOR_SIGHT else 9
        return np.array([food, int(self.carrying), direction(offset(self.ant, NEST)), pred, int(chebyshev(p) <= NEAR)])

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.ant, self.carrying, self.food, self.predator = NEST, False, [], NEST
        for _ in range(N_FOOD):  # one by one, so that no two pieces share a cell
            self.food.append(self._free_cell())
        while chebyshev(offset(self.ant, self.predator)) < PREDATOR_SIGHT or self.predator in self.food:
            self.predator = (int(self.np_random.integers(SIZE)), int(self.np_random.integers(SIZE)))
        return self.observe(), {}

    def step(self, action):
        if not 0 <= int(action) < 9:
            raise ValueError(f"action {action!r}: allowed are 0-8")
        g = self.np_random
        events = {"picked_up": False, "delivered": False, "caught": False}
        dr, dc = MOVES[int(action)]
        self.ant = ((self.ant[0] + dr) % SIZE, (self.ant[1] + dc) % SIZE)
        reward = 0.0
        if not self.carrying and self.ant in self.food:
            self.food.remove(self.ant)
            self.carrying = True
            events["picked_up"] = True
            self.food.append(self._free_cell())
        if self.carrying and self.ant == NEST:
            self.carrying = False
            events["delivered"] = True
            reward += DELIVERY
        if self.predator != self.ant:  # an ant that walked onto the predator is caught below
            if g.random() < self.chase:
                d = offset(self.predator, self.ant)
                step = (int(np.sign(d[0])), int(np.sign(d[1])))
            else:
                step = MOVES[int(g.integers(9))]
            self.predator = ((self.predator[0] + step[0]) % SIZE, (self.predator[1] + step[1]) % SIZE)
        if self.predator == self.ant:
            events["caught"] = True
            reward += CAUGHT
            self.carrying = False
            self.ant = NEST
            if self.predator == NEST:  # it does not wait on the nest
                self.predator = self._free_cell()
        return self.observe(), reward, False, False, events

    def render(self):
        rows = []
        for r in range(SIZE):
            row = ""
            for c in range(SIZE):
                cell = (r, c)
                row += ("A" if cell == self.ant else "X" if cell == self.predator else "N" if cell == NEST
                        else "o" if cell in self.food else ".")  # fmt: skip
            rows.append(row)
        return "\n".join(rows)


def program(x: tuple[int, ...]) -> int:
    """The plain strict hierarchy (Ant World's calibrating program): away from a near predator; else
    home when carrying; else toward the food seen; else north (the torus brings food into sight)."""
    if x[PREDATOR_NEAR] and x[PREDATOR_DIR] < 8:
        return (x[PREDATOR_DIR] + 4) % 8
    if x[CARRYING]:
        return x[NEST_DIR]
    if x[FOOD_DIR] < 9:
        return x[FOOD_DIR]
    return 0


def hierarchy(x: tuple[int, ...]) -> int:
    """The program's order as a fixed switch over the agents (`agent-hierarchy`): A_predator when the
    predator is near, else A_home when carrying, else A_food."""
    if x[PREDATOR_NEAR] and x[PREDATOR_DIR] < 8:
        return 2
    return 1 if x[CARRYING] else 0


ANT = Problem(
    name="ant",
    make_env=lambda: gym.wrappers.TimeLimit(AntWorldEnv(), max_episode_steps=500),
    components=COMPONENTS,
    observe=lambda obs, env: tuple(int(v) for v in obs),
    agents=(
        # Strengths [ours], fixed before any method ran: in the ratio of the points a delivery (+1)
        # and a catch (-10) are worth, the food and home agents sharing the delivery's.
        Agent("A_food", senses=(FOOD_DIR, CARRYING), reward=lambda s: s.info["picked_up"], strength=0.1),
        Agent("A_home", senses=(NEST_DIR, CARRYING), reward=lambda s: s.info["delivered"], strength=0.1),
        Agent("A_predator", senses=(PREDATOR_DIR, PREDATOR_NEAR), reward=lambda s: not s.info["caught"]),
    ),
    gamma=0.6,
    episode_steps=500,
    q_steps=30_000,
    w_steps=10_000,
    # The learners over the whole observation (3,600 states x 9 actions): 100,000 steps, about 3 a
    # state-action. At 30,000 (the Q phase's length, tried first) q-table, q, hierarchical and
    # w-learning-full all scored far below the plain program and most below -30 (docs/antworld.md).
    full_steps=100_000,
    program=program,
    hierarchy=hierarchy,
)
"""Ant World behind the problem interface: its three agents, its program, the house robot's gamma."""

PROBLEM = ANT
"""As `wl problem wlcli/problems/ant.py --max-steps 500` looks for it."""
