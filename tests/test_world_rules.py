"""The rules of SPEC §2-§4, one at a time, on small hand-made houses.

Maps use the characters of `HouseBatch.from_text`. Unless a test says otherwise the world is
deterministic (`conftest.DETERMINISTIC`): no entries, no fire, no dirt trails, humans on a
shortest path. A "sealed room" keeps its only door walled off, so a human in it never moves.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from wlcli.config import GlobalReward
from wlcli.world import kernels as K
from wlcli.world.engine import EVENT_NAMES, reward_points

COMPASS = {0: (-1, 0), 1: (-1, 1), 2: (0, 1), 3: (1, 1), 4: (1, 0), 5: (1, -1), 6: (0, -1), 7: (-1, -1)}
"""SPEC §2: action / direction code -> (row step, column step); rows grow southwards."""


def grid(height: int, width: int, marks: dict | None = None, walls=()) -> list[str]:
    """A map: outer ring of wall, free interior, extra wall cells, then marked cells.

    A house needs two doors; when `marks` has fewer, doors are added at the west end of the
    bottom row, (height-1, 1) and (height-1, 2), after every marked door in row-major order.
    """
    rows = [["#" if r in (0, height - 1) or c in (0, width - 1) else "." for c in range(width)] for r in range(height)]
    for r, c in walls:
        rows[r][c] = "#"
    marks = dict(marks or {})
    for extra in ((height - 1, 1), (height - 1, 2)):
        if sum(ch == "D" for ch in marks.values()) < 2 and extra not in marks:
            marks[extra] = "D"
    for (r, c), ch in marks.items():
        rows[r][c] = ch
    return ["".join(row) for row in rows]


def bfs(r, start: tuple[int, int]) -> dict[tuple[int, int], int]:
    """8-neighbour path lengths from `start` over the room's non-wall cells."""
    walls = r.hb.snapshot(0).walls
    dist, frontier = {start: 0}, [start]
    while frontier:
        nxt = []
        for cr, cc in frontier:
            for dr, dc in COMPASS.values():
                cell = (cr + dr, cc + dc)
                if 0 <= cell[0] < r.height and 0 <= cell[1] < r.width and not walls[cell] and cell not in dist:
                    dist[cell] = dist[(cr, cc)] + 1
                    nxt.append(cell)
        frontier = nxt
    return dist


def sealed(marks: dict, walls=(), height: int = 7, width: int = 9) -> list[str]:
    """A room whose doors (top row) are walled off: humans inside have no path and stand still."""
    return grid(height, width, {(0, 4): "D", (0, 6): "D", **marks}, walls=[(1, c) for c in range(width)] + list(walls))


# ============================================================================================
# Sensing (SPEC §3)
# ============================================================================================
class TestDirectionCodes:
    def test_every_offset_within_vision_gets_its_sector(self, room, ref):
        r = room(grid(13, 13, {(6, 6): "A", (1, 1): "P"}))
        for dr in range(-5, 6):
            for dc in range(-5, 6):
                if (dr, dc) == (0, 0):
                    continue
                r.a.cells[0] &= np.uint8(~K.DIRT & 0xFF)
                r.put_dirt(6 + dr, 6 + dc)
                assert r.sense()["d"] == ref.direction(dr, dc), (dr, dc)

    @pytest.mark.parametrize(
        "offset, code",
        [
            ((-1, 0), 0),  # N: row decreasing
            ((-1, 1), 1),
            ((0, 1), 2),  # E
            ((1, 1), 3),
            ((1, 0), 4),
            ((1, -1), 5),
            ((0, -1), 6),
            ((-1, -1), 7),
            ((-5, 2), 0),  # 21.8° east of north: still the N sector
            ((-5, 3), 1),  # 31.0°: NE
            ((-2, 5), 2),  # 68.2°: E
            ((-3, 5), 1),  # 59.0°: NE
            ((4, -1), 4),  # S sector
            ((2, -3), 5),  # 236.3°: SW
        ],
    )
    def test_sector_boundaries(self, room, offset, code):
        dr, dc = offset
        r = room(grid(13, 13, {(6, 6): "A", (1, 1): "P", (6 + dr, 6 + dc): "o"}))
        assert r.obs["d"] == code

    def test_own_cell_is_8(self, room):
        r = room(grid(7, 7, {(3, 3): "P"}))  # no 'A': the animat is on the plug
        assert r.obs["p"] == K.HERE
        # Dirt under the animat stays there when the bag is full.
        r.bag = r.hb.config.bag_capacity
        r.put_dirt(3, 3)
        obs, _, events = r.step(8)
        assert obs["d"] == K.HERE and "picked_up_dirt" not in events
        # A human on the animat's cell, and fire on it (sensed before the animat could act).
        r.a.hum[0, 0] = (1, r.cell(3, 3), 1, 0, 1)
        r.put_fire(3, 3)
        obs = r.sense()
        assert (obs["h"], obs["c"], obs["f"], obs["w_f"]) == (K.HERE, 1, K.HERE, 0)

    def test_nothing_visible_is_9(self, room):
        # 15x15: from the centre the ring is 7 away, the plug 6 (Chebyshev), both beyond radius 5.
        r = room(grid(15, 15, {(7, 7): "A", (1, 1): "P"}))
        assert r.obs == {"d": 9, "i": 0, "p": 9, "w": 9, "h": 9, "c": 0, "f": 9, "w_f": 0}


