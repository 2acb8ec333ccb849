"""The house robot world as numba kernels over a batch of worlds.

Every function here works on world `b` of a batch held in a `WorldArrays` tuple (see
`wlcli.world.engine`). The per-step functions (`step_world`, `sense_world`) are plain
`@njit` functions so that other kernels (the agents' learning loops) can call them inside
their own compiled loops; `step_range` and `reset_range` are the batched entry points.

Randomness: each world owns one 64-bit SplitMix64 state (`rng[b]`), seeded from that world's
child `SeedSequence`. No kernel touches a global generator, so world b of a batch and the same
world stepped alone draw the same numbers, and threads never share a stream.

Cell flags (`cells[b, cell]`, cell = row * width + col, rows grow southwards) are bits:
WALL, DOOR, PLUG, DIRT, FIRE.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# --- cell flags -------------------------------------------------------------------------
WALL = np.uint8(1)
DOOR = np.uint8(2)
PLUG = np.uint8(4)
DIRT = np.uint8(8)
FIRE = np.uint8(16)

# --- per-world scalars: columns of ws[b, :] ---------------------------------------------
WS_ANIMAT = 0  # the animat's cell
WS_BAG = 1  # dirt in the bag
WS_PREV_W = 2  # wall direction sensed last step (for the wall events)
WS_FIRE_N = 3  # burning cells (length of the fire list)
WS_N_DOORS = 4
WS_PLUG = 5
WS_N_IGN = 6  # cells where a fire may start
WS_STEP = 7
WS_LAST_ACTION = 8
WS_LARGE_RUN = 9  # consecutive steps the fire has been large (the burn-down rule, `burn_after`)
WS_FIELDS = 10

# --- per-human fields: hum[b, slot, :] --------------------------------------------------
H_PRESENT = 0
H_POS = 1
H_FAMILY = 2
H_TARGET = 3  # index of the door it is bound for
H_IDENT = 4
H_FIELDS = 5

# --- state components (SPEC §3) ---------------------------------------------------------
S_D, S_I, S_P, S_W, S_H, S_C, S_F, S_WF = range(8)
STATE_NVEC = np.array([10, 2, 10, 10, 10, 3, 10, 2], dtype=np.int64)
NONE_VISIBLE = 9
HERE = 8

# --- events (SPEC §2, §5): columns of events[b, :] --------------------------------------
E_PICKED_DIRT = 0
E_PUT_OUT_FIRE = 1
E_ARRIVED_PLUG = 2
E_EMPTIED_BAG = 3  # arrived at the plug with a non-empty bag
E_IN_WAY_OF_FAMILY = 4
E_MADE_ID = 5
E_LOST_SIGHT_OF_WALL = 6
E_WALL_SAME_DIRECTION = 7
E_STRANGER_VISIBLE = 8  # the nearest visible human is an identified stranger
E_FAMILY_HERE = 9  # an identified family member within distance 1
E_STRANGER_UNSEEN = 10
E_FIRE_EXISTS = 11
E_FIRE_LARGE = 12
E_STUCK = 13  # the chosen action was a move, and the animat is where it was
E_STAYED = 14  # the chosen action was 8, stay still
E_BURNT_DOWN = 15  # the fire stayed large for `burn_after` steps: the house burnt down and starts again
N_EVENTS = 16

# Action a in 0..7 moves by (DR[a], DC[a]); 8 stays still.
DR = np.array([-1, -1, 0, 1, 1, 1, 0, -1, 0], dtype=np.int64)
DC = np.array([0, 1, 1, 1, 0, -1, -1, -1, 0], dtype=np.int64)
N_ACTIONS = 9
STAY = 8


# --- random numbers ---------------------------------------------------------------------
@njit(cache=True, inline="always")
def next_u64(rng, b):
    """SplitMix64: advance world b's state and return 64 random bits."""
    z = rng[b] + np.uint64(0x9E3779B97F4A7C15)
    rng[b] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def rand_float(rng, b):
    """Uniform float in [0, 1) with 53 random bits."""
    return float(next_u64(rng, b) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always")
def rand_int(rng, b, n):
    """Uniform integer in [0, n), n >= 1 (bias below 2**-40 for the n used here)."""
    return min(int(rand_float(rng, b) * n), n - 1)


# --- geometry ---------------------------------------------------------------------------
ROW_SHIFT = 40
"""`row_of` divides by the width as a multiply and a shift: exact for cells and widths below 2**CELL_BITS."""
CELL_BITS = 20
"""Every cell index is below 2**CELL_BITS (WorldConfig allows grids up to 1024 a side)."""


def row_magic(width: int) -> int:
    """ceil(2**ROW_SHIFT / width): the multiplier of `row_of` (Params.row_magic)."""
    return -(-(1 << ROW_SHIFT) // width)


@njit(cache=True, inline="always")
def row_of(cell, prm):
    """cell // width for 0 <= cell < 2**20, without a division (a step divided ~30 times, a third
    of its time). With m = ceil(2**40 / width), cell * m / 2**40 exceeds cell / width by less than
    cell / 2**40 < 1 / width, so its floor is the quotient's."""
    return (cell * prm.row_magic) >> ROW_SHIFT


@njit(cache=True, inline="always")
def row_col(cell, prm):
    """(cell // width, cell % width) by `row_of`."""
    r = row_of(cell, prm)
    return r, cell - r * prm.width


def direction_code(dr: int, dc: int) -> int:
    """Compass sector 0-7 of the offset (45° sectors centred on N, NE, ..., NW), 8 for (0, 0)."""
    if dr == 0 and dc == 0:
        return HERE
    angle = math.degrees(math.atan2(dc, -dr)) % 360.0
    return int(math.floor((angle + 22.5) / 45.0)) % 8


def offset_tables(radius: int, code_radius: int):
    """Offsets within Chebyshev `radius`, sorted nearest first (Euclidean, ties row-major).

    Returns (off_dr[K], off_dc[K], off_index[2R+1, 2R+1], dir_code[2C+1, 2C+1]) with
    K = (2R+1)**2; off_index maps (dr + R, dc + R) to k, and dir_code holds the direction
    code of every offset within `code_radius`. Sorting by (dr² + dc², dr, dc) is the tie rule of
    SPEC §3 (lowest cell index first), since |dc| < width.
    """
    offsets = [(dr, dc) for dr in range(-radius, radius + 1) for dc in range(-radius, radius + 1)]
    offsets.sort(key=lambda o: (o[0] * o[0] + o[1] * o[1], o[0], o[1]))
    off_dr = np.array([o[0] for o in offsets], dtype=np.int64)
    off_dc = np.array([o[1] for o in offsets], dtype=np.int64)
    off_index = np.zeros((2 * radius + 1, 2 * radius + 1), dtype=np.int64)
    for k, (dr, dc) in enumerate(offsets):
        off_index[dr + radius, dc + radius] = k
    side = 2 * code_radius + 1
    dir_code = np.zeros((side, side), dtype=np.int64)
    for dr in range(-code_radius, code_radius + 1):
        for dc in range(-code_radius, code_radius + 1):
            dir_code[dr + code_radius, dc + code_radius] = direction_code(dr, dc)
    return off_dr, off_dc, off_index, dir_code


@njit(cache=True)
def clear_line(cells, b, width, r0, c0, r1, c1):
    """True if no cell strictly between (r0, c0) and (r1, c1) on the Bresenham line is a wall."""
    dr = abs(r1 - r0)
    dc = abs(c1 - c0)
    sr = 1 if r1 > r0 else -1
    sc = 1 if c1 > c0 else -1
    err = dc - dr
    r = r0
    c = c0
    while True:
        e2 = 2 * err
        if e2 > -dr:
            err -= dr
            c += sc
        if e2 < dc:
            err += dc
            r += sr
        if r == r1 and c == c1:
            return True
        if cells[b, r * width + c] & WALL:
            return False


@njit(cache=True, inline="always")
def visible_k(vis, b, cell, k):
    """Bit k of the visibility mask of `cell`: offset k is in the grid and in clear sight."""
    return (vis[b, cell, k >> 6] >> np.uint64(k & 63)) & np.uint64(1)


@njit(cache=True)
def _fill_sight_paths(off_dr, off_dc, radius, grid, paths):
    """paths[k] gets bit j when offset j lies strictly between the centre and offset k on the
    line `clear_line` walks: a single wall at j, in an empty grid, blocks the sight of k."""
    side = 2 * radius + 1
    for j in range(1, off_dr.shape[0]):
        cell = (off_dr[j] + radius) * side + off_dc[j] + radius
        grid[0, cell] = WALL
        for k in range(1, off_dr.shape[0]):
            if not clear_line(grid, 0, side, radius, radius, off_dr[k] + radius, off_dc[k] + radius):
                paths[k, j >> 6] |= np.uint64(1) << np.uint64(j & 63)
        grid[0, cell] = 0


def sight_paths(off_dr: np.ndarray, off_dc: np.ndarray, radius: int) -> np.ndarray:
    """[K, words] uint64: for each offset k, the offsets on its line of sight (ends excluded).

    A line's cells depend only on its offset, not on where it starts, so one table serves
    every cell of every house: offset k of a cell is in clear sight iff none of the walls among
    that cell's offsets has a bit in paths[k] (`precompute_house`). Built from `clear_line`
    itself, so the two cannot disagree on a tie.
    """
    words = (len(off_dr) + 63) // 64
    paths = np.zeros((len(off_dr), words), np.uint64)
    side = 2 * radius + 1
    _fill_sight_paths(off_dr, off_dc, radius, np.zeros((1, side * side), np.uint8), paths)
    return paths


# --- house generation -------------------------------------------------------------------
@njit(cache=True)
def _connected(cells, b, height, width, queue, seen):
    """True if every non-wall cell reaches every other by 8-neighbour moves."""
    n = height * width
    total = 0
    start = -1
    for cell in range(n):
        seen[cell] = 0
        if not (cells[b, cell] & WALL):
            total += 1
            if start < 0:
                start = cell
    if total == 0:
        return False
    head = 0
    tail = 1
    queue[0] = start
    seen[start] = 1
    while head < tail:
        cell = queue[head]
        head += 1
        r = cell // width
        c = cell % width
        for a in range(8):
            rr = r + DR[a]
            cc = c + DC[a]
            if 0 <= rr < height and 0 <= cc < width:
                nxt = rr * width + cc
                if not seen[nxt] and not (cells[b, nxt] & WALL):
                    seen[nxt] = 1
                    queue[tail] = nxt
                    tail += 1
    return tail == total


@njit(cache=True)
def generate_house(b, w, prm):
    """Draw world b's layout (doors, internal walls, plug) until it is connected. False if never."""
    height = prm.height
    width = prm.width
    ring = w.scratch[b, 0]  # preallocated, so that a hot kernel may draw new houses
    queue = w.scratch[b, 1]
    seen = w.scratch[b, 2]
    candidates = w.scratch[b, 3]
    for _attempt in range(prm.house_attempts):
        n_ring = 0
        for r in range(height):
            for c in range(width):
                cell = r * width + c
                on_ring = r == 0 or r == height - 1 or c == 0 or c == width - 1
                w.cells[b, cell] = WALL if on_ring else 0
                corner = (r == 0 or r == height - 1) and (c == 0 or c == width - 1)
                if on_ring and not corner:
                    ring[n_ring] = cell
                    n_ring += 1
        n_doors = prm.doors_min + rand_int(w.rng, b, prm.doors_max - prm.doors_min + 1)
        for j in range(n_doors):  # partial Fisher-Yates: distinct ring cells
            k = j + rand_int(w.rng, b, n_ring - j)
            ring[j], ring[k] = ring[k], ring[j]
            w.cells[b, ring[j]] = DOOR
            w.doors[b, j] = ring[j]
        for _s in range(prm.internal_walls):
            length = prm.wall_length_min + rand_int(w.rng, b, prm.wall_length_max - prm.wall_length_min + 1)
            if rand_int(w.rng, b, 2) == 0:  # horizontal
                r = 1 + rand_int(w.rng, b, height - 2)
                c0 = 1 + rand_int(w.rng, b, width - 2 - length + 1)
                for c in range(c0, c0 + length):
                    w.cells[b, r * width + c] = WALL
            else:
                c = 1 + rand_int(w.rng, b, width - 2)
                r0 = 1 + rand_int(w.rng, b, height - 2 - length + 1)
                for r in range(r0, r0 + length):
                    w.cells[b, r * width + c] = WALL
        if not _connected(w.cells, b, height, width, queue, seen):
            continue
        n_cand = 0
        for r in range(1, height - 1):
            for c in range(1, width - 1):
                cell = r * width + c
                if w.cells[b, cell] & WALL:
                    continue
                near_door = False
                for j in range(n_doors):
                    d = w.doors[b, j]
                    if abs(d // width - r) <= 1 and abs(d % width - c) <= 1:
                        near_door = True
                if not near_door:
                    candidates[n_cand] = cell
                    n_cand += 1
        if n_cand == 0:
            continue
        plug = candidates[rand_int(w.rng, b, n_cand)]
        w.cells[b, plug] |= PLUG
        w.ws[b, WS_PLUG] = plug
        w.ws[b, WS_N_DOORS] = n_doors
        return True
    return False


@njit(cache=True)
def precompute_house(b, w, prm, off_dr, off_dc, off_index, dir_code):
    """Tables that never change within a house: door distances, sight masks, wall and plug codes."""
    height = prm.height
    width = prm.width
    n = height * width
    radius = prm.vision_radius
    code_r = prm.code_radius
    queue = w.scratch[b, 1]
    # Shortest 8-neighbour path lengths to every door (the humans' routes).
    for j in range(w.ws[b, WS_N_DOORS]):
        for cell in range(n):
            w.door_dist[b, j, cell] = 32767
        start = w.doors[b, j]
        w.door_dist[b, j, start] = 0
        queue[0] = start
        head = 0
        tail = 1
        while head < tail:
            cell = queue[head]
            head += 1
            r = cell // width
            c = cell % width
            for a in range(8):
                rr = r + DR[a]
                cc = c + DC[a]
                if 0 <= rr < height and 0 <= cc < width:
                    nxt = rr * width + cc
                    if w.door_dist[b, j, nxt] == 32767 and not (w.cells[b, nxt] & WALL):
                        w.door_dist[b, j, nxt] = w.door_dist[b, j, cell] + 1
                        queue[tail] = nxt
                        tail += 1
    # Visibility bitmask per cell over the sorted offsets; nearest visible wall; the plug.
    # Offset k is in clear sight when no wall among the cell's offsets lies on its line
    # (w.sight_paths[k], one table for all cells): the walls' bits, then one AND per offset. The
    # nearest visible wall is the lowest offset both visible and a wall. Wall cells get no sight
    # (the animat never stands on one, and only the animat's cell is ever read).
    plug = w.ws[b, WS_PLUG]
    pr = plug // width
    pc = plug % width
    words = w.vis.shape[2]
    walls = w.sight_walls[b]
    for cell in range(n):
        for word in range(words):
            w.vis[b, cell, word] = 0
        w.wall_code[b, cell] = NONE_VISIBLE
        w.plug_code[b, cell] = NONE_VISIBLE
        if w.cells[b, cell] & WALL:
            continue
        r = cell // width
        c = cell % width
        r_lo, r_hi = max(-radius, -r), min(radius, height - 1 - r)
        c_lo, c_hi = max(-radius, -c), min(radius, width - 1 - c)
        for word in range(words):
            walls[word] = 0
        for dr in range(r_lo, r_hi + 1):
            row = (r + dr) * width + c
            for dc in range(c_lo, c_hi + 1):
                if w.cells[b, row + dc] & WALL:
                    k = off_index[dr + radius, dc + radius]
                    walls[k >> 6] |= np.uint64(1) << np.uint64(k & 63)
        for dr in range(r_lo, r_hi + 1):
            for dc in range(c_lo, c_hi + 1):
                k = off_index[dr + radius, dc + radius]
                clear = True
                for word in range(words):
                    if walls[word] & w.sight_paths[k, word]:
                        clear = False
                        break
                if clear:
                    w.vis[b, cell, k >> 6] |= np.uint64(1) << np.uint64(k & 63)
        for word in range(words):
            seen = w.vis[b, cell, word] & walls[word]
            if seen:
                k = word * 64
                while not (seen & np.uint64(1)):
                    seen >>= np.uint64(1)
                    k += 1
                w.wall_code[b, cell] = dir_code[off_dr[k] + code_r, off_dc[k] + code_r]
                break
        if abs(pr - r) <= radius and abs(pc - c) <= radius:  # the plug's sight bit says it all
            if visible_k(w.vis, b, cell, off_index[pr - r + radius, pc - c + radius]):
                w.plug_code[b, cell] = dir_code[pr - r + code_r, pc - c + code_r]
    # Cells where a fire may start: free interior cells other than the plug.
    n_ign = 0
    for cell in range(n):
        w.ign_index[b, cell] = -1
        r = cell // width
        c = cell % width
        interior = 0 < r < height - 1 and 0 < c < width - 1
        if interior and not (w.cells[b, cell] & WALL) and cell != plug:
            w.ign_list[b, n_ign] = cell
            w.ign_index[b, cell] = n_ign
            n_ign += 1
    w.ws[b, WS_N_IGN] = n_ign


@njit(cache=True)
def reset_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs):
    """New house for world b (from its own generator), the start state of SPEC §1, sensed into obs[b]."""
    if not generate_house(b, w, prm):
        return False
    precompute_house(b, w, prm, off_dr, off_dc, off_index, dir_code)
    start_state(b, w, prm)
    sense_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs)
    w.ws[b, WS_PREV_W] = obs[b, S_W]
    return True


@njit(cache=True, inline="always")
def start_state(b, w, prm):
    """The start state of SPEC §1 in world b's house as it stands: animat on the plug, bag empty,
    nothing burning, no humans, `initial_dirt` dirt cells drawn afresh (any dirt left is swept)."""
    plug = w.ws[b, WS_PLUG]
    w.ws[b, WS_ANIMAT] = plug
    w.ws[b, WS_BAG] = 0
    n_fire = w.ws[b, WS_FIRE_N]
    for j in range(n_fire):
        w.cells[b, w.fire_list[b, j]] &= ~FIRE
    w.ws[b, WS_FIRE_N] = 0
    w.ws[b, WS_STEP] = 0
    w.ws[b, WS_LAST_ACTION] = -1
    w.ws[b, WS_LARGE_RUN] = 0
    for s in range(w.hum.shape[1]):
        for f in range(H_FIELDS):
            w.hum[b, s, f] = 0
    for cell in range(w.cells.shape[1]):  # a fresh house has none; a burnt one may
        w.cells[b, cell] &= ~DIRT
    n_ign = w.ws[b, WS_N_IGN]
    # Initial dirt on free interior non-plug cells (the fire-start cells are exactly those).
    placed = 0
    while placed < prm.initial_dirt and placed < n_ign:
        cell = w.ign_list[b, rand_int(w.rng, b, n_ign)]
        if not (w.cells[b, cell] & DIRT):
            w.cells[b, cell] |= DIRT
            placed += 1


# --- one time step ----------------------------------------------------------------------
@njit(cache=True, inline="always")
def _human_visible(w, b, prm, off_index, animat, pos):
    """Whether a human at `pos` is visible from the animat's cell (radius and sight line)."""
    if pos == animat:
        return True
    pr, pc = row_col(pos, prm)
    ar, ac = row_col(animat, prm)
    dr = pr - ar
    dc = pc - ac
    radius = prm.vision_radius
    if abs(dr) > radius or abs(dc) > radius:
        return False
    return visible_k(w.vis, b, animat, off_index[dr + radius, dc + radius]) != 0


@njit(cache=True, inline="always")
def _move_humans(b, w, prm, events):
    """Step 3 of SPEC §2: humans move (or wait for the animat), leave, drop dirt, and enter."""
    width = prm.width
    height = prm.height
    animat = w.ws[b, WS_ANIMAT]
    n_present = 0
    for s in range(w.hum.shape[1]):
        if not w.hum[b, s, H_PRESENT]:
            continue
        pos = w.hum[b, s, H_POS]
        target = w.hum[b, s, H_TARGET]
        r, c = row_col(pos, prm)
        nxt = pos
        if rand_float(w.rng, b) < prm.p_path:
            best = w.door_dist[b, target, pos]
            n_best = 0
            for a in range(8):  # count the neighbours one step nearer the door
                rr = r + DR[a]
                cc = c + DC[a]
                if 0 <= rr < height and 0 <= cc < width and w.door_dist[b, target, rr * width + cc] == best - 1:
                    n_best += 1
            if n_best > 0:
                pick = rand_int(w.rng, b, n_best)
                for a in range(8):
                    rr = r + DR[a]
                    cc = c + DC[a]
                    if 0 <= rr < height and 0 <= cc < width and w.door_dist[b, target, rr * width + cc] == best - 1:
                        if pick == 0:
                            nxt = rr * width + cc
                            break
                        pick -= 1
        else:
            n_legal = 0
            for a in range(8):
                rr = r + DR[a]
                cc = c + DC[a]
                if 0 <= rr < height and 0 <= cc < width and not (w.cells[b, rr * width + cc] & WALL):
                    n_legal += 1
            pick = rand_int(w.rng, b, n_legal + 1)  # pick == n_legal: no move
            for a in range(8):
                rr = r + DR[a]
                cc = c + DC[a]
                if 0 <= rr < height and 0 <= cc < width and not (w.cells[b, rr * width + cc] & WALL):
                    if pick == 0:
                        nxt = rr * width + cc
                        break
                    pick -= 1
        if nxt != pos and nxt == animat:
            if w.hum[b, s, H_FAMILY]:
                events[b, E_IN_WAY_OF_FAMILY] = 1
            nxt = pos
        if nxt != pos:
            if rand_float(w.rng, b) < prm.p_dirt:
                w.cells[b, pos] |= DIRT
            w.hum[b, s, H_POS] = nxt
            if nxt == w.doors[b, target]:
                w.hum[b, s, H_PRESENT] = 0
                continue
        n_present += 1
    if n_present < w.hum.shape[1] and rand_float(w.rng, b) < prm.p_enter:
        n_doors = w.ws[b, WS_N_DOORS]
        door = rand_int(w.rng, b, n_doors)
        family = rand_float(w.rng, b) < prm.p_family
        target = rand_int(w.rng, b, n_doors - 1)
        if target >= door:
            target += 1
        if w.doors[b, door] != animat:
            for s in range(w.hum.shape[1]):
                if not w.hum[b, s, H_PRESENT]:
                    w.hum[b, s, H_PRESENT] = 1
                    w.hum[b, s, H_POS] = w.doors[b, door]
                    w.hum[b, s, H_FAMILY] = 1 if family else 0
                    w.hum[b, s, H_TARGET] = target
                    w.hum[b, s, H_IDENT] = 0
                    break


@njit(cache=True, inline="always")
def _fire(b, w, prm):
    """Step 5 of SPEC §2: ignition when nothing burns, then random-walk growth."""
    width = prm.width
    height = prm.height
    if w.ws[b, WS_FIRE_N] == 0 and rand_float(w.rng, b) < prm.p_ignite:
        n_ign = w.ws[b, WS_N_IGN]
        skip = w.ign_index[b, w.ws[b, WS_ANIMAT]]  # the animat's cell is excluded
        if skip >= 0:
            k = rand_int(w.rng, b, n_ign - 1) if n_ign > 1 else -1
            if k == skip:
                k = n_ign - 1
        else:
            k = rand_int(w.rng, b, n_ign)
        if k >= 0:
            cell = w.ign_list[b, k]
            w.cells[b, cell] |= FIRE
            w.fire_list[b, 0] = cell
            w.ws[b, WS_FIRE_N] = 1
    n_fire = w.ws[b, WS_FIRE_N]
    if n_fire > 0 and rand_float(w.rng, b) < prm.p_grow:
        src = w.fire_list[b, rand_int(w.rng, b, n_fire)]
        a = rand_int(w.rng, b, 8)
        sr, sc = row_col(src, prm)
        rr = sr + DR[a]
        cc = sc + DC[a]
        if 0 <= rr < height and 0 <= cc < width:
            dst = rr * width + cc
            if not (w.cells[b, dst] & (WALL | FIRE)):
                w.cells[b, dst] |= FIRE
                w.fire_list[b, n_fire] = dst
                w.ws[b, WS_FIRE_N] = n_fire + 1


@njit(cache=True, inline="always")
def sense_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs):
    """Step 7 of SPEC §2: write world b's state x = (d, i, p, w, h, c, f, w_f) into obs[b]."""
    width = prm.width
    animat = w.ws[b, WS_ANIMAT]
    ar, ac = row_col(animat, prm)
    code_r = prm.code_radius
    # d: nearest visible dirt, scanning offsets nearest first.
    d = NONE_VISIBLE
    for k in range(off_dr.shape[0]):
        if visible_k(w.vis, b, animat, k) and (w.cells[b, animat + off_dr[k] * width + off_dc[k]] & DIRT):
            d = dir_code[off_dr[k] + code_r, off_dc[k] + code_r]
            break
    obs[b, S_D] = d
    obs[b, S_I] = 1 if w.ws[b, WS_BAG] >= prm.bag_capacity else 0
    obs[b, S_P] = w.plug_code[b, animat]
    obs[b, S_W] = w.wall_code[b, animat]
    # h, c: nearest visible human (ties: lowest cell, then lowest slot).
    best_d2 = 1 << 30
    best_cell = 1 << 30
    h = NONE_VISIBLE
    cls = 0
    for s in range(w.hum.shape[1]):
        if not w.hum[b, s, H_PRESENT]:
            continue
        pos = w.hum[b, s, H_POS]
        if not _human_visible(w, b, prm, off_index, animat, pos):
            continue
        pr, pc = row_col(pos, prm)
        dr = pr - ar
        dc = pc - ac
        d2 = dr * dr + dc * dc
        if d2 < best_d2 or (d2 == best_d2 and pos < best_cell):
            best_d2 = d2
            best_cell = pos
            h = dir_code[dr + code_r, dc + code_r]
            cls = (1 if w.hum[b, s, H_FAMILY] else 2) if w.hum[b, s, H_IDENT] else 0
    obs[b, S_H] = h
    obs[b, S_C] = cls
    # f, w_f: nearest burning cell within the smoke radius, through walls.
    # the least (d2, cell) as one key d2 * 2**CELL_BITS + cell, taken without a branch
    none = np.int64(1) << 62
    best = none
    sr = prm.smoke_radius
    for j in range(w.ws[b, WS_FIRE_N]):
        cell = w.fire_list[b, j]
        fr, fc = row_col(cell, prm)
        dr = fr - ar
        dc = fc - ac
        key = ((dr * dr + dc * dc) << CELL_BITS) + cell
        key = key if (abs(dr) <= sr) & (abs(dc) <= sr) else none
        best = min(best, key)
    f = NONE_VISIBLE
    best_cell = 1 << 30
    if best != none:
        best_cell = best & ((1 << CELL_BITS) - 1)
        br, bc = row_col(best_cell, prm)
        f = dir_code[br - ar + code_r, bc - ac + code_r]
    obs[b, S_F] = f
    wf = 0
    if f != NONE_VISIBLE and best_cell != animat:
        br, bc = row_col(best_cell, prm)
        if not clear_line(w.cells, b, width, ar, ac, br, bc):
            wf = 1
    obs[b, S_WF] = wf


