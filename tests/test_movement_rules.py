"""SPEC §2.1's two movement rules the paper leaves open: action noise and wall sliding."""

from __future__ import annotations

import numpy as np
import pytest

from tests.test_world_rules import COMPASS, grid
from wlcli.config import WorldConfig
from wlcli.errors import ConfigError
from wlcli.world import kernels as K


class TestActionNoise:
    @pytest.mark.parametrize("noise, chosen", [(0.3, 2), (0.8, 8), (1.0, 5)])
    def test_executed_action_is_the_chosen_one_or_a_uniform_draw(self, room, noise, chosen):
        """Over many draws from one spot: P(chosen) = 1 - p + p/9, every other action p/9."""
        r = room(grid(9, 9, {(4, 4): "A", (1, 1): "P"}), action_noise=noise)
        centre = r.cell(4, 4)
        offsets = {COMPASS.get(a, (0, 0)): a for a in range(9)}
        counts = np.zeros(9, int)
        n = 18_000
        for _ in range(n):
            r.a.ws[0, K.WS_ANIMAT] = centre
            r.step(chosen)
            row, col = r.animat
            counts[offsets[(row - 4, col - 4)]] += 1
        expected = np.full(9, n * noise / 9)
        expected[chosen] += n * (1 - noise)
        sigma = np.sqrt(expected * (1 - expected / n)) + 1e-9
        assert np.all(np.abs(counts - expected) <= 4.5 * sigma), (counts, expected)
        if noise < 1.0:
            assert counts.argmax() == chosen

    def test_no_noise_is_exact(self, room):
        r = room(grid(9, 9, {(4, 4): "A", (1, 1): "P"}), action_noise=0.0)
        for _ in range(200):
            r.a.ws[0, K.WS_ANIMAT] = r.cell(4, 4)
            r.step(3)
            assert r.animat == (5, 5)

    def test_noise_draws_from_the_worlds_own_stream(self, room):
        """Same seed, same noisy moves; another seed, other moves."""

        def path(seed):
            r = room(grid(9, 9, {(4, 4): "A", (1, 1): "P"}), seed=seed, action_noise=0.5)
            out = []
            for _ in range(60):
                r.step(2)
                out.append(r.animat)
            return out

        assert path(3) == path(3)
        assert path(3) != path(4)

    @pytest.mark.parametrize("bad", [-0.1, 1.5])
    def test_out_of_range_is_refused(self, bad):
        with pytest.raises(ConfigError, match=r"world.action_noise = .* allowed is a probability in \[0, 1\]"):
            WorldConfig(action_noise=bad)


class TestWallSlide:
    # The animat at (3, 3) of a 7x7 room; action 1 (NE) aims at (2, 4).
    def _step(self, room, walls, slide=True, seed=0):
        r = room(grid(7, 7, {(3, 3): "A", (5, 1): "P"}, walls=walls), seed=seed, wall_slide=slide)
        _, _, events = r.step(1)
        return r.animat, events

    def test_blocked_diagonal_slides_north_when_east_is_a_wall(self, room):
        assert self._step(room, [(2, 4), (3, 4)])[0] == (2, 3)

    def test_blocked_diagonal_slides_east_when_north_is_a_wall(self, room):
        assert self._step(room, [(2, 4), (2, 3)])[0] == (3, 4)

    def test_both_axes_walled_stays_and_is_stuck(self, room):
        cell, events = self._step(room, [(2, 4), (2, 3), (3, 4)])
        assert cell == (3, 3) and "stuck" in events

    def test_a_free_diagonal_is_taken_even_between_two_walls(self, room):
        """Sliding changes only blocked moves: a free diagonal cell is entered as before."""
        assert self._step(room, [(2, 3), (3, 4)])[0] == (2, 4)

    def test_both_axes_free_slides_along_one_never_through_the_corner(self, room):
        ends = {self._step(room, [(2, 4)], seed=s)[0] for s in range(40)}
        assert ends == {(2, 3), (3, 4)}

    def test_off_without_wall_slide(self, room):
        cell, events = self._step(room, [(2, 4), (2, 3)], slide=False)
        assert cell == (3, 3) and "stuck" in events

    @pytest.mark.parametrize("action", [0, 2, 4, 6])
    def test_straight_moves_never_slide(self, room, action):
        dr, dc = COMPASS[action]
        r = room(grid(7, 7, {(3, 3): "A", (5, 1): "P"}, walls=[(3 + dr, 3 + dc)]), wall_slide=True)
        r.step(action)
        assert r.animat == (3, 3)

    def test_against_the_outer_ring(self, room):
        """From (1, 1), NE aims at the ring (0, 2): it slides east along the free axis."""
        r = room(grid(7, 7, {(1, 1): "A", (5, 5): "P"}), wall_slide=True)
        r.step(1)
        assert r.animat == (1, 2)


class TestStuckAndStayed:
    def test_stay_is_stayed_not_stuck(self, room):
        r = room(grid(7, 7, {(3, 3): "A", (5, 1): "P"}))
        _, _, events = r.step(8)
        assert "stayed" in events and "stuck" not in events

    def test_a_move_made_is_neither(self, room):
        r = room(grid(7, 7, {(3, 3): "A", (5, 1): "P"}))
        _, _, events = r.step(2)
        assert "stayed" not in events and "stuck" not in events