class TestLineOfSight:
    def test_wall_hides_dirt_but_not_smoke(self, room):
        open_ = room(grid(9, 9, {(4, 2): "A", (1, 1): "P", (4, 6): "o"}))
        assert open_.obs["d"] == 2
        walled = room(grid(9, 9, {(4, 2): "A", (1, 1): "P", (4, 6): "o"}, walls=[(4, 4)]))
        assert walled.obs["d"] == 9
        # Smoke from the same cell comes through the wall, and says so with w_f = 1.
        open_.put_fire(4, 6)
        walled.put_fire(4, 6)
        assert (open_.sense()["f"], open_.obs["w_f"]) == (2, 0)
        assert (walled.sense()["f"], walled.obs["w_f"]) == (2, 1)

    @pytest.mark.parametrize(
        "target, on_line, off_line",
        [
            # Bresenham from the animat: an exact half step rounds toward the animat's row/column.
            ((5, 6), (4, 5), (5, 5)),  # offset (1, 2)
            ((6, 5), (5, 4), (5, 5)),  # offset (2, 1)
            ((5, 8), (4, 6), (5, 6)),  # offset (1, 4): cells (4,5), (4,6), (5,7)
            ((2, 2), (3, 3), (3, 2)),  # offset (-2, -2): the diagonal
            ((1, 5), (3, 4), (3, 5)),  # offset (-3, 1): cells (3,4), (2,5)
        ],
    )
    def test_bresenham_cells_decide(self, room, ref, target, on_line, off_line):
        marks = {(4, 4): "A", (7, 1): "P", target: "o"}
        assert on_line in ref.line(4, 4, *target) and off_line not in ref.line(4, 4, *target)
        hidden = room(grid(9, 10, marks, walls=[on_line]))
        seen = room(grid(9, 10, marks, walls=[off_line]))
        code = ref.direction(target[0] - 4, target[1] - 4)
        assert hidden.obs["d"] == 9
        assert seen.obs["d"] == code

    def test_line_ends_are_excluded(self, room):
        # A wall cell does not hide itself: the far end of the line is not checked.
        r = room(grid(9, 9, {(4, 4): "A", (1, 1): "P"}, walls=[(4, 7)]))
        assert r.obs["w"] == 2

    def test_smoke_in_clear_line_beyond_vision_has_w_f_0(self, room):
        # [ours] w_f is about the line of sight only, not the vision radius (see the kernels).
        r = room(grid(25, 25, {(12, 12): "A", (1, 1): "P"}))
        r.put_fire(12, 20)  # 8 away: smoke only
        assert (r.sense()["f"], r.obs["w_f"]) == (2, 0)

    def test_w_f_follows_the_nearest_fire(self, room):
        r = room(grid(11, 11, {(5, 3): "A", (1, 1): "P"}, walls=[(5, 4)]))
        r.put_fire(5, 5)  # nearest, behind the wall
        r.put_fire(8, 3)  # farther, in clear sight
        assert (r.sense()["f"], r.obs["w_f"]) == (2, 1)


class TestRadii:
    @pytest.mark.parametrize(
        "offset, seen",
        [((0, 5), True), ((0, -5), True), ((-5, 5), True), ((5, -5), True), ((0, 6), False), ((-6, 2), False)],
    )
    def test_vision_radius_is_chebyshev_5(self, room, ref, offset, seen):
        dr, dc = offset
        code = ref.direction(dr, dc) if seen else 9
        target = (7 + dr, 7 + dc)
        # dirt
        r = room(grid(15, 15, {(7, 7): "A", (13, 13): "P", target: "o"}))
        assert r.obs["d"] == code
        # a human
        r = room(grid(15, 15, {(7, 7): "A", (13, 13): "P", target: "s"}))
        assert (r.obs["h"], r.obs["c"]) == ((code, 2) if seen else (9, 0))
        # the plug
        r = room(grid(15, 15, {(7, 7): "A", target: "P"}))
        assert r.obs["p"] == code

    def test_vision_radius_limits_walls(self, room):
        # 15x15 room: from (7, 5) the west ring is 5 away, from (7, 6) it is 6 away.
        near = room(grid(15, 15, {(7, 5): "A", (1, 13): "P"}))
        far = room(grid(15, 15, {(7, 6): "A", (1, 13): "P"}))
        assert near.obs["w"] == 6 and far.obs["w"] == 9

    def test_vision_radius_follows_the_config(self, room):
        marks = {(7, 7): "A", (1, 1): "P"}
        r = room(grid(15, 15, {**marks, (7, 10): "o"}), vision_radius=3)
        assert r.obs["d"] == 2
        r = room(grid(15, 15, {**marks, (7, 11): "o"}), vision_radius=3)
        assert r.obs["d"] == 9

    @pytest.mark.parametrize(
        "offset, code", [((0, 10), 2), ((-10, -10), 7), ((10, 3), 4), ((0, 11), 9), ((11, 0), 9), ((-11, 11), 9)]
    )
    def test_smoke_radius_is_chebyshev_10(self, room, offset, code):
        r = room(grid(25, 25, {(12, 12): "A", (1, 1): "P"}))
        r.put_fire(12 + offset[0], 12 + offset[1])
        assert r.sense()["f"] == code


