"""Properties of generated houses and of random runs, and determinism (SPEC §1-§4).

The run test is a model check: before and after every step it compares the engine's world with
what SPEC §2 allows from the state before, and the state x with a pure-Python reading of §3.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wlcli.config import WorldConfig
from wlcli.world import kernels as K
from wlcli.world.engine import EVENT_NAMES, STATE_NAMES, STATE_NVEC, HouseBatch

E = {name: i for i, name in enumerate(EVENT_NAMES)}
MOVES = [(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (0, 0)]
"""SPEC §2: action -> (row step, column step), rows growing southwards; 8 stays."""

BUSY = dict(p_enter=0.3, p_ignite=0.1, p_grow=0.4, p_dirt=0.5)
CONFIGS = {
    "default": WorldConfig(),
    "busy": WorldConfig(**BUSY),
    "id-at-2": WorldConfig(**BUSY, id_distance=2),  # identification needs the line of sight too
    "busy-path": WorldConfig(**BUSY, p_path=1.0, max_humans=3),
    "wanderers": WorldConfig(**{**BUSY, "p_dirt": 0.0}, p_path=0.0, bag_capacity=2, large_fire=3),
    "small": WorldConfig(**BUSY, height=9, width=11, wall_length_max=5, vision_radius=3, smoke_radius=6),
    "exact": WorldConfig(**BUSY, action_noise=0.0),
    "slide": WorldConfig(**BUSY, action_noise=0.0, wall_slide=True, internal_walls=6),
    "noisy-slide": WorldConfig(**BUSY, action_noise=0.5, wall_slide=True),
}
PROP = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def cheb(a, b) -> int:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


def rc(cell: int, width: int) -> tuple[int, int]:
    return divmod(int(cell), width)


def path_lengths(walls: np.ndarray, start: tuple[int, int]) -> dict[tuple[int, int], int]:
    """8-neighbour path lengths from `start` over non-wall cells."""
    height, width = walls.shape
    dist, frontier = {start: 0}, [start]
    while frontier:
        nxt = []
        for r, c in frontier:
            for dr, dc in MOVES[:8]:
                cell = (r + dr, c + dc)
                if 0 <= cell[0] < height and 0 <= cell[1] < width and not walls[cell] and cell not in dist:
                    dist[cell] = dist[(r, c)] + 1
                    nxt.append(cell)
        frontier = nxt
    return dist


def move_outcomes(start, action, walls, cfg) -> set:
    """SPEC §2.1: where `action` may take the animat from `start` (a set: a slide may go either way)."""
    dr, dc = MOVES[action]

    def free(r, c):
        return 0 <= r < cfg.height and 0 <= c < cfg.width and not walls[r, c]

    target = (start[0] + dr, start[1] + dc)
    if free(*target):
        return {target}
    if cfg.wall_slide and dr and dc:
        slides = {cell for cell in ((start[0] + dr, start[1]), (start[0], start[1] + dc)) if free(*cell)}
        if slides:
            return slides
    return {start}


def cells_of(mask: np.ndarray) -> set[tuple[int, int]]:
    return {(int(r), int(c)) for r, c in zip(*np.nonzero(mask), strict=True)}


# ============================================================================================
# Generated houses (SPEC §1)
# ============================================================================================
def check_house(hb: HouseBatch, b: int, ref) -> None:
    cfg = hb.config
    s = hb.snapshot(b)
    height, width = cfg.height, cfg.width
    ring = {(r, c) for r in range(height) for c in range(width) if r in (0, height - 1) or c in (0, width - 1)}
    corners = {(0, 0), (0, width - 1), (height - 1, 0), (height - 1, width - 1)}
    walls, doors = cells_of(s.walls), cells_of(s.doors)
    # Doors: doors_min..doors_max cells of the outer ring, not corners; the rest of the ring is wall.
    assert cfg.doors_min <= len(doors) <= cfg.doors_max
    assert doors <= ring - corners
    assert ring - doors <= walls and not (doors & walls)
    n_doors = int(hb.arrays.ws[b, K.WS_N_DOORS])
    assert {rc(d, width) for d in hb.arrays.doors[b, :n_doors]} == doors and n_doors == len(doors)
    # Internal walls: interior cells only, between one segment's and all segments' worth.
    interior_walls = walls - ring
    assert min(1, cfg.internal_walls) * cfg.wall_length_min <= len(interior_walls)
    assert len(interior_walls) <= cfg.internal_walls * cfg.wall_length_max
    # Every free cell reaches every other (8-neighbour).
    free = {(r, c) for r in range(height) for c in range(width)} - walls
    start = next(iter(free))
    assert set(path_lengths(s.walls, start)) == free
    # The plug: interior, free, not within Chebyshev 1 of a door.
    assert s.plug not in ring and s.plug in free
    assert all(cheb(s.plug, d) > 1 for d in doors)
    assert cells_of((hb.arrays.cells[b] & K.PLUG).reshape(height, width) != 0) == {s.plug}
    # Start: animat on the plug, bag empty, no fire, initial_dirt dirt cells on free interior cells, no humans.
    assert s.animat == s.plug and s.bag == 0 and s.step == 0 and s.humans == ()
    assert not s.fire.any() and hb.arrays.ws[b, K.WS_FIRE_N] == 0
    dirt = cells_of(s.dirt)
    assert len(dirt) == cfg.initial_dirt and dirt <= free - ring - {s.plug}
    assert dict(zip(STATE_NAMES, hb.obs[b].tolist(), strict=True)) == ref.obs(s, cfg)


@PROP
@given(seed=st.integers(0, 2**63 - 1), name=st.sampled_from(sorted(CONFIGS)))
def test_generated_houses(ref, seed, name):
    hb = HouseBatch(CONFIGS[name], batch=4, seed=seed)
    for b in range(hb.batch):
        check_house(hb, b, ref)


@pytest.mark.parametrize(
    "cfg",
    [
        WorldConfig(),
        WorldConfig(height=12, width=20, doors_min=3, doors_max=6, internal_walls=5),
        WorldConfig(height=7, width=7, wall_length_min=1, wall_length_max=3, internal_walls=2, initial_dirt=3),
    ],
    ids=["default", "wide", "tiny"],
)
def test_many_houses(ref, cfg):
    hb = HouseBatch(cfg, batch=300, seed=11)
    for b in range(hb.batch):
        check_house(hb, b, ref)
    # Door counts are uniform over doors_min..doors_max.
    counts = np.bincount(hb.arrays.ws[:, K.WS_N_DOORS], minlength=cfg.doors_max + 1)[cfg.doors_min :]
    expected = hb.batch / len(counts)
    assert (np.abs(counts - expected) < 5 * np.sqrt(expected)).all(), counts


def test_houses_use_their_walls():
    """The default house has 3 segments of 3-7 cells: their cells vary and reach the extremes' range."""
    hb = HouseBatch(WorldConfig(), batch=300, seed=5)
    interior = hb.arrays.cells.reshape(300, 16, 16)[:, 1:-1, 1:-1] & K.WALL
    n = (interior != 0).sum(axis=(1, 2))
    assert n.min() >= 3 and n.max() <= 21 and n.max() >= 15 and len(set(n.tolist())) >= 8