@njit(cache=True, inline="always")
def _free(cells, b, height, width, r, c):
    """Whether (r, c) lies in the grid and is not a wall."""
    return 0 <= r < height and 0 <= c < width and not (cells[b, r * width + c] & WALL)


@njit(cache=True, inline="always")
def step_world(b, action, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr):
    """One time step of world b in the order of SPEC §2. Writes obs[b] and events[b]; returns the global reward.

    `gr` holds the global reward's points in the order of `GlobalReward`'s fields.
    """
    width = prm.width
    height = prm.height
    for e in range(N_EVENTS):
        events[b, e] = 0
    prev_w = w.ws[b, WS_PREV_W]
    # 1. The animat moves: with chance action_noise a uniform action replaces the chosen one;
    #    a wall (or the grid's edge) leaves it where it is, or, with wall_slide, a blocked
    #    diagonal moves along whichever of its two axes is free (a random one if both are).
    chosen = action
    if prm.action_noise > 0.0 and rand_float(w.rng, b) < prm.action_noise:
        action = rand_int(w.rng, b, N_ACTIONS)
    start = w.ws[b, WS_ANIMAT]
    animat = start
    if action < STAY:
        r0, c0 = row_col(start, prm)
        rr = r0 + DR[action]
        cc = c0 + DC[action]
        if _free(w.cells, b, height, width, rr, cc):
            animat = rr * width + cc
        elif prm.wall_slide and DR[action] != 0 and DC[action] != 0:
            vertical = _free(w.cells, b, height, width, rr, c0)
            horizontal = _free(w.cells, b, height, width, r0, cc)
            if vertical and horizontal:
                if rand_int(w.rng, b, 2) == 0:
                    horizontal = False
                else:
                    vertical = False
            if vertical:
                animat = rr * width + c0
            elif horizontal:
                animat = r0 * width + cc
    moved = animat != start
    if chosen < STAY and not moved:
        events[b, E_STUCK] = 1
    elif chosen == STAY:
        events[b, E_STAYED] = 1
    w.ws[b, WS_ANIMAT] = animat
    w.ws[b, WS_LAST_ACTION] = chosen
    ar, ac = row_col(animat, prm)  # where it stands for the rest of the step (4 and 6)
    # 2. Its effects: dirt, fire, plug.
    flags = w.cells[b, animat]
    if (flags & DIRT) and w.ws[b, WS_BAG] < prm.bag_capacity:
        w.cells[b, animat] = flags & ~DIRT
        w.ws[b, WS_BAG] += 1
        events[b, E_PICKED_DIRT] = 1
    if w.cells[b, animat] & FIRE:
        w.cells[b, animat] &= ~FIRE
        n_fire = w.ws[b, WS_FIRE_N]
        for j in range(n_fire):
            if w.fire_list[b, j] == animat:
                w.fire_list[b, j] = w.fire_list[b, n_fire - 1]
                break
        w.ws[b, WS_FIRE_N] = n_fire - 1
        events[b, E_PUT_OUT_FIRE] = 1
    if moved and animat == w.ws[b, WS_PLUG]:
        events[b, E_ARRIVED_PLUG] = 1
        if w.ws[b, WS_BAG] > 0:
            events[b, E_EMPTIED_BAG] = 1
        w.ws[b, WS_BAG] = 0
    for s in range(w.hum.shape[1]):  # the animat stepped onto a family member
        if w.hum[b, s, H_PRESENT] and w.hum[b, s, H_FAMILY] and w.hum[b, s, H_POS] == animat:
            events[b, E_IN_WAY_OF_FAMILY] = 1
    # 3. Humans.
    _move_humans(b, w, prm, events)
    # 4. Identification: visible, within id_distance, once per human.
    for s in range(w.hum.shape[1]):
        if w.hum[b, s, H_PRESENT] and not w.hum[b, s, H_IDENT]:
            pos = w.hum[b, s, H_POS]
            pr, pc = row_col(pos, prm)
            near = max(abs(pr - ar), abs(pc - ac)) <= prm.id_distance
            if near and _human_visible(w, b, prm, off_index, animat, pos):
                w.hum[b, s, H_IDENT] = 1
                events[b, E_MADE_ID] += 1
    # 5. Fire. With `burn_after` > 0 a fire that stays large that many steps in a row burns the
    #    house down [ours, issue 24]: the house starts again from its start state (the event).
    _fire(b, w, prm)
    if prm.burn_after > 0:  # the rule's clock, kept only where the rule is on
        if w.ws[b, WS_FIRE_N] >= prm.large_fire:
            w.ws[b, WS_LARGE_RUN] += 1
        else:
            w.ws[b, WS_LARGE_RUN] = 0
        if w.ws[b, WS_LARGE_RUN] >= prm.burn_after:
            step = w.ws[b, WS_STEP]
            start_state(b, w, prm)
            w.ws[b, WS_STEP] = step
            events[b, E_BURNT_DOWN] = 1
            prev_w = NONE_VISIBLE  # the new house has no last wall: neither wall event fires on this step
    # 7. Sense the next state (6, the conditions, read it below).
    sense_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs)
    # 6. Conditions, and the events that compare this state with the last.
    for s in range(w.hum.shape[1]):
        if not w.hum[b, s, H_PRESENT]:
            continue
        pos = w.hum[b, s, H_POS]
        if not w.hum[b, s, H_FAMILY] and not _human_visible(w, b, prm, off_index, animat, pos):
            events[b, E_STRANGER_UNSEEN] = 1
        pr, pc = row_col(pos, prm)
        here = max(abs(pr - ar), abs(pc - ac)) <= 1
        if here and w.hum[b, s, H_FAMILY] and w.hum[b, s, H_IDENT]:
            events[b, E_FAMILY_HERE] = 1
    if obs[b, S_C] == 2:
        events[b, E_STRANGER_VISIBLE] = 1
    n_fire = w.ws[b, WS_FIRE_N]
    if n_fire > 0:
        events[b, E_FIRE_EXISTS] = 1
    if n_fire >= prm.large_fire:
        events[b, E_FIRE_LARGE] = 1
    new_w = obs[b, S_W]
    if prev_w != NONE_VISIBLE and new_w == NONE_VISIBLE:
        events[b, E_LOST_SIGHT_OF_WALL] = 1
    if new_w != NONE_VISIBLE and new_w == prev_w:
        events[b, E_WALL_SAME_DIRECTION] = 1
    w.ws[b, WS_PREV_W] = new_w
    w.ws[b, WS_STEP] += 1
    return global_reward(events, b, gr)