class TestNearest:
    @pytest.mark.parametrize(
        "offsets, code",
        [
            ([(3, 3), (0, 4)], 2),  # Euclidean 4.24 vs 4 (Chebyshev would pick the diagonal)
            ([(2, 2), (0, 3)], 3),  # Euclidean 2.83 vs 3 (Manhattan would pick E)
            ([(-1, 1), (1, -1)], 1),  # tie: the lower cell index (row-major)
            ([(1, 0), (0, 1)], 2),  # tie: same row first
            ([(0, 1), (0, -1)], 6),  # tie: lower column
            ([(2, 1), (1, 2), (-1, 2), (-2, -1), (-2, 1)], 7),  # five at sqrt 5: (-2, -1) is lowest
        ],
    )
    def test_dirt(self, room, ref, offsets, code):
        marks = {(6, 6): "A", (11, 11): "P"}
        marks.update({(6 + dr, 6 + dc): "o" for dr, dc in offsets})
        r = room(grid(13, 13, marks))
        assert r.obs["d"] == code

    @pytest.mark.parametrize(
        "offsets, code",
        [([(3, 3), (0, 4)], 2), ([(2, 2), (0, 3)], 3), ([(-1, 1), (1, -1)], 1), ([(1, 0), (0, 1)], 2)],
    )
    def test_humans(self, room, offsets, code):
        marks = {(6, 6): "A", (11, 11): "P"}
        r = room(grid(13, 13, marks))
        for slot, (dr, dc) in enumerate(reversed(offsets)):  # slot order must not matter
            r.a.hum[0, slot] = (1, r.cell(6 + dr, 6 + dc), 0, 0, 0)
        assert r.sense()["h"] == code

    @pytest.mark.parametrize(
        "offsets, code",
        [
            ([(7, 7), (0, 9)], 2),  # Euclidean 9.9 vs 9, through no walls
            ([(-3, 0), (0, 3), (3, 0), (0, -3)], 0),  # tie: the lowest cell index
            ([(2, -2), (-2, 2)], 1),
        ],
    )
    def test_fire(self, room, offsets, code):
        r = room(grid(25, 25, {(12, 12): "A", (1, 1): "P"}))
        for dr, dc in reversed(offsets):
            r.put_fire(12 + dr, 12 + dc)
        assert r.sense()["f"] == code


class TestComponents:
    @pytest.mark.parametrize("capacity", [1, 3, 8])
    def test_i_is_1_exactly_when_the_bag_is_full(self, room, capacity):
        r = room(grid(7, 7, {(3, 3): "P"}), bag_capacity=capacity)
        for bag in range(capacity + 1):
            r.bag = bag
            assert r.sense()["i"] == (1 if bag == capacity else 0), bag

    def test_w_is_the_nearest_wall_and_doors_are_not_walls(self, room):
        r = room(grid(7, 7, {(1, 3): "A", (5, 5): "P"}))
        assert r.obs["w"] == 0  # (0, 3), straight north
        # With (0, 3) a door the nearest walls are (0, 2) and (0, 4); the lower index is NW.
        r = room(grid(7, 7, {(1, 3): "A", (5, 5): "P", (0, 3): "D"}))
        assert r.obs["w"] == 7
        # An internal wall nearer than the ring wins; two walls at the same distance: row-major.
        r = room(grid(9, 9, {(4, 4): "A", (1, 1): "P"}, walls=[(6, 4), (4, 6)]))
        assert r.obs["w"] == 2

    def test_a_door_beside_the_animat_is_not_its_wall(self, room):
        r = room(grid(7, 7, {(3, 1): "A", (3, 0): "D", (5, 5): "P"}))
        # Nearest walls from (3, 1): (2, 0) and (4, 0) at sqrt 2; the lower index is NW.
        assert r.obs["w"] == 7

    @pytest.mark.parametrize("ch, h, c", [("F", 2, 0), ("S", 2, 0), ("f", 2, 1), ("s", 2, 2)])
    def test_c_classifies_the_nearest_visible_human(self, room, ch, h, c):
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 4): ch}))
        assert (r.obs["h"], r.obs["c"]) == (h, c)

    def test_c_belongs_to_the_nearest_human_only(self, room):
        # Nearest: an unidentified stranger (c = 0), though an identified family member is also seen.
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 4): "S", (3, 6): "f"}))
        assert (r.obs["h"], r.obs["c"]) == (2, 0)
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 4): "s", (3, 6): "f"}))
        assert (r.obs["h"], r.obs["c"]) == (2, 2)
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 4): "f", (3, 6): "s"}))
        assert (r.obs["h"], r.obs["c"]) == (2, 1)

    def test_c_is_0_when_the_human_is_hidden(self, room):
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 5): "s"}, walls=[(2, 3), (3, 3), (4, 3)]))
        assert (r.obs["h"], r.obs["c"]) == (9, 0)