# ============================================================================================
# Random runs: a model check of SPEC §2-§4 at every step
# ============================================================================================
class Before:
    """What a step's rules need from the state before it."""

    def __init__(self, hb: HouseBatch) -> None:
        self.snap = hb.snapshot(0)
        self.hum = hb.arrays.hum[0].copy()
        self.w = int(hb.obs[0, K.S_W])


def check_step(hb: HouseBatch, before: Before, action: int, ref, spec_points, dist_to) -> None:
    cfg = hb.config
    width = cfg.width
    s0, s1 = before.snap, hb.snapshot(0)
    walls = s1.walls
    ev = hb.events[0].astype(int)
    obs = dict(zip(STATE_NAMES, hb.obs[0].tolist(), strict=True))
    radius = cfg.vision_radius

    # --- ranges and bookkeeping ---
    assert ((hb.obs[0] >= 0) & (hb.obs[0] < STATE_NVEC)).all(), obs
    assert obs == ref.obs(s1, cfg)
    assert 0 <= s1.bag <= cfg.bag_capacity
    assert len(s1.humans) <= cfg.max_humans
    fire1 = cells_of(s1.fire)
    n_fire = int(hb.arrays.ws[0, K.WS_FIRE_N])
    assert n_fire == len(fire1) == len({rc(c, width) for c in hb.arrays.fire_list[0, :n_fire]})
    assert {rc(c, width) for c in hb.arrays.fire_list[0, :n_fire]} == fire1
    assert not (fire1 & cells_of(walls)) and not (cells_of(s1.dirt) & cells_of(walls))
    assert not walls[s1.animat] and all(not walls[h["row"], h["col"]] for h in s1.humans)
    assert set(np.unique(ev[[i for i in range(len(ev)) if i != E["made_id"]]])) <= {0, 1}
    assert s1.step == s0.step + 1

    # --- 1. the move: the chosen action's outcomes, or with action noise any action's ---
    executed = range(len(MOVES)) if cfg.action_noise > 0 else [action]
    allowed = set().union(*(move_outcomes(s0.animat, a, walls, cfg) for a in executed))
    assert s1.animat in allowed, (action, s0.animat, s1.animat)
    if cfg.action_noise == 0:
        assert len(allowed) == 1 or (cfg.wall_slide and MOVES[action][0] and MOVES[action][1])
    a1 = s1.animat
    moved = a1 != s0.animat
    assert ev[E["stayed"]] == (action == 8)
    assert ev[E["stuck"]] == (action != 8 and not moved)

    # --- 2. its effects ---
    picked = bool(s0.dirt[a1]) and s0.bag < cfg.bag_capacity
    assert ev[E["picked_up_dirt"]] == picked
    assert ev[E["put_out_fire"]] == bool(s0.fire[a1])
    arrived = moved and a1 == s0.plug
    assert ev[E["arrived_at_plug"]] == arrived
    assert ev[E["emptied_bag"]] == (arrived and s0.bag + picked > 0)
    assert s1.bag == (0 if arrived else s0.bag + picked)

    # --- 3. humans ---
    hum0, hum1 = before.hum, hb.arrays.hum[0]
    vacated = set()
    family_blocked = any(h[K.H_PRESENT] and h[K.H_FAMILY] and rc(h[K.H_POS], width) == a1 for h in hum0)
    if family_blocked:
        assert ev[E["in_way_of_family"]] == 1
    doors = [rc(d, width) for d in hb.arrays.doors[0, : hb.arrays.ws[0, K.WS_N_DOORS]]]
    waited_family = False
    for slot in range(cfg.max_humans):
        h0, h1 = hum0[slot], hum1[slot]
        p1 = rc(h1[K.H_POS], width)
        if h1[K.H_PRESENT] and p1 == a1:
            assert h0[K.H_PRESENT] and rc(h0[K.H_POS], width) == a1  # only by the animat stepping on it
        if not h0[K.H_PRESENT]:
            if h1[K.H_PRESENT]:  # entered at a door, bound for another, unidentified unless it is next to us
                assert p1 in doors and h1[K.H_TARGET] != doors.index(p1)
            continue
        p0 = rc(h0[K.H_POS], width)
        door0 = doors[h0[K.H_TARGET]]
        could_leave = cheb(p0, door0) == 1 and door0 != a1  # one step from its door, and the door is free
        if not h1[K.H_PRESENT] or cheb(p0, p1) > 1:  # it left by its door; perhaps another entered
            assert could_leave, (p0, door0, p1)
            assert not h1[K.H_PRESENT] or p1 in doors
            vacated.add(p0)
            continue
        if could_leave and p1 in doors:  # left and replaced at a door next to it, or moved there: either
            vacated.add(p0)
            if p1 == p0 and h0[K.H_FAMILY] and cheb(p0, a1) == 1:  # or it stood on a door and waited
                waited_family = True
            continue
        # The same human, one step (or none) further.
        assert p1 != door0  # a human on its door has left
        if p1 != p0:
            vacated.add(p0)
        elif h0[K.H_FAMILY] and cheb(p0, a1) == 1:
            waited_family = True
        if cfg.p_path == 1.0:
            d0 = dist_to[door0][p0]
            if p1 == p0:  # it waited: its next cell on a shortest path is the animat's
                assert cheb(p0, a1) == 1 and dist_to[door0][a1] == d0 - 1
            else:
                assert dist_to[door0][p1] == d0 - 1
    if ev[E["in_way_of_family"]]:
        assert family_blocked or waited_family
    # Dirt trails: new dirt only where a human moved off, none with p_dirt = 0.
    dirt_mid = cells_of(s0.dirt) - ({a1} if picked else set())
    new_dirt = cells_of(s1.dirt) - dirt_mid
    assert dirt_mid <= cells_of(s1.dirt)
    assert new_dirt <= vacated
    if cfg.p_dirt == 0.0:
        assert not new_dirt

    # --- 4. identification ---
    made = 0
    for slot in range(cfg.max_humans):
        h0, h1 = hum0[slot], hum1[slot]
        if not h1[K.H_PRESENT]:
            continue
        p1 = rc(h1[K.H_POS], width)
        near = cheb(p1, a1) <= cfg.id_distance and ref.visible(walls, a1, p1, radius)
        if near:
            assert h1[K.H_IDENT]
        if h1[K.H_IDENT] and not (h0[K.H_PRESENT] and h0[K.H_IDENT]):
            assert near
            made += 1
    refills = sum(1 for h in hum0 if h[K.H_PRESENT] and h[K.H_IDENT])
    assert made <= ev[E["made_id"]] <= made + refills

    # --- 5. fire ---
    fire_mid = cells_of(s0.fire) - {a1}
    new_fire = fire1 - fire_mid
    assert fire_mid <= fire1
    if fire_mid:
        assert len(new_fire) <= 1
        assert all(any(cheb(n, f) == 1 for f in fire_mid) for n in new_fire)
    else:
        assert len(new_fire) <= 2
        interior = {(r, c) for r in range(1, cfg.height - 1) for c in range(1, width - 1)}
        assert not new_fire or any(f in interior and f not in (a1, s0.plug) for f in new_fire)
        if len(new_fire) == 2:
            f, g = sorted(new_fire)
            assert cheb(f, g) == 1

    # --- 6. conditions, and the events that compare x with the last step's ---
    present = [(h, rc(h[K.H_POS], width)) for h in hum1 if h[K.H_PRESENT]]
    unseen = any(not h[K.H_FAMILY] and not ref.visible(walls, a1, p, radius) for h, p in present)
    assert ev[E["stranger_unseen"]] == unseen
    assert ev[E["family_here"]] == any(h[K.H_FAMILY] and h[K.H_IDENT] and cheb(p, a1) <= 1 for h, p in present)
    assert ev[E["stranger_visible"]] == (obs["c"] == 2)
    assert ev[E["fire_exists"]] == (len(fire1) > 0)
    assert ev[E["fire_large"]] == (len(fire1) >= cfg.large_fire)
    assert ev[E["lost_sight_of_wall"]] == (before.w != 9 and obs["w"] == 9)
    assert ev[E["wall_same_direction"]] == (obs["w"] != 9 and obs["w"] == before.w)

    # --- SPEC §4 ---
    expected = sum(points * ev[E[name]] for name, points in spec_points.items())
    assert hb.reward[0] == pytest.approx(expected, abs=1e-12)


