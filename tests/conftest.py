"""Shared helpers for the world tests: hand-made houses and a pure-Python reading of SPEC §3."""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest

from wlcli.config import WorldConfig
from wlcli.world import kernels as K
from wlcli.world.engine import EVENT_NAMES, STATE_NAMES, HouseBatch

DETERMINISTIC = WorldConfig(p_enter=0.0, p_ignite=0.0, p_grow=0.0, p_path=1.0, p_dirt=0.0, action_noise=0.0)
"""No entries, no fire, no dirt trails, humans always on a shortest path, no action noise: a step is deterministic."""

SPEC_POINTS = {
    "in_way_of_family": -1.0,
    "picked_up_dirt": 1.0,
    "put_out_fire": 5.0,
    "emptied_bag": 0.1,  # arrived at the plug with a non-empty bag
    "stranger_unseen": -0.1,
    "fire_exists": -0.1,
    "fire_large": -0.5,
}
"""SPEC §4, written out here rather than read from the config under test."""


class Room:
    """A one-world HouseBatch built from a map, with helpers to poke and read it."""

    def __init__(self, rows, seed: int = 0, **overrides) -> None:
        self.hb = HouseBatch.from_text(rows, dataclasses.replace(DETERMINISTIC, **overrides), seed=seed)
        self.a = self.hb.arrays
        self.width = self.hb.config.width
        self.height = self.hb.config.height

    # -- cells --
    def cell(self, r: int, c: int) -> int:
        return r * self.width + c

    def rc(self, cell: int) -> tuple[int, int]:
        return divmod(int(cell), self.width)

    def has(self, flag, r: int, c: int) -> bool:
        return bool(self.a.cells[0, self.cell(r, c)] & flag)

    def put_dirt(self, r: int, c: int) -> None:
        self.a.cells[0, self.cell(r, c)] |= K.DIRT

    def put_fire(self, r: int, c: int) -> None:
        """Add a burning cell, keeping the fire list and count consistent."""
        cell = self.cell(r, c)
        assert not self.a.cells[0, cell] & K.FIRE
        n = self.a.ws[0, K.WS_FIRE_N]
        self.a.cells[0, cell] |= K.FIRE
        self.a.fire_list[0, n] = cell
        self.a.ws[0, K.WS_FIRE_N] = n + 1

    def clear_fire(self) -> None:
        self.a.cells[0] &= np.uint8(~K.FIRE & 0xFF)
        self.a.ws[0, K.WS_FIRE_N] = 0

    def fire_cells(self) -> set[tuple[int, int]]:
        return {self.rc(c) for c in np.flatnonzero(self.a.cells[0] & K.FIRE)}

    def dirt_cells(self) -> set[tuple[int, int]]:
        return {self.rc(c) for c in np.flatnonzero(self.a.cells[0] & K.DIRT)}

    # -- scalars --
    @property
    def animat(self) -> tuple[int, int]:
        return self.rc(self.a.ws[0, K.WS_ANIMAT])

    @property
    def bag(self) -> int:
        return int(self.a.ws[0, K.WS_BAG])

    @bag.setter
    def bag(self, value: int) -> None:
        self.a.ws[0, K.WS_BAG] = value

    @property
    def n_fire(self) -> int:
        return int(self.a.ws[0, K.WS_FIRE_N])

    def humans(self) -> list[dict]:
        return list(self.hb.snapshot(0).humans)

    def set_human(self, slot: int, r: int, c: int) -> None:
        self.a.hum[0, slot, K.H_POS] = self.cell(r, c)

    # -- sensing and stepping --
    @property
    def obs(self) -> dict[str, int]:
        return dict(zip(STATE_NAMES, (int(v) for v in self.hb.obs[0]), strict=True))

    def sense(self) -> dict[str, int]:
        """Re-sense after poking the arrays (the kernel's step 7 alone)."""
        K.sense_world(0, *self.hb.kernel_args, self.hb.obs)
        return self.obs

    def step(self, action: int) -> tuple[dict[str, int], float, set[str]]:
        out = self.hb.step(np.array([action]))
        events = {name for name, v in zip(EVENT_NAMES, out.events[0], strict=True) if v}
        return self.obs, float(out.reward[0]), events


@pytest.fixture(scope="session")
def room():
    """Factory: room(map, **config overrides) -> Room (deterministic unless overridden)."""
    return Room


# --- a pure-Python reading of SPEC §3 ----------------------------------------------------------
_UNIT = [(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)]


