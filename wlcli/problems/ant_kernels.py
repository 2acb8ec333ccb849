"""Ant World's rules compiled (issue 36): one world's state in a plain int array, stepped by numba
functions that other compiled code can call in its own loop (docs/antworld.md; `wlcli.problems.ant`
is the Gymnasium env over them).

A world is `state`, an int64 array of `STATE_SIZE`: the ant's cell, whether it carries (0/1), the 3
food cells in order, the predator's cell; a cell is row * SIZE + col. Its randomness is a numpy
Generator passed in (Gymnasium's `env.np_random`): numba's Generator methods run NumPy's own
algorithms on the Generator's bit generator, so `g.integers(0, n)` and `g.random()` here draw the
very numbers `g.integers(n)` and `g.random()` draw in Python and move the same state
(tests/test_ant_kernels.py checks the stream and the env against the Python reference, bit for bit).

    state = new_state(); obs = np.empty(N_COMPONENTS, np.int64)
    reset(state, g); observe(state, obs)
    reward, picked_up, delivered, caught = step(state, g, action, CHASE)
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
N_COMPONENTS = len(COMPONENTS)

ANT, CARRY, FOOD, PREDATOR = 0, 1, 2, 2 + N_FOOD
"""Where each part of a world sits in its state array (the food takes FOOD .. FOOD + N_FOOD - 1)."""
STATE_SIZE = PREDATOR + 1
NEST_CELL = NEST[0] * SIZE + NEST[1]
_HALF = SIZE // 2


def compass_direction(d: tuple[int, int]) -> int:
    """The compass direction (0-7, N first, rows grow south) whose unit step is nearest an offset's
    angle (largest cosine, the first of a tie), 8 for no offset: the arithmetic `DIRECTIONS` holds."""
    if d == (0, 0):
        return 8
    cos = [(d[0] * m[0] + d[1] * m[1]) / (np.hypot(*d) * np.hypot(*m)) for m in MOVES[:8]]
    return int(np.argmax(cos))


DIRECTIONS = np.array(
    [[compass_direction((dr, dc)) for dc in range(-_HALF, _HALF)] for dr in range(-_HALF, _HALF)], np.int64
)
"""Every torus offset's direction, worked out once: DIRECTIONS[dr + SIZE // 2, dc + SIZE // 2]."""
_MOVES = np.array(MOVES, np.int64)


def new_state() -> np.ndarray:
    """An empty world's state array (`reset` fills it)."""
    return np.zeros(STATE_SIZE, np.int64)


@njit(cache=True)
def _wrap(d):
    """A row or column difference as the shortest offset on the torus, -SIZE // 2 .. SIZE // 2 - 1."""
    return (d + _HALF + SIZE) % SIZE - _HALF


@njit(cache=True)
def _chebyshev(dr, dc):
    return max(abs(dr), abs(dc))