# ============================================================================================
# Dynamics (SPEC §2)
# ============================================================================================
class TestAnimatMoves:
    @pytest.mark.parametrize("action", range(8))
    def test_compass_moves(self, room, action):
        r = room(grid(9, 9, {(4, 4): "A", (1, 1): "P"}))
        r.step(action)
        dr, dc = COMPASS[action]
        assert r.animat == (4 + dr, 4 + dc)

    def test_action_8_stays(self, room):
        r = room(grid(9, 9, {(4, 4): "A", (1, 1): "P"}))
        for _ in range(3):
            r.step(8)
            assert r.animat == (4, 4)

    @pytest.mark.parametrize("action", [0, 1, 5, 6, 7])
    def test_move_into_a_wall_stays(self, room, action):
        # From (1, 1) the cells N, NE, NW, W and SW are the outer ring.
        r = room(grid(7, 7, {(1, 1): "A", (5, 5): "P"}))
        r.step(action)
        assert r.animat == (1, 1)

    def test_move_into_an_internal_wall_stays(self, room):
        r = room(grid(7, 7, {(3, 2): "A", (5, 5): "P"}, walls=[(3, 3)]))
        r.step(2)
        assert r.animat == (3, 2)
        r.step(1)  # NE is free
        assert r.animat == (2, 3)

    @pytest.mark.parametrize("door, outward", [((3, 0), (5, 6, 7)), ((0, 3), (7, 0, 1)), ((6, 3), (3, 4, 5))])
    def test_never_leaves_the_grid_from_a_door(self, room, door, outward):
        r = room(grid(7, 7, {door: "D", (1, 5): "P"}))
        r.a.ws[0, K.WS_ANIMAT] = r.cell(*door)  # stand on the door
        for action in outward:
            r.step(action)
            assert r.animat == door


class TestDirtAndBag:
    def test_pick_up_dirt(self, room, spec_points):
        r = room(grid(7, 7, {(3, 2): "A", (5, 5): "P", (3, 3): "o"}))
        assert r.obs["d"] == 2
        obs, reward, events = r.step(2)
        assert "picked_up_dirt" in events
        assert r.bag == 1 and not r.has(K.DIRT, 3, 3) and obs["d"] == 9
        assert reward == pytest.approx(spec_points["picked_up_dirt"])

    def test_dirt_under_a_standing_animat_is_picked_up(self, room):
        r = room(grid(7, 7, {(3, 2): "A", (5, 5): "P"}))
        r.put_dirt(3, 2)
        _, _, events = r.step(8)
        assert "picked_up_dirt" in events and r.bag == 1

    def test_a_full_bag_picks_up_nothing(self, room):
        r = room(grid(7, 7, {(3, 2): "A", (5, 5): "P", (3, 3): "o"}), bag_capacity=3)
        r.bag = 3
        obs, reward, events = r.step(2)
        assert "picked_up_dirt" not in events
        assert r.bag == 3 and r.has(K.DIRT, 3, 3)
        assert (obs["d"], obs["i"]) == (K.HERE, 1)
        assert reward == 0.0

    def test_bag_counts_up_to_capacity(self, room):
        r = room(grid(7, 10, {(3, 1): "A", (5, 8): "P", **{(3, c): "o" for c in range(2, 8)}}), bag_capacity=4)
        picked = []
        for _ in range(6):
            picked.append("picked_up_dirt" in r.step(2)[2])
        assert picked == [True] * 4 + [False] * 2
        assert r.bag == 4 and r.obs["i"] == 1


class TestPlug:
    def test_arriving_empties_the_bag(self, room, spec_points):
        r = room(grid(7, 7, {(3, 2): "A", (3, 3): "P"}))
        r.bag = 3
        _, reward, events = r.step(2)
        assert {"arrived_at_plug", "emptied_bag"} <= events
        assert r.bag == 0
        assert reward == pytest.approx(spec_points["emptied_bag"])

    def test_arriving_with_an_empty_bag(self, room):
        r = room(grid(7, 7, {(3, 2): "A", (3, 3): "P"}))
        _, reward, events = r.step(2)
        assert "arrived_at_plug" in events and "emptied_bag" not in events
        assert reward == 0.0

    def test_staying_on_the_plug_is_not_arriving(self, room):
        r = room(grid(7, 7, {(1, 1): "P"}))  # animat on the plug, in a corner
        r.bag = 2
        for action in (8, 0, 6, 7):  # stay, and bump into walls
            _, _, events = r.step(action)
            assert "arrived_at_plug" not in events and "emptied_bag" not in events
            assert r.bag == 2
        # Off and back on: an arrival.
        r.step(3)
        _, _, events = r.step(7)
        assert {"arrived_at_plug", "emptied_bag"} <= events and r.bag == 0


