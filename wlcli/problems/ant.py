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

The rules run compiled (`ant_kernels.py`, issue 36), on a state array that compiled loops can step
too; this env is their Gymnasium face, drawing from `self.np_random` as before, number for number.
`ANT.kernels` gives them to the compiled driver (`wlcli.problems.compiled`): its tabular methods
learn and score there, to the bit what the Python loops over this env give.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from wlcli.defaults import PROBLEM_BEFORE_ISSUE_36
from wlcli.problems import ant_kernels as kernels
from wlcli.problems.ant_kernels import (  # noqa: F401  (the rules' numbers, here for the problem's users)
    CARRYING,
    CAUGHT,
    CHASE,
    COMPONENTS,
    DELIVERY,
    FOOD_DIR,
    FOOD_SIGHT,
    MOVES,
    N_FOOD,
    NEAR,
    NEST,
    NEST_DIR,
    PREDATOR_DIR,
    PREDATOR_NEAR,
    PREDATOR_SIGHT,
    SIZE,
)
from wlcli.problems.ant_kernels import compass_direction as _direction  # noqa: F401  (the table's arithmetic)
from wlcli.problems.core import Agent, Problem, StepKernels


def offset(a, b) -> tuple[int, int]:
    """The shortest (row, col) offset from cell a to cell b on the torus."""
    return ((b[0] - a[0] + SIZE // 2) % SIZE - SIZE // 2, (b[1] - a[1] + SIZE // 2) % SIZE - SIZE // 2)


_HALF = SIZE // 2


def direction(d: tuple[int, int]) -> int:
    """0-7 the compass direction nearest an offset's (45° sectors, N first, rows grow south), 8 on the cell."""
    return int(kernels.DIRECTIONS[d[0] + _HALF, d[1] + _HALF])


def chebyshev(d) -> int:
    return max(abs(d[0]), abs(d[1]))


def _cell(value, what: str) -> int:
    """A (row, col) pair as the kernels' cell number, checked."""
    r, c = (int(v) for v in value)
    if not (0 <= r < SIZE and 0 <= c < SIZE):
        raise ValueError(f"{what} {tuple(value)!r}: allowed are (row, col) with both in 0-{SIZE - 1}")
    return r * SIZE + c


def _pair(cell) -> tuple[int, int]:
    return int(cell) // SIZE, int(cell) % SIZE


class _Food(Sequence):
    """The food cells of a world, read and written in place in its state array (`env.food[0] = (0, 5)`)."""

    def __init__(self, state: np.ndarray) -> None:
        self._state = state

    def __len__(self) -> int:
        return N_FOOD

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(N_FOOD)[i]]
        return _pair(self._state[kernels.FOOD + range(N_FOOD)[i]])

    def __setitem__(self, i: int, cell) -> None:
        self._state[kernels.FOOD + range(N_FOOD)[i]] = _cell(cell, "food")

    def __eq__(self, other) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    __hash__ = None

    def __repr__(self) -> str:
        return repr(list(self))


class AntWorldEnv(gym.Env):
    """Ant World as a Gymnasium env (`wl/AntWorld-v0`): Discrete(9) actions, MultiDiscrete observations.

    The rules run compiled (`ant_kernels`) on the world's state array; `ant`, `predator` ((row,
    col)), `carrying` and `food` (3 cells, written in place) read and set it. They draw from a copy
    of `np_random`'s state, copied in when the Generator is new or was handed out, and back when
    `np_random` is read and after every reset: reading `np_random` gives the Generator as the
    Python env left it (only the private `_np_random` lags behind between resets)."""

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, render_mode: str | None = None, chase: float = CHASE) -> None:
        self.chase = chase
        self.action_space = gym.spaces.Discrete(9)
        self.observation_space = gym.spaces.MultiDiscrete(COMPONENTS)
        self.render_mode = render_mode
        self._state = kernels.new_state()
        self._rng = np.empty(kernels.RNG_SIZE, np.uint64)
        self._rng_of: np.random.Generator | None = None  # the Generator _rng is ahead of, if any

    # -- randomness ----------------------------------------------------------------------------
    @property
    def np_random(self) -> np.random.Generator:
        if self._rng_of is not None:
            kernels.rng_into(self._rng, self._rng_of)
            self._rng_of = None  # it may draw now: copied in again at the next step
        return gym.Env.np_random.fget(self)

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        gym.Env.np_random.fset(self, value)
        self._rng_of = None

    def _draws(self) -> np.ndarray:
        """The random state the kernels draw from, copied from the Generator if it was not already."""
        g = self._np_random if self._np_random is not None else gym.Env.np_random.fget(self)
        if self._rng_of is not g:
            kernels.rng_from(g, self._rng)
            self._rng_of = g
        return self._rng

    # -- state ---------------------------------------------------------------------------------
    @property
    def ant(self) -> tuple[int, int]:
        return _pair(self._state[kernels.ANT])

    @ant.setter
    def ant(self, value) -> None:
        self._state[kernels.ANT] = _cell(value, "ant")

    @property
    def predator(self) -> tuple[int, int]:
        return _pair(self._state[kernels.PREDATOR])

    @predator.setter
    def predator(self, value) -> None:
        self._state[kernels.PREDATOR] = _cell(value, "predator")

    @property
    def carrying(self) -> bool:
        return bool(self._state[kernels.CARRY])

    @carrying.setter
    def carrying(self, value) -> None:
        self._state[kernels.CARRY] = int(bool(value))

    @property
    def food(self) -> _Food:
        return _Food(self._state)

    @food.setter
    def food(self, cells) -> None:
        cells = [_cell(c, "food") for c in cells]
        if len(cells) != N_FOOD:
            raise ValueError(f"food: {len(cells)} cells given, allowed is exactly {N_FOOD}")
        self._state[kernels.FOOD : kernels.FOOD + N_FOOD] = cells

    def observe(self) -> np.ndarray:
        obs = np.empty(kernels.N_COMPONENTS, np.int64)
        kernels.observe(self._state, obs)
        return obs

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        kernels.reset(self._state, self._draws())
        kernels.rng_into(self._rng, self._rng_of)  # the Generator in step again (env checkers read it)
        return self.observe(), {}

    def step(self, action):
        if not 0 <= int(action) < 9:
            raise ValueError(f"action {action!r}: allowed are 0-8")
        reward, picked_up, delivered, caught = kernels.step(self._state, self._draws(), int(action), float(self.chase))
        return self.observe(), reward, False, False, {"picked_up": picked_up, "delivered": delivered, "caught": caught}

    def render(self):
        food, rows = set(self.food), []
        for r in range(SIZE):
            row = ""
            for c in range(SIZE):
                cell = (r, c)
                row += ("A" if cell == self.ant else "X" if cell == self.predator else "N" if cell == NEST
                        else "o" if cell in food else ".")  # fmt: skip
            rows.append(row)
        return "\n".join(rows)