@njit(cache=True)
def _moved(cell, dr, dc):
    return ((cell // SIZE + dr) % SIZE) * SIZE + (cell % SIZE + dc) % SIZE


@njit(cache=True)
def _free_cell(state, g, n_food):
    """A random cell, row drawn first then column, drawn again while it is the nest, one of the
    first `n_food` food cells, the ant's or the predator's."""
    while True:
        cell = g.integers(0, SIZE) * SIZE
        cell += g.integers(0, SIZE)
        if cell == NEST_CELL or cell == state[ANT] or cell == state[PREDATOR]:
            continue
        taken = False
        for i in range(n_food):
            if state[FOOD + i] == cell:
                taken = True
        if not taken:
            return cell


@njit(cache=True)
def reset(state, g):
    """A fresh world: the ant on the nest carrying nothing, the food placed one piece at a time on free
    cells, then the predator drawn until it is at least PREDATOR_SIGHT from the ant and off the food."""
    state[ANT] = NEST_CELL
    state[CARRY] = 0
    state[PREDATOR] = NEST_CELL
    for i in range(N_FOOD):
        state[FOOD + i] = _free_cell(state, g, i)
    while True:
        p = state[PREDATOR]
        a = state[ANT]
        far = _chebyshev(_wrap(p // SIZE - a // SIZE), _wrap(p % SIZE - a % SIZE)) >= PREDATOR_SIGHT
        on_food = False
        for i in range(N_FOOD):
            if state[FOOD + i] == p:
                on_food = True
        if far and not on_food:
            return
        row = g.integers(0, SIZE)
        state[PREDATOR] = row * SIZE + g.integers(0, SIZE)


@njit(cache=True)
def step(state, g, action, chase):
    """The ant takes `action` (0-8, unchecked here); returns (reward, picked_up, delivered, caught).

    It moves; onto food while empty-handed it picks it up (the piece leaves the list, a new one is
    drawn onto a free cell at its end); onto the nest while carrying it delivers (DELIVERY). The
    predator, unless the ant walked onto it, steps toward the ant with chance `chase` (one draw
    always), else one random move of 9; on the ant's cell it catches it (CAUGHT): the ant is back on
    the nest empty-handed, and a predator left on the nest is moved to a free cell."""
    picked_up = delivered = caught = False
    ant = _moved(state[ANT], _MOVES[action, 0], _MOVES[action, 1])
    state[ANT] = ant
    reward = 0.0
    if state[CARRY] == 0:
        for i in range(N_FOOD):
            if state[FOOD + i] == ant:
                for j in range(i, N_FOOD - 1):
                    state[FOOD + j] = state[FOOD + j + 1]
                state[CARRY] = 1
                picked_up = True
                state[FOOD + N_FOOD - 1] = _free_cell(state, g, N_FOOD - 1)
                break
    if state[CARRY] == 1 and ant == NEST_CELL:
        state[CARRY] = 0
        delivered = True
        reward += DELIVERY
    p = state[PREDATOR]
    if p != ant:
        if g.random() < chase:
            dr = np.sign(_wrap(ant // SIZE - p // SIZE))
            dc = np.sign(_wrap(ant % SIZE - p % SIZE))
        else:
            move = g.integers(0, 9)
            dr, dc = _MOVES[move, 0], _MOVES[move, 1]
        p = _moved(p, dr, dc)
        state[PREDATOR] = p
    if p == ant:
        caught = True
        reward += CAUGHT
        state[CARRY] = 0
        state[ANT] = NEST_CELL
        if p == NEST_CELL:
            state[PREDATOR] = _free_cell(state, g, N_FOOD)
    return reward, picked_up, delivered, caught


@njit(cache=True)
def observe(state, obs):
    """Write what the ant senses into obs[0:5] (FOOD_DIR .. PREDATOR_NEAR): the nearest food within
    FOOD_SIGHT (Chebyshev) by squared distance, then offset, its direction (9 none); carrying; the
    nest's direction; the predator's within PREDATOR_SIGHT (9 none); the predator within NEAR."""
    ar, ac = state[ANT] // SIZE, state[ANT] % SIZE
    food = 9
    best_d2 = best_r = best_c = 0
    for i in range(N_FOOD):
        f = state[FOOD + i]
        dr, dc = _wrap(f // SIZE - ar), _wrap(f % SIZE - ac)
        if _chebyshev(dr, dc) > FOOD_SIGHT:
            continue
        d2 = dr * dr + dc * dc
        if food == 9 or (d2, dr, dc) < (best_d2, best_r, best_c):
            best_d2, best_r, best_c = d2, dr, dc
            food = DIRECTIONS[dr + _HALF, dc + _HALF]
    obs[FOOD_DIR] = food
    obs[CARRYING] = state[CARRY]
    obs[NEST_DIR] = DIRECTIONS[_wrap(NEST[0] - ar) + _HALF, _wrap(NEST[1] - ac) + _HALF]
    pr, pc = _wrap(state[PREDATOR] // SIZE - ar), _wrap(state[PREDATOR] % SIZE - ac)
    far = _chebyshev(pr, pc)
    obs[PREDATOR_DIR] = DIRECTIONS[pr + _HALF, pc + _HALF] if far <= PREDATOR_SIGHT else 9
    obs[PREDATOR_NEAR] = 1 if far <= NEAR else 0


@njit(cache=True)
def _run_random(state, g, actions, n_steps, episode_steps, chase):
    obs = np.empty(N_COMPONENTS, np.int64)
    totals = np.zeros(4)  # reward, picked up, delivered, caught
    checksum = 0
    for t in range(n_steps):
        if t % episode_steps == 0:
            reset(state, g)
            observe(state, obs)
        reward, picked_up, delivered, caught = step(state, g, actions.integers(0, 9), chase)
        observe(state, obs)
        totals[0] += reward
        totals[1] += picked_up
        totals[2] += delivered
        totals[3] += caught
        checksum = (checksum * 31 + obs[FOOD_DIR] * 1000 + obs[PREDATOR_DIR] * 10 + obs[NEST_DIR]) % 1_000_000_007
    return totals, checksum


def run_random(n_steps: int, seed: int = 0, episode_steps: int = 500, chase: float = CHASE):
    """`n_steps` of uniformly random actions in one compiled loop, a fresh world every `episode_steps`
    (the world's draws from default_rng(seed), the actions' from a second Generator spawned from the
    same seed), observing after every step. Returns the totals {reward, picked_up, delivered, caught}
    and a checksum of the observations (so that nothing is optimised away)."""
    world, acting = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    totals, checksum = _run_random(new_state(), world, acting, n_steps, episode_steps, chase)
    names = ("reward", "picked_up", "delivered", "caught")
    return {k: float(v) if k == "reward" else int(v) for k, v in zip(names, totals, strict=True)}, int(checksum)
