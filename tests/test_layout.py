"""A collection's layout (wlcli.agents.layout): the house robot's agents as data the loops read."""

from __future__ import annotations

import numpy as np
import pytest

from wlcli.agents import layout
from wlcli.agents.collection import HOUSE, N_STATES, Q_OFFSET, Q_SIZE, W_SIZE
from wlcli.world import kernels as K


def test_the_house_layout_has_the_papers_subspaces():
    # SPEC §5: A_d senses (d, i): 10 x 2 states; A_p (p), A_c and A_w (w): 10; A_u, A_s, A_m (h, c): 30;
    # A_f (f, w_f): 20; nine actions each.
    assert N_STATES.tolist() == [20, 10, 10, 10, 30, 30, 30, 20]
    assert (Q_SIZE, W_SIZE) == (1440, 160)
    assert Q_OFFSET.tolist() == [0, 180, 270, 360, 450, 720, 990, 1260]


def test_each_agents_state_is_the_mixed_radix_of_what_it_senses():
    rng = np.random.default_rng(0)
    obs = np.stack([rng.integers(0, n, size=50) for n in K.STATE_NVEC], axis=1).astype(np.int64)
    d, i, p, w, h, c, f, wf = obs.T
    want = [d * 2 + i, p, w, w, h * 3 + c, h * 3 + c, h * 3 + c, f * 2 + wf]
    for a in range(8):
        got = [layout.state(HOUSE, a, obs, b) for b in range(obs.shape[0])]
        assert got == want[a].tolist(), a
    # a layout of its own: three senses, the last one first
    mine = layout.layout([(6, 7, 2)], K.STATE_NVEC, [0], [False], n_actions=9)
    assert [layout.state(mine, 0, obs, b) for b in range(5)] == ((f * 2 + wf) * 10 + p)[:5].tolist()


def test_a_signal_is_its_event_or_where_it_says_so_the_events_absence():
    events = np.zeros((2, K.N_EVENTS), np.int64)
    events[1, K.E_PICKED_DIRT] = 1
    events[1, K.E_FAMILY_HERE] = 1
    assert [layout.signal(HOUSE, 0, events, b) for b in (0, 1)] == [0.0, 1.0]  # A_d: picked up dirt
    assert [layout.signal(HOUSE, 6, events, b) for b in (0, 1)] == [1.0, 0.0]  # A_m: no family member near


def test_a_layout_refuses_what_does_not_fit():
    with pytest.raises(ValueError, match="an event each"):
        layout.layout([(0,), (1,)], K.STATE_NVEC, [0], [False, False], n_actions=9)
    with pytest.raises(ValueError, match="sensing a component"):
        layout.layout([()], K.STATE_NVEC, [0], [False], n_actions=9)