_NO_DRAWS = np.zeros(kernels.RNG_SIZE, np.uint64)
"""The compiled program's generator: it draws nothing."""


def program(x: tuple[int, ...]) -> int:
    """The plain strict hierarchy (Ant World's calibrating program): away from a near predator; else
    home when carrying; else toward the food seen; else north (the torus brings food into sight).
    The rule is the compiled one (`ant_kernels.program`), written once, called here for the Python loops."""
    return int(kernels.program(np.asarray(x, dtype=np.int64), _NO_DRAWS))


def hierarchy(x: tuple[int, ...]) -> int:
    """The program's order as a fixed switch over the agents (`agent-hierarchy`): A_predator when the
    predator is near, else A_home when carrying, else A_food (`ant_kernels.hierarchy`, the one rule)."""
    return int(kernels.hierarchy(np.asarray(x, dtype=np.int64)))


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
    # The problem interface's own defaults when this problem's tables were made, kept so that the
    # committed tables stand (a problem that sets none learns with the house robot's).
    **PROBLEM_BEFORE_ISSUE_36,
    program=program,
    hierarchy=hierarchy,
    # The same rules compiled: the tabular methods learn and score in the compiled driver
    # (wlcli.problems.compiled), to the bit what the loops over the env above give.
    kernels=StepKernels(
        reset=kernels.reset,
        step=kernels.step_events,
        observe=kernels.observe,
        signals=kernels.signals,
        state_size=kernels.STATE_SIZE,
        events=kernels.N_EVENTS,
        episode_limit=500,
        program=kernels.program,
        hierarchy=kernels.hierarchy,
    ),
)
"""Ant World behind the problem interface: its three agents, its program, the house robot's gamma."""

PROBLEM = ANT
"""As `wl problem wlcli/problems/ant.py --max-steps 500` looks for it."""
