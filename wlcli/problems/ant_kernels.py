"""Ant World's rules compiled (issue 36): one world's state in a plain int array, stepped by numba
functions that other compiled code can call in its own loop (docs/antworld.md; `wlcli.problems.ant`
is the Gymnasium env over them).

A world is `state`, an int64 array of `STATE_SIZE`: the ant's cell, whether it carries (0/1), the 3
food cells in order, the predator's cell; a cell is row * SIZE + col. Its randomness is `rng`, a
uint64 array of `RNG_SIZE`: numpy's PCG64 state, drawn from as numpy's Generator draws
(`integers(rng, n)` is `g.integers(n)`, `random(rng)` is `g.random()`), so that the env, which
copies `env.np_random` in and out (`rng_from`, `rng_into`), draws Gymnasium's numbers as before
(tests/test_ant_kernels.py checks the draws and the env against the Python reference, bit for bit).
A compiled loop over many worlds holds them as rows of two 2-d arrays. `seed_into(rng, word)` makes
in compiled code the state `default_rng(word)` starts from (Gymnasium's `reset(seed=word)`), and
`step_events`, `signals`, `program` and `hierarchy` are Ant World's part of the compiled driver
(`wlcli.problems.compiled`; `ant.ANT.kernels`).

    state, rng = new_state(), new_rng(seed); obs = np.empty(N_COMPONENTS, np.int64)
    reset(state, rng); observe(state, obs)
    reward, picked_up, delivered, caught = step(state, rng, action, CHASE)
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


# --- numpy's PCG64 and the two draws Ant World makes, on a plain uint64 array ---------------------
# numba can take a numpy Generator as an argument and draws numpy's numbers from it, but unboxing one
# costs about 20 microseconds a call (ctypes casts), more than a Python step of Ant World; and a
# Generator is no array, so a compiled loop cannot hold one per world. So a world's randomness is
# PCG64's state copied into an array (`rng_from`), stepped here as numpy's C code steps it
# (pcg64.h: the 128-bit LCG, the XSL-RR output, the buffered 32-bit half) and copied back
# (`rng_into`): the same numbers as `Generator.integers(n)` (Lemire's rejection on 32 bits) and
# `Generator.random()` (53 bits), and the same state after them.
RNG_SIZE = 6
"""A world's random state: the PCG64 state (high, low 64 bits), its increment (high, low), whether a
32-bit half is waiting, and that half."""
_ST_HI, _ST_LO, _INC_HI, _INC_LO, _HAS32, _HALF32 = range(RNG_SIZE)
_MULT_HI, _MULT_LO = np.uint64(2549297995355413924), np.uint64(4865540595714422341)
_U32, _U64_0, _U64_1 = np.uint64(0xFFFFFFFF), np.uint64(0), np.uint64(1)
_S11, _S32, _S58, _S63, _S64 = (np.uint64(k) for k in (11, 32, 58, 63, 64))
_TO_DOUBLE = 1.0 / 9007199254740992.0
_M64 = (1 << 64) - 1


def rng_from(g: np.random.Generator, rng: np.ndarray | None = None) -> np.ndarray:
    """A PCG64 Generator's state as a world's random state (into `rng` if given)."""
    s = g.bit_generator.state
    if s["bit_generator"] != "PCG64":
        raise ValueError(f"a {s['bit_generator']} generator: allowed is PCG64 (numpy's default_rng)")
    rng = np.empty(RNG_SIZE, np.uint64) if rng is None else rng
    st, inc = s["state"]["state"], s["state"]["inc"]
    rng[:] = (st >> 64, st & _M64, inc >> 64, inc & _M64, s["has_uint32"], s["uinteger"])
    return rng


def rng_into(rng: np.ndarray, g: np.random.Generator) -> None:
    """Set a PCG64 Generator to a world's random state (it goes on drawing where the world stopped)."""
    r = [int(v) for v in rng]
    g.bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {"state": (r[_ST_HI] << 64) | r[_ST_LO], "inc": (r[_INC_HI] << 64) | r[_INC_LO]},
        "has_uint32": r[_HAS32],
        "uinteger": r[_HALF32],
    }