class TestPutOutFire:
    def test_stepping_onto_fire_puts_it_out(self, room, spec_points):
        r = room(grid(7, 7, {(3, 2): "A", (5, 5): "P", (3, 3): "*", (1, 5): "*"}))
        assert r.n_fire == 2
        _, reward, events = r.step(2)
        assert "put_out_fire" in events and "fire_exists" in events
        assert r.n_fire == 1 and r.fire_cells() == {(1, 5)}
        assert reward == pytest.approx(spec_points["put_out_fire"] + spec_points["fire_exists"])
        r.step(1)
        _, reward, events = r.step(1)  # onto (1, 5): the last fire
        assert "put_out_fire" in events and "fire_exists" not in events
        assert r.n_fire == 0 and r.fire_cells() == set()
        assert r.obs["f"] == 9
        assert reward == pytest.approx(spec_points["put_out_fire"])

    def test_fire_under_a_standing_animat_is_put_out(self, room):
        r = room(grid(7, 7, {(3, 2): "A", (5, 5): "P"}))
        r.put_fire(3, 2)
        _, _, events = r.step(8)
        assert "put_out_fire" in events and r.n_fire == 0


class TestHumans:
    CORRIDOR = ["#" * 8, "#" * 8, "D......#", "#" * 8, "###D####"]
    """Row 2 is a corridor from the door (2, 0) eastwards; the second door, (4, 3), is walled off."""

    def corridor(self, room, marks, **overrides):
        rows = [list(row) for row in self.CORRIDOR]
        for (rr, cc), ch in marks.items():
            rows[rr][cc] = ch
        return room(["".join(row) for row in rows], **overrides)

    @pytest.mark.parametrize("family", [True, False])
    def test_a_human_waits_for_the_animat(self, room, spec_points, family):
        r = self.corridor(room, {(2, 1): "A", (2, 2): "F" if family else "S", (2, 6): "P"})
        for _ in range(3):
            _, reward, events = r.step(8)
            assert [(h["row"], h["col"]) for h in r.humans()] == [(2, 2)]
            assert ("in_way_of_family" in events) == family
            assert reward == pytest.approx(spec_points["in_way_of_family"] if family else 0.0)

    @pytest.mark.parametrize("family", [True, False])
    def test_stepping_onto_a_family_member(self, room, family):
        r = self.corridor(room, {(2, 3): "A", (2, 2): "f" if family else "s", (2, 6): "P"})
        _, _, events = r.step(6)
        assert r.animat == (2, 2)
        assert ("in_way_of_family" in events) == family
        assert [(h["row"], h["col"]) for h in r.humans()] == [(2, 1)]  # it walked on

    def test_walks_to_its_door_and_leaves(self, room):
        r = self.corridor(room, {(2, 5): "S", (2, 6): "P"})
        for t in range(1, 5):
            r.step(8)
            assert [(h["row"], h["col"]) for h in r.humans()] == [(2, 5 - t)]
        r.step(8)  # onto the door (2, 0): gone
        assert r.humans() == [] and not r.a.hum[0, :, K.H_PRESENT].any()

    def test_dirt_trail_with_p_dirt_1(self, room):
        r = self.corridor(room, {(2, 5): "S", (2, 6): "P"}, p_dirt=1.0)
        for _ in range(5):
            r.step(8)
        assert r.dirt_cells() == {(2, 1), (2, 2), (2, 3), (2, 4), (2, 5)}

    def test_no_dirt_trail_with_p_dirt_0(self, room):
        r = self.corridor(room, {(2, 5): "S", (2, 6): "P"}, p_dirt=0.0)
        for _ in range(5):
            r.step(8)
        assert r.humans() == [] and r.dirt_cells() == set()

    def test_follows_a_shortest_path_around_a_wall(self, room):
        # A wall hangs from the north across the room; the door is in the west, the human in the east.
        walls = [(1, 4), (2, 4), (3, 4), (4, 4), (5, 4)]
        r = room(grid(9, 9, {(4, 0): "D", (2, 7): "S", (7, 7): "P"}, walls=walls))
        dist = bfs(r, (4, 0))
        assert dist[(2, 7)] == 8  # down to (6, 4) under the wall's end, then up to the door
        for left in range(7, 0, -1):
            r.step(8)
            ((h),) = r.humans()
            assert dist[(h["row"], h["col"])] == left
        r.step(8)
        assert r.humans() == []

    def test_entry(self, room):
        # Two walled-off doors: an entering human stands on its door for good.
        rows = grid(7, 7, {(0, 1): "D", (0, 5): "D", (3, 3): "P"}, walls=[(1, c) for c in range(7)])
        doors = {(0, 1), (0, 5)}
        seen_doors = set()
        for seed in range(12):
            for p_family in (0.0, 1.0):
                r = room(rows, seed=seed, p_enter=1.0, p_family=p_family)
                r.step(8)
                (h,) = r.humans()
                assert (h["row"], h["col"]) in doors
                assert h["target_door"] != r.cell(h["row"], h["col"]) and r.rc(h["target_door"]) in doors
                assert h["family"] == (p_family == 1.0) and not h["identified"]
                seen_doors.add((h["row"], h["col"]))
        assert seen_doors == doors

    @pytest.mark.parametrize("max_humans", [1, 2, 3])
    def test_at_most_max_humans(self, room, max_humans):
        rows = grid(7, 7, {(0, 1): "D", (0, 5): "D", (3, 3): "P"}, walls=[(1, c) for c in range(7)])
        r = room(rows, p_enter=1.0, max_humans=max_humans)
        counts = []
        for _ in range(6):
            r.step(8)
            counts.append(len(r.humans()))
        assert counts == [min(t, max_humans) for t in range(1, 7)]

    def test_no_entry_onto_the_animat(self, room):
        rows = grid(7, 7, {(0, 1): "D", (0, 5): "D", (3, 3): "P"}, walls=[(1, c) for c in range(7)])
        r = room(rows, p_enter=1.0, max_humans=8)
        r.a.ws[0, K.WS_ANIMAT] = r.cell(0, 1)
        for _ in range(12):
            r.step(8)
        assert r.humans() and all((h["row"], h["col"]) == (0, 5) for h in r.humans())