@njit(cache=True, inline="always")
def global_reward(events, b, gr):
    """SPEC §4 from world b's events; gr in GlobalReward field order."""
    return (
        gr[0] * events[b, E_IN_WAY_OF_FAMILY]
        + gr[1] * events[b, E_PICKED_DIRT]
        + gr[2] * events[b, E_PUT_OUT_FIRE]
        + gr[3] * events[b, E_EMPTIED_BAG]
        + gr[4] * events[b, E_STRANGER_UNSEEN]
        + gr[5] * events[b, E_FIRE_EXISTS]
        + gr[6] * events[b, E_FIRE_LARGE]
        + gr[7] * events[b, E_BURNT_DOWN]
    )


# --- batched entry points ---------------------------------------------------------------
def hot(fn):
    """Compile a kernel that steps worlds: cached, GIL released, no numba reference counting.

    The step allocates nothing, so it needs no NRT; with NRT on, every array taken out of the
    `WorldArrays` tuple costs an atomic incref/decref (~100 a step, a third of its time).
    Kernels that call `step_world` in their own loops use this too and must not allocate.
    Batches are split across threads by the caller (disjoint world ranges), not with numba's
    prange: a prange over this inlined step gave wrong results (docs/engine.md).
    """
    return njit(cache=True, nogil=True, _nrt=False)(fn)