def new_rng(seed) -> np.ndarray:
    """The random state of `np.random.default_rng(seed)`."""
    return rng_from(np.random.default_rng(seed))


@njit(cache=True)
def _mulhi(a, b):
    """The high 64 bits of the 128-bit product of two uint64."""
    a_lo, a_hi, b_lo, b_hi = a & _U32, a >> _S32, b & _U32, b >> _S32
    lo_lo, hi_lo, lo_hi = a_lo * b_lo, a_hi * b_lo, a_lo * b_hi
    cross = (lo_lo >> _S32) + (hi_lo & _U32) + lo_hi
    return a_hi * b_hi + (hi_lo >> _S32) + (cross >> _S32)


@njit(cache=True)
def _advance(rng):
    """PCG64's LCG step: state = state * MULT + inc (mod 2**128); returns the new (high, low)."""
    hi, lo = rng[_ST_HI], rng[_ST_LO]
    new_hi = _mulhi(lo, _MULT_LO) + hi * _MULT_LO + lo * _MULT_HI
    new_lo = lo * _MULT_LO
    lo = new_lo + rng[_INC_LO]
    hi = new_hi + rng[_INC_HI] + (_U64_1 if lo < new_lo else _U64_0)
    rng[_ST_HI], rng[_ST_LO] = hi, lo
    return hi, lo


@njit(cache=True)
def next_uint64(rng):
    """PCG64's next 64 bits: the LCG step, then XSL-RR of the new state."""
    hi, lo = _advance(rng)
    x, rot = hi ^ lo, hi >> _S58
    return (x >> rot) | (x << ((_S64 - rot) & _S63))


# numpy's SeedSequence (bit_generator.pyx) for one 32-bit word of entropy and no spawn key, and
# PCG64's seeding from it (pcg64.h's pcg64_set_seed): what `np.random.default_rng(word)` and
# Gymnasium's `reset(seed=word)` (seeding.np_random) start from, made in compiled code.
_INIT_A, _MULT_A = np.uint64(0x43B0D7E5), np.uint64(0x931E8875)
_INIT_B, _MULT_B = np.uint64(0x8B51F9DD), np.uint64(0x58F38DED)
_MIX_L, _MIX_R = np.uint64(0xCA01F9DD), np.uint64(0x4973F715)
_S16 = np.uint64(16)


@njit(cache=True)
def _hashmix(value, hash_const):
    """SeedSequence's hashmix on 32-bit words held in uint64: (value, the next hash constant)."""
    value = value ^ hash_const
    hash_const = (hash_const * _MULT_A) & _U32
    value = (value * hash_const) & _U32
    return value ^ (value >> _S16), hash_const


@njit(cache=True)
def _mix(x, y):
    result = (_MIX_L * x - _MIX_R * y) & _U32
    return result ^ (result >> _S16)


@njit(cache=True)
def seed_into(rng, word):
    """Set `rng` to the random state of `np.random.default_rng(word)`, 0 <= word < 2**32: the pool
    of 4 words SeedSequence mixes from it, 8 words drawn from the pool, and PCG64 seeded with the
    first two 64-bit words as its state and the last two as its stream."""
    pool = np.zeros(4, np.uint64)
    h = _INIT_A
    for i in range(4):
        pool[i], h = _hashmix(np.uint64(word) if i == 0 else _U64_0, h)
    for src in range(4):
        for dst in range(4):
            if src != dst:
                v, h = _hashmix(pool[src], h)
                pool[dst] = _mix(pool[dst], v)
    words = np.zeros(8, np.uint64)
    h = _INIT_B
    for i in range(8):
        v = pool[i % 4] ^ h
        h = (h * _MULT_B) & _U32
        v = (v * h) & _U32
        words[i] = v ^ (v >> _S16)
    seed_hi, seed_lo = words[0] | (words[1] << _S32), words[2] | (words[3] << _S32)
    inc_hi, inc_lo = words[4] | (words[5] << _S32), words[6] | (words[7] << _S32)
    rng[_ST_HI], rng[_ST_LO] = _U64_0, _U64_0
    rng[_INC_HI] = (inc_hi << _U64_1) | (inc_lo >> _S63)
    rng[_INC_LO] = (inc_lo << _U64_1) | _U64_1
    _advance(rng)
    lo = rng[_ST_LO] + seed_lo
    rng[_ST_HI] = rng[_ST_HI] + seed_hi + (_U64_1 if lo < seed_lo else _U64_0)
    rng[_ST_LO] = lo
    _advance(rng)
    rng[_HAS32], rng[_HALF32] = _U64_0, _U64_0