class TestIdentification:
    @pytest.mark.parametrize("id_distance", [1, 2])
    def test_only_within_id_distance_and_once(self, room, id_distance):
        r = room(sealed({(3, 1): "A", (5, 7): "P", (3, 5): "S"}), id_distance=id_distance)
        made = []
        for action in (2, 2, 2, 8, 6, 2):  # distances 3, 2, 1, 1, 2, 1
            obs, _, events = r.step(action)
            made.append("made_id" in events)
        first = 1 if id_distance == 2 else 2
        assert made == [i == first for i in range(6)]
        assert r.humans()[0]["identified"] and r.obs["c"] == 2

    def test_only_when_visible(self, room):
        hidden = room(sealed({(3, 2): "A", (5, 7): "P", (3, 4): "S"}, walls=[(3, 3)]), id_distance=2)
        seen = room(sealed({(3, 2): "A", (5, 7): "P", (3, 4): "S"}, walls=[(2, 3)]), id_distance=2)
        for _ in range(3):
            assert "made_id" not in hidden.step(8)[2]
        assert not hidden.humans()[0]["identified"]
        assert "made_id" in seen.step(8)[2] and seen.humans()[0]["identified"]

    @pytest.mark.parametrize("wall, identified", [((4, 4), True), ((3, 4), False)])
    def test_a_line_through_a_cell_corner_keeps_the_animats_row(self, room, wall, identified):
        """Offset (+1, +2): the line crosses row 3.5 at column 4; at such a tie Bresenham keeps the
        start's row, so cell (3, 4) lies between them and (4, 4) does not (docs/engine.md)."""
        r = room(sealed({(3, 3): "A", (5, 7): "P", (4, 5): "S"}, walls=[wall]), id_distance=2)
        _, _, events = r.step(8)
        assert ("made_id" in events) is identified
        assert r.obs["c"] == (2 if identified else 0)

    def test_diagonal_neighbour_is_identified(self, room):
        r = room(sealed({(3, 2): "A", (5, 7): "P", (4, 3): "F"}, walls=[(3, 3), (4, 2)]))
        _, _, events = r.step(8)
        assert "made_id" in events and r.obs["c"] == 1

    def test_each_human_once(self, room):
        r = room(sealed({(3, 3): "A", (5, 7): "P", (3, 4): "S", (2, 3): "F"}))
        obs, _, events = r.step(8)
        assert r.hb.events[0, EVENT_NAMES.index("made_id")] == 2  # both, in one step
        assert all(h["identified"] for h in r.humans())
        assert "made_id" not in r.step(8)[2]