@PROP
@given(
    seed=st.integers(0, 2**63 - 1),
    name=st.sampled_from(sorted(CONFIGS)),
    actions=st.lists(st.integers(0, 8), min_size=20, max_size=200),
)
def test_random_runs_follow_the_rules(ref, spec_points, seed, name, actions):
    hb = HouseBatch(CONFIGS[name], batch=1, seed=seed)
    walls = hb.snapshot(0).walls
    doors = [rc(d, hb.config.width) for d in hb.arrays.doors[0, : hb.arrays.ws[0, K.WS_N_DOORS]]]
    dist_to = {d: path_lengths(walls, d) for d in doors}
    for action in actions:
        before = Before(hb)
        hb.step(np.array([action]))
        check_step(hb, before, action, ref, spec_points, dist_to)


def test_long_busy_run_sees_every_event(ref, spec_points):
    """A long run of the model check, which must also meet every rule at least once."""
    # A short sight (radius 3), so that open floor far from every wall (w = 9) is common.
    cfg = WorldConfig(**{**BUSY, "p_enter": 0.5, "p_ignite": 0.2, "p_grow": 0.8}, bag_capacity=3, vision_radius=3)
    hb = HouseBatch(cfg, batch=1, seed=2024)
    walls = hb.snapshot(0).walls
    doors = [rc(d, cfg.width) for d in hb.arrays.doors[0, : hb.arrays.ws[0, K.WS_N_DOORS]]]
    dist_to = {d: path_lengths(walls, d) for d in doors}
    rng = np.random.default_rng(7)
    seen = np.zeros(len(EVENT_NAMES), int)
    obs_seen = [set() for _ in STATE_NAMES]
    for _ in range(3000):
        action = int(rng.integers(0, 9))
        before = Before(hb)
        hb.step(np.array([action]))
        check_step(hb, before, action, ref, spec_points, dist_to)
        seen += hb.events[0] > 0
        for j, v in enumerate(hb.obs[0]):
            obs_seen[j].add(int(v))
    missing = [name for name, n in zip(EVENT_NAMES, seen, strict=True) if n == 0]
    assert missing == ["burnt_down"]  # its rule is off here (burn_after 0): tests/test_burn_down.py
    assert all(len(vals) >= 2 for vals in obs_seen)