@njit(cache=True)
def next_uint32(rng):
    """numpy's 32-bit draw: the high half of a 64-bit draw is kept for the next one."""
    if rng[_HAS32] != _U64_0:
        rng[_HAS32] = _U64_0
        return rng[_HALF32]
    x = next_uint64(rng)
    rng[_HAS32], rng[_HALF32] = _U64_1, x >> _S32
    return x & _U32


@njit(cache=True)
def random(rng):
    """`Generator.random()`: 53 random bits as a float in [0, 1)."""
    return np.float64(next_uint64(rng) >> _S11) * _TO_DOUBLE


@njit(cache=True)
def integers(rng, n):
    """`Generator.integers(n)` for 1 <= n < 2**32: Lemire's multiply-shift with rejection on 32 bits."""
    if n == 1:
        return 0
    excl = np.uint64(n)
    m = next_uint32(rng) * excl
    leftover = m & _U32
    if leftover < excl:
        threshold = (_U32 - (excl - _U64_1)) % excl
        while leftover < threshold:
            m = next_uint32(rng) * excl
            leftover = m & _U32
    return np.int64(m >> _S32)


# --- the world -------------------------------------------------------------------------------------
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
def _free_cell(state, rng, n_food):
    """A random cell, row drawn first then column, drawn again while it is the nest, one of the
    first `n_food` food cells, the ant's or the predator's."""
    while True:
        cell = integers(rng, SIZE) * SIZE
        cell += integers(rng, SIZE)
        if cell == NEST_CELL or cell == state[ANT] or cell == state[PREDATOR]:
            continue
        taken = False
        for i in range(n_food):
            if state[FOOD + i] == cell:
                taken = True
        if not taken:
            return cell


@njit(cache=True)
def reset(state, rng):
    """A fresh world: the ant on the nest carrying nothing, the food placed one piece at a time on free
    cells, then the predator drawn until it is at least PREDATOR_SIGHT from the ant and off the food."""
    state[ANT] = NEST_CELL
    state[CARRY] = 0
    state[PREDATOR] = NEST_CELL
    for i in range(N_FOOD):
        state[FOOD + i] = _free_cell(state, rng, i)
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
        row = integers(rng, SIZE)
        state[PREDATOR] = row * SIZE + integers(rng, SIZE)