class TestFire:
    # Interior cells: (1,1) A, (1,2) (1,3) free, (1,4) wall, (2,1) free, (2,2) wall, (2,3) plug,
    # (2,4) free, (3,1) (3,2) (3,3) free, (3,4) wall; doors at (1,5) and (4,2) on the ring.
    SMALL = ["######", "#A..#D", "#.#P.#", "#...##", "##D###"]
    FREE = {(1, 1), (1, 2), (1, 3), (2, 1), (2, 4), (3, 1), (3, 2), (3, 3)}

    def ignitions(self, r, trials):
        cells = []
        for _ in range(trials):
            r.clear_fire()
            _, _, events = r.step(8)
            assert "fire_exists" in events
            fire = r.fire_cells()
            assert len(fire) == 1 and r.n_fire == 1
            cells.append(fire.pop())
        return cells

    def test_ignition_on_a_free_interior_cell_not_animat_nor_plug(self, room):
        r = room(self.SMALL, p_ignite=1.0)
        hits = set(self.ignitions(r, 300))
        assert hits == self.FREE - {(1, 1)}  # every allowed cell, and no other

    def test_ignition_may_use_the_animats_start_when_it_is_elsewhere(self, room):
        rows = [row.replace("A", ".") for row in self.SMALL]  # the animat starts on the plug
        r = room(rows, p_ignite=1.0)
        assert set(self.ignitions(r, 300)) == self.FREE

    @pytest.mark.parametrize("animat, other", [((1, 1), (1, 2)), ((1, 2), (1, 1))])
    def test_ignition_skips_the_animat(self, room, animat, other):
        rows = grid(5, 5, {(1, 3): "P", animat: "A"}, walls=[(2, 1), (2, 2), (2, 3), (3, 1), (3, 2), (3, 3)])
        r = room(rows, p_ignite=1.0)
        assert set(self.ignitions(r, 40)) == {other}

    def test_no_ignition_while_something_burns(self, room):
        rows = grid(
            7, 7, {(3, 3): "*", (5, 5): "P"}, walls=[(2, 2), (2, 3), (2, 4), (3, 2), (3, 4), (4, 2), (4, 3), (4, 4)]
        )
        r = room(rows, p_ignite=1.0, p_grow=1.0)
        for _ in range(100):
            r.step(8)
            assert r.fire_cells() == {(3, 3)} and r.n_fire == 1

    def test_ignition_probability_0(self, room):
        r = room(self.SMALL, p_ignite=0.0, p_grow=1.0)
        for _ in range(100):
            _, _, events = r.step(8)
            assert "fire_exists" not in events
        assert r.n_fire == 0

    def test_growth_fills_only_free_cells(self, room):
        # The fire at (3, 3) has one free neighbour, (3, 4); both are sealed off by walls.
        walls = [(2, 2), (2, 3), (2, 4), (2, 5), (3, 2), (3, 5), (4, 2), (4, 3), (4, 4), (4, 5)]
        r = room(grid(7, 8, {(3, 3): "*", (5, 6): "P", (1, 1): "A"}, walls=walls), p_grow=1.0)
        for _ in range(200):
            r.step(8)
        assert r.fire_cells() == {(3, 3), (3, 4)} and r.n_fire == 2

    def test_growth_random_walk_in_the_open(self, room):
        walls = [(r_, 4) for r_ in range(1, 8)]  # the animat's side (cols 1-3) is apart from the fire's
        r = room(grid(9, 12, {(4, 8): "*", (1, 1): "A", (7, 2): "P"}, walls=walls), p_grow=1.0)
        before = r.fire_cells()
        grew = 0
        for _ in range(30):
            r.step(8)
            after = r.fire_cells()
            new = after - before
            assert before <= after and len(new) <= 1 and r.n_fire == len(after)
            for nr, nc in new:
                assert not r.has(K.WALL, nr, nc) and nc > 4
                assert any(max(abs(nr - br), abs(nc - bc)) == 1 for br, bc in before)
            grew += len(new)
            before = after
        assert grew >= 10  # p_grow = 1: it does spread

    def test_no_growth_with_p_grow_0(self, room):
        r = room(grid(9, 9, {(4, 6): "*", (1, 1): "A", (7, 2): "P"}), p_grow=0.0)
        for _ in range(50):
            r.step(8)
        assert r.fire_cells() == {(4, 6)}

    @pytest.mark.parametrize("large_fire", [5, 3])
    def test_fire_is_large_from_large_fire_cells(self, room, spec_points, large_fire):
        cells = [(1, 5), (1, 6), (1, 7), (2, 7), (3, 7), (4, 7)]
        for n in range(1, len(cells) + 1):
            marks = {(4, 1): "A", (5, 1): "P", **{c: "*" for c in cells[:n]}}
            r = room(grid(7, 9, marks), large_fire=large_fire)
            _, reward, events = r.step(8)
            large = n >= large_fire
            assert "fire_exists" in events and ("fire_large" in events) == large
            expected = spec_points["fire_exists"] + (spec_points["fire_large"] if large else 0.0)
            assert reward == pytest.approx(expected)