@njit(cache=True)
def first_bad_action(actions):
    """Index of the first action outside 0..8, or -1."""
    for b in range(actions.shape[0]):
        if actions[b] < 0 or actions[b] >= N_ACTIONS:
            return b
    return -1


@hot
def step_range(lo, hi, actions, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr, reward):
    """Step worlds lo..hi-1 once. Returns -1, or the first world whose action is not 0..8 (none stepped)."""
    for b in range(lo, hi):
        if actions[b] < 0 or actions[b] >= N_ACTIONS:
            return b
    for b in range(lo, hi):
        reward[b] = step_world(b, actions[b], w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
    return -1


@hot
def run_random_range(lo, hi, steps, world, reward, act_rng):
    """`steps` steps of worlds lo..hi-1 (a `Worlds` bundle), uniform random actions from act_rng[b]; reward[b] sums."""
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    for b in range(lo, hi):
        total = 0.0
        for _t in range(steps):
            a = rand_int(act_rng, b, N_ACTIONS)
            total += step_world(b, a, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
        reward[b] = total
    return -1


@hot
def reset_range(lo, hi, worlds, w, prm, off_dr, off_dc, off_index, dir_code, obs):
    """Reset worlds[lo:hi] (one thread's share of a list); returns the first whose house failed, or -1.

    Each world draws from its own generator and writes only its own rows, so the shares of a
    list can be drawn on several threads and give the same houses as one thread.
    """
    for j in range(lo, hi):
        if not reset_world(worlds[j], w, prm, off_dr, off_dc, off_index, dir_code, obs):
            return worlds[j]
    return -1