def ref_direction(dr: int, dc: int) -> int:
    """The compass code whose direction is closest in angle to (dr, dc) (largest cosine); 8 on the cell."""
    if dr == 0 and dc == 0:
        return 8
    norm = math.hypot(dr, dc)
    cos = [(dr * ur + dc * uc) / (norm * math.hypot(ur, uc)) for ur, uc in _UNIT]
    return int(np.argmax(cos))


def ref_line(r0: int, c0: int, r1: int, c1: int) -> list[tuple[int, int]]:
    """Cells strictly between the ends of the Bresenham line drawn from (r0, c0) to (r1, c1).

    One cell per step along the longer axis; the other coordinate is the true line's value
    rounded to the nearest integer, an exact half rounding toward the start (what the integer
    Bresenham algorithm does when drawn from the start, i.e. from the animat).
    """
    dr, dc = r1 - r0, c1 - c0
    n = max(abs(dr), abs(dc))
    out = []
    for t in range(1, n):
        x = Fraction(t * min(abs(dr), abs(dc)), n)
        m = math.floor(x) if x - math.floor(x) <= Fraction(1, 2) else math.ceil(x)
        if abs(dc) >= abs(dr):
            out.append((r0 + m * np.sign(dr), c0 + t * np.sign(dc)))
        else:
            out.append((r0 + t * np.sign(dr), c0 + m * np.sign(dc)))
    return [(int(r), int(c)) for r, c in out]


def ref_visible(walls, animat: tuple[int, int], target: tuple[int, int], radius: int) -> bool:
    """SPEC §3 visibility: the own cell, or within Chebyshev `radius` with no wall strictly between."""
    (ar, ac), (r, c) = animat, target
    if (r, c) == (ar, ac):
        return True
    if max(abs(r - ar), abs(c - ac)) > radius:
        return False
    return all(not walls[rr, cc] for rr, cc in ref_line(ar, ac, r, c))


def ref_obs(snap, cfg: WorldConfig) -> dict[str, int]:
    """SPEC §3 state x computed from a Snapshot, independently of the kernels."""
    walls = snap.walls
    ar, ac = snap.animat
    radius = cfg.vision_radius

    def clear(r, c):
        return all(not walls[rr, cc] for rr, cc in ref_line(ar, ac, r, c))

    def visible(r, c):
        return ref_visible(walls, (ar, ac), (r, c), radius)

    def nearest(cells):
        """Direction code of the nearest (Euclidean, then row-major) of `cells`, 9 if none."""
        best = min(cells, key=lambda rc: ((rc[0] - ar) ** 2 + (rc[1] - ac) ** 2, rc[0], rc[1]), default=None)
        return 9 if best is None else ref_direction(best[0] - ar, best[1] - ac), best

    rows, cols = np.nonzero(snap.dirt)
    d, _ = nearest([(r, c) for r, c in zip(rows, cols, strict=True) if visible(r, c)])
    plug_r, plug_c = snap.plug
    p = ref_direction(plug_r - ar, plug_c - ac) if visible(plug_r, plug_c) else 9
    rows, cols = np.nonzero(walls)
    w, _ = nearest([(r, c) for r, c in zip(rows, cols, strict=True) if visible(r, c)])
    seen = [hum for hum in snap.humans if visible(hum["row"], hum["col"])]
    h, best = nearest([(hum["row"], hum["col"]) for hum in seen])
    c_code = 0
    if best is not None:
        first = next(hum for hum in seen if (hum["row"], hum["col"]) == best)  # lowest slot on that cell
        c_code = (1 if first["family"] else 2) if first["identified"] else 0
    rows, cols = np.nonzero(snap.fire)
    smoke = [(r, c) for r, c in zip(rows, cols, strict=True) if max(abs(r - ar), abs(c - ac)) <= cfg.smoke_radius]
    f, best = nearest(smoke)
    wf = 0 if best is None or best == (ar, ac) or clear(*best) else 1
    i = 1 if snap.bag >= cfg.bag_capacity else 0
    return {"d": d, "i": i, "p": p, "w": w, "h": h, "c": c_code, "f": f, "w_f": wf}


@pytest.fixture(scope="session")
def ref():
    """The pure-Python SPEC §3 reference: ref.obs(snapshot, config), .line, .direction, .visible."""
    return SimpleNamespace(obs=ref_obs, line=ref_line, direction=ref_direction, visible=ref_visible)


@pytest.fixture(scope="session")
def spec_points():
    """SPEC §4's points by event name."""
    return dict(SPEC_POINTS)