# ============================================================================================
# Determinism
# ============================================================================================
def run(hb: HouseBatch, actions: np.ndarray):
    out = []
    for a in actions:
        res = hb.step(a)
        out.append((res.obs.copy(), res.reward.copy(), res.events.copy()))
    return out


def assert_same_runs(x, y):
    assert len(x) == len(y)
    for (o1, r1, e1), (o2, r2, e2) in zip(x, y, strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(e1, e2)


BUSY_CFG = WorldConfig(**BUSY)


def test_same_seed_same_run():
    actions = np.random.default_rng(1).integers(0, 9, size=(500, 1))
    a = HouseBatch(BUSY_CFG, seed=42)
    b = HouseBatch(BUSY_CFG, seed=42)
    assert_same_runs(run(a, actions), run(b, actions))
    # The run does something: fire, humans and several rewards appear.
    c = HouseBatch(BUSY_CFG, seed=42)
    out = run(c, actions)
    events = np.array([e[0] for _, _, e in out])
    assert events[:, E["fire_exists"]].any() and events[:, E["stranger_unseen"]].any()
    assert len({float(r[0]) for _, r, _ in out}) >= 3


def test_different_seeds_different_houses():
    layouts = set()
    for seed in range(30):
        s = HouseBatch(WorldConfig(), seed=seed).snapshot(0)
        layouts.add((s.walls.tobytes(), s.doors.tobytes(), s.plug))
    assert len(layouts) == 30


def test_different_seeds_differ_in_walls_doors_and_plug():
    a = HouseBatch(WorldConfig(), batch=20, seed=1)
    b = HouseBatch(WorldConfig(), batch=20, seed=2)
    for i in range(20):
        sa, sb = a.snapshot(i), b.snapshot(i)
        assert not np.array_equal(sa.walls, sb.walls) or not np.array_equal(sa.doors, sb.doors) or sa.plug != sb.plug
    # and within a batch the children differ too
    walls = {a.snapshot(i).walls.tobytes() for i in range(20)}
    assert len(walls) == 20


@pytest.mark.parametrize("seed", [0, 123456789])
def test_world_of_a_batch_equals_the_world_alone(seed):
    actions = np.random.default_rng(seed).integers(0, 9, size=(300, 8))
    batch = run(HouseBatch(BUSY_CFG, batch=8, seed=seed), actions)
    children = np.random.SeedSequence(seed).spawn(8)
    for b in range(8):
        alone = run(HouseBatch(BUSY_CFG, seeds=[children[b]]), actions[:, b : b + 1])
        assert_same_runs([(o[b : b + 1], r[b : b + 1], e[b : b + 1]) for o, r, e in batch], alone)


def test_worlds_of_one_seed_get_their_house_copied_and_run_as_if_drawn_alone():
    """reset draws a house once for all the worlds whose streams start alike and copies it: each
    such world, and a partial reset of some after they have run, is the world drawn on its own."""
    kids = np.random.SeedSequence(17).spawn(3)
    seeds = [kids[0], kids[1], kids[0], kids[2], kids[1], kids[0]]
    actions = np.random.default_rng(5).integers(0, 9, size=(120, len(seeds)))
    batch = HouseBatch(BUSY_CFG, seeds=seeds)
    first = run(batch, actions)
    batch.reset(worlds=[5, 2, 3])  # two copies of one house, after different runs, and another
    again = run(batch, actions)
    for b, seed in enumerate(seeds):
        alone = HouseBatch(BUSY_CFG, seeds=[seed])
        assert_same_runs(
            [(o[b : b + 1], r[b : b + 1], e[b : b + 1]) for o, r, e in first], run(alone, actions[:, b : b + 1])
        )
        if b in (5, 2, 3):
            alone.reset()
        assert_same_runs(
            [(o[b : b + 1], r[b : b + 1], e[b : b + 1]) for o, r, e in again], run(alone, actions[:, b : b + 1])
        )
    # the copies really are copies of one draw: the same house in worlds 0, 2 and 5
    assert batch.snapshot(2).walls.tobytes() == batch.snapshot(5).walls.tobytes()


def test_threads_do_not_change_the_run():
    actions = np.random.default_rng(3).integers(0, 9, size=(300, 8))
    one = HouseBatch(BUSY_CFG, batch=8, seed=9, threads=1)
    two = HouseBatch(BUSY_CFG, batch=8, seed=9, threads=2)
    assert len(two.ranges) == 2 and len(one.ranges) == 1
    assert_same_runs(run(one, actions), run(two, actions))
    np.testing.assert_array_equal(one.arrays.cells, two.arrays.cells)
    np.testing.assert_array_equal(one.arrays.hum, two.arrays.hum)


def test_houses_drawn_on_several_threads_are_those_of_one():
    """reset splits the worlds to redraw across house_threads; each world keeps its own stream."""
    seeds = np.random.SeedSequence(21).spawn(7)
    batches = []
    for threads in (1, 3):
        hb = HouseBatch(BUSY_CFG, seeds=seeds, _draw_houses=False)
        hb.house_threads = threads
        hb.reset()
        run(hb, np.random.default_rng(1).integers(0, 9, size=(40, 7)))
        hb.reset(worlds=[6, 0, 3])  # a partial list, out of order: 3 shares of one world each
        batches.append(hb)
    one, three = batches
    for name in one.arrays._fields:
        np.testing.assert_array_equal(getattr(one.arrays, name), getattr(three.arrays, name), err_msg=name)
    np.testing.assert_array_equal(one.obs, three.obs)


def test_run_random_is_deterministic_and_threads_agree():
    one = HouseBatch(BUSY_CFG, batch=8, seed=4, threads=1)
    two = HouseBatch(BUSY_CFG, batch=8, seed=4, threads=2)
    t1, t2 = one.run_random(400, seed=5), two.run_random(400, seed=5)
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_array_equal(one.obs, two.obs)
    assert (t1 != 0).any()


def test_reset_redraws_the_same_house():
    hb = HouseBatch(BUSY_CFG, batch=3, seed=8)
    first = [hb.snapshot(b) for b in range(3)]
    obs0 = hb.obs.copy()
    run(hb, np.random.default_rng(0).integers(0, 9, size=(50, 3)))
    hb.reset()
    for b in range(3):
        a, c = first[b], hb.snapshot(b)
        for field in dataclasses.fields(a):
            v1, v2 = getattr(a, field.name), getattr(c, field.name)
            assert np.array_equal(v1, v2) if isinstance(v1, np.ndarray) else v1 == v2, field.name
    np.testing.assert_array_equal(hb.obs, obs0)