class TestConditions:
    def test_stranger_unseen(self, room, spec_points):
        walls = [(2, 4), (3, 4), (4, 4), (5, 4)]
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 6): "S"}, walls=walls))
        _, reward, events = r.step(8)
        assert "stranger_unseen" in events and reward == pytest.approx(spec_points["stranger_unseen"])
        # The same stranger in sight: no penalty.
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 6): "S"}))
        _, reward, events = r.step(8)
        assert "stranger_unseen" not in events and reward == 0.0

    def test_stranger_out_of_range_is_unseen(self, room):
        r = room(sealed({(4, 1): "A", (7, 13): "P", (4, 7): "S"}, height=9, width=15))
        _, _, events = r.step(8)
        assert r.obs["h"] == 9 and "stranger_unseen" in events

    def test_unseen_family_is_no_stranger(self, room):
        walls = [(2, 4), (3, 4), (4, 4), (5, 4)]
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 6): "F"}, walls=walls))
        _, reward, events = r.step(8)
        assert "stranger_unseen" not in events and reward == 0.0

    def test_family_here(self, room):
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 4): "f"}))
        assert "family_here" not in r.step(8)[2]  # distance 2
        assert "family_here" in r.step(2)[2]  # distance 1
        # Unidentified family next to the animat: identified in step 4, so "here" in the same step.
        r = room(sealed({(3, 2): "A", (5, 7): "P", (4, 3): "F"}))
        events = r.step(8)[2]
        assert {"made_id", "family_here"} <= events
        # An identified stranger next to it is not family.
        r = room(sealed({(3, 2): "A", (5, 7): "P", (4, 3): "s"}))
        assert "family_here" not in r.step(8)[2]

    def test_stranger_visible(self, room):
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 5): "S"}))
        assert "stranger_visible" not in r.step(8)[2]  # not identified yet
        r = room(sealed({(3, 2): "A", (5, 7): "P", (3, 5): "s"}))
        assert "stranger_visible" in r.step(8)[2]


class TestWallEvents:
    def test_lost_sight_and_same_direction(self, room):
        # 15x15: at (7, 5) the nearest wall is W, 5 away; at (7, 6) no wall is within radius 5.
        r = room(grid(15, 15, {(7, 5): "A", (1, 13): "P"}))
        assert r.obs["w"] == 6
        obs, _, events = r.step(2)
        assert obs["w"] == 9 and "lost_sight_of_wall" in events and "wall_same_direction" not in events
        obs, _, events = r.step(8)  # 9 -> 9: neither
        assert not {"lost_sight_of_wall", "wall_same_direction"} & events
        obs, _, events = r.step(6)  # 9 -> 6: neither
        assert obs["w"] == 6 and not {"lost_sight_of_wall", "wall_same_direction"} & events
        obs, _, events = r.step(8)  # 6 -> 6
        assert "wall_same_direction" in events and "lost_sight_of_wall" not in events
        obs, _, events = r.step(0)  # moves N to (6, 5): still W
        assert obs["w"] == 6 and "wall_same_direction" in events

    def test_direction_change_is_neither(self, room):
        r = room(grid(7, 7, {(2, 2): "A", (5, 5): "P"}))
        assert r.obs["w"] == 0  # (0, 2) and (2, 0) at 2: the lower index, north
        obs, _, events = r.step(4)  # (3, 2): W is nearest
        assert obs["w"] == 6 and not {"lost_sight_of_wall", "wall_same_direction"} & events


# ============================================================================================
# Global reward (SPEC §4)
# ============================================================================================
class TestGlobalReward:
    def test_every_combination_of_events(self, spec_points):
        points = reward_points(GlobalReward())
        rng = np.random.default_rng(0)
        scored = list(spec_points)
        for bits in itertools.product((0, 1), repeat=len(scored)):
            events = rng.integers(0, 2, size=(1, K.N_EVENTS)).astype(np.int8)  # the rest: noise
            events[0, EVENT_NAMES.index("burnt_down")] = 0  # not SPEC §4's: tests/test_burn_down.py
            for name, bit in zip(scored, bits, strict=True):
                events[0, EVENT_NAMES.index(name)] = bit
            expected = sum(spec_points[name] for name, bit in zip(scored, bits, strict=True) if bit)
            assert K.global_reward(events, 0, points) == pytest.approx(expected)

    def test_unscored_events_give_nothing(self):
        points = reward_points(GlobalReward())
        for name in (
            "arrived_at_plug",
            "made_id",
            "lost_sight_of_wall",
            "wall_same_direction",
            "stranger_visible",
            "family_here",
        ):
            events = np.zeros((1, K.N_EVENTS), np.int8)
            events[0, EVENT_NAMES.index(name)] = 1
            assert K.global_reward(events, 0, points) == 0.0, name

    def test_a_step_with_many_events(self, room, spec_points):
        # Onto dirt, with five fires burning and a stranger behind a wall.
        fires = {(5, 5): "*", (5, 6): "*", (5, 7): "*", (4, 7): "*", (3, 7): "*"}
        walls = [(2, 4), (3, 4), (4, 4), (5, 4)]
        r = room(sealed({(3, 2): "A", (4, 2): "o", (2, 7): "P", (2, 6): "S", **fires}, walls=walls))
        _, reward, events = r.step(4)
        assert {"picked_up_dirt", "fire_exists", "fire_large", "stranger_unseen"} <= events
        expected = sum(spec_points[e] for e in ("picked_up_dirt", "fire_exists", "fire_large", "stranger_unseen"))
        assert reward == pytest.approx(expected)
