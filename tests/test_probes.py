"""The probes of the nets on problems whose answer is known by hand."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from wlcli.agents.collection import Q_OFFSET, Q_SIZE
from wlcli.experiment.probes import compare_agents, straight_moves
from wlcli.selection import agent_hierarchy
from wlcli.world import kernels as K

D, I, P, W, H, C, F, WF = range(8)


@njit
def _winner(obs):
    return agent_hierarchy.winner(obs, 0)


@pytest.mark.parametrize(
    "state, agent",
    [
        ({F: 3, H: 2, C: 2, I: 1}, 7),  # fire first, whatever else is seen
        ({F: 9, H: 2, C: 1, I: 1}, 6),  # then a human: family -> A_m
        ({F: 9, H: 5, C: 2}, 5),  # a stranger -> A_s
        ({F: 9, H: 5, C: 0}, 5),  # not yet identified -> A_s
        ({F: 9, H: 9, I: 1, P: 4}, 1),  # then a full bag -> A_p
        ({F: 9, H: 9, I: 0, D: 4}, 0),  # else dirt -> A_d
        ({F: 9, H: 9, I: 0, D: 9}, 0),
    ],
)
def test_the_fixed_switch_obeys_the_plain_programs_order(state, agent):
    obs = np.full((1, 8), 9, np.int64)
    obs[0, [I, C, WF]] = 0
    for k, v in state.items():
        obs[0, k] = v
    assert _winner(obs) == agent


def test_agents_whose_greedy_is_the_straight_move_score_every_state():
    q = np.zeros(Q_SIZE)
    for agent in (0, 1, 5, 6, 7):
        for state, move, _case in straight_moves(agent):
            q[Q_OFFSET[agent] + state * K.N_ACTIONS + move] = 1.0
    rows = compare_agents(q)
    assert {r.agent for r in rows} == {"A_d", "A_p", "A_s", "A_m", "A_f"}
    assert all(r.straight == r.states == r.within_45 for r in rows)
    # turned by 45 degrees: no state straight, every one within 45; by 90: none within
    for turn, within in ((1, True), (2, False)):
        q = np.zeros(Q_SIZE)
        for agent in (0, 1, 5, 6, 7):
            for state, move, _case in straight_moves(agent):
                q[Q_OFFSET[agent] + state * K.N_ACTIONS + (move + turn) % 8] = 1.0
        rows = compare_agents(q)
        assert all(r.straight == 0 and r.within_45 == (r.states if within else 0) for r in rows)


def test_the_straight_move_from_family_is_away():
    assert all(move == (state // 3 + 4) % 8 and state % 3 == 1 for state, move, _c in straight_moves(6))


def test_the_capacity_probe_runs_small_and_reports_both_policies():
    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import capacity_probe

    plan = resolve(None, None, "q", 2, "quick", steps=600, houses=3, repeats=2)
    out = capacity_probe(plan, samples=2_000, sweeps=2)
    assert out["samples"] == 2_000 and 0.0 <= out["greedy_agreement"] <= 1.0
    assert out["fit_rmse"] > 0 and out["value_sd"] > 0
    for name in ("table", "nets"):
        lo, hi = out[name]["ci95"]
        assert lo <= out[name]["score"] <= hi
    assert out == capacity_probe(plan, samples=2_000, sweeps=2)  # same seed, same record