@njit(cache=True)
def step(state, rng, action, chase):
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
                state[FOOD + N_FOOD - 1] = _free_cell(state, rng, N_FOOD - 1)
                break
    if state[CARRY] == 1 and ant == NEST_CELL:
        state[CARRY] = 0
        delivered = True
        reward += DELIVERY
    p = state[PREDATOR]
    if p != ant:
        if random(rng) < chase:
            dr = np.sign(_wrap(ant // SIZE - p // SIZE))
            dc = np.sign(_wrap(ant % SIZE - p % SIZE))
        else:
            move = integers(rng, 9)
            dr, dc = _MOVES[move, 0], _MOVES[move, 1]
        p = _moved(p, dr, dc)
        state[PREDATOR] = p
    if p == ant:
        caught = True
        reward += CAUGHT
        state[CARRY] = 0
        state[ANT] = NEST_CELL
        if p == NEST_CELL:
            state[PREDATOR] = _free_cell(state, rng, N_FOOD)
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


# --- Ant World for the compiled driver (`wlcli.problems.compiled`, `wlcli.problems.ant`'s KERNELS) ---
PICKED_UP, DELIVERED, CAUGHT_EVENT = range(3)
"""Where a step's events lie in the driver's events array (1.0 where it happened)."""
N_EVENTS = 3
A_FOOD, A_HOME, A_PREDATOR = range(3)
"""The agents, in `ant.ANT`'s order."""


@njit(cache=True)
def step_events(state, rng, action, events):
    """`step` at the env's chase (CHASE), its events written into `events`: (reward, terminated),
    Ant World never terminating (its TimeLimit ends an episode)."""
    reward, picked_up, delivered, caught = step(state, rng, action, CHASE)
    events[PICKED_UP] = 1.0 if picked_up else 0.0
    events[DELIVERED] = 1.0 if delivered else 0.0
    events[CAUGHT_EVENT] = 1.0 if caught else 0.0
    return reward, False


@njit(cache=True)
def signals(events, x, y, out):
    """Each agent's reward condition in a step, as `ant.ANT`'s agents read the env's info: A_food
    picked up, A_home delivered, A_predator was not caught."""
    out[A_FOOD] = events[PICKED_UP]
    out[A_HOME] = events[DELIVERED]
    out[A_PREDATOR] = 1.0 - events[CAUGHT_EVENT]


@njit(cache=True)
def program(x, rng):
    """`ant.program` compiled (it draws nothing): away from a near predator; else home when
    carrying; else toward the food seen; else north."""
    if x[PREDATOR_NEAR] and x[PREDATOR_DIR] < 8:
        return (x[PREDATOR_DIR] + 4) % 8
    if x[CARRYING]:
        return x[NEST_DIR]
    if x[FOOD_DIR] < 9:
        return x[FOOD_DIR]
    return 0


@njit(cache=True)
def hierarchy(x):
    """`ant.hierarchy` compiled: A_predator when the predator is near, else A_home when carrying,
    else A_food."""
    if x[PREDATOR_NEAR] and x[PREDATOR_DIR] < 8:
        return A_PREDATOR
    return A_HOME if x[CARRYING] else A_FOOD


@njit(cache=True)
def _run_random(state, rng, actions, n_steps, episode_steps, chase):
    obs = np.empty(N_COMPONENTS, np.int64)
    totals = np.zeros(4)  # reward, picked up, delivered, caught
    checksum = 0
    for t in range(n_steps):
        if t % episode_steps == 0:
            reset(state, rng)
            observe(state, obs)
        reward, picked_up, delivered, caught = step(state, rng, integers(actions, 9), chase)
        observe(state, obs)
        totals[0] += reward
        totals[1] += picked_up
        totals[2] += delivered
        totals[3] += caught
        checksum = (checksum * 31 + obs[FOOD_DIR] * 1000 + obs[PREDATOR_DIR] * 10 + obs[NEST_DIR]) % 1_000_000_007
    return totals, checksum


def run_random(n_steps: int, seed: int = 0, episode_steps: int = 500, chase: float = CHASE):
    """`n_steps` of uniformly random actions in one compiled loop, a fresh world every `episode_steps`,
    observing after every step; the world draws from default_rng of the first of two seeds spawned
    from `seed`, the actions from the second. Returns the totals {reward, picked_up, delivered,
    caught} and a checksum of the observations (so that nothing is optimised away)."""
    world, acting = (new_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    totals, checksum = _run_random(new_state(), world, acting, n_steps, episode_steps, chase)
    names = ("reward", "picked_up", "delivered", "caught")
    return {k: float(v) if k == "reward" else int(v) for k, v in zip(names, totals, strict=True)}, int(checksum)
