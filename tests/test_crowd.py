"""Single-goal crowds (issue 24, experiment 3; docs/further.md)."""

from __future__ import annotations

import numpy as np
import pytest

from wlcli.agents import layout
from wlcli.agents.collection import agent_signal, agent_state
from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.experiment import crowd as C
from wlcli.learning import LearnConfig, Protocol
from wlcli.selection.registry import get_method
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch

pytestmark = pytest.mark.study  # `make test-studies`: minutes of compiling for one experiment

SMALL = LearnConfig(q_steps=4000, w_steps=2000, house_steps=500)
PROTOCOL = Protocol(steps=2000, houses=4, repeats=2)


def test_the_af_kind_senses_and_is_rewarded_as_af():
    # Kind 0 (sense 0, reward 0) is the house robot's A_f (agent 7), state by state and event by event;
    # the crowd's layout is read by the same kernels as the house's (wlcli.agents.layout).
    hb = HouseBatch(WorldConfig(p_ignite=0.1, p_grow=0.5), batch=4, seed=1)
    hb.reset()
    agents = C.crowd_spec(8, np.random.default_rng(0)).agents()  # kinds 0-7: senses 0-3, then rewards 0, 1
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(2000):
        out = hb.step(rng.integers(0, 9, size=4))
        for b in range(4):
            assert layout.state(agents, 0, out.obs, b) == agent_state(7, out.obs, b)
            assert layout.signal(agents, 0, out.events, b) == agent_signal(7, out.events, b)
            assert layout.state(agents, 1, out.obs, b) == out.obs[b, K.S_F]
            assert layout.signal(agents, 5, out.events, b) == (0.0 if out.events[b, K.E_FIRE_LARGE] else 1.0)
            s2, s3 = layout.state(agents, 2, out.obs, b), layout.state(agents, 3, out.obs, b)
            f, wf = out.obs[b, K.S_F], out.obs[b, K.S_WF]
            assert s2 == (f * 2 + wf) * 10 + out.obs[b, K.S_W] and s3 == (f * 2 + wf) * 10 + out.obs[b, K.S_P]
            seen.add(s2)
    assert len(seen) > 20


def test_the_house_loops_give_the_same_bits_for_its_layout_as_arrays_and_as_constants():
    # The house's callers pass no layout (None): the loops are compiled for HOUSE as constants. Passed
    # as arrays, as a crowd's is, the same layout must give the same tables, counts and scores.
    from wlcli.agents.collection import HOUSE, N_AGENTS, init_tables
    from wlcli.families import loops

    world, protocol = WorldConfig(), Protocol(steps=1500, houses=2, repeats=1)
    r = np.random.default_rng(4).uniform(0.1, 1.0, size=(2, N_AGENTS))
    for method in ("w-learning", "negotiated", "collective-unhappiness", "collective-happiness", "wq"):
        mid = get_method(method).id
        outs = []
        for lay in (None, HOUSE):
            q, w = init_tables(r, [np.random.default_rng(s) for s in (1, 2)], 0.1, 0.1)
            batch = HouseBatch(world, batch=2, seed=3)
            counts = np.zeros((2, 4), np.int64)
            xs = np.zeros((2, N_AGENTS), np.int64)
            scratch = loops.Scratch(np.array([5, 6], np.uint64), xs, xs.copy(), np.zeros((2, N_AGENTS)))
            args = (mid, loops.Phases(2000, 2000, 700), batch.worlds, lay, loops.Tables(q, w, r),
                    loops.Rates(0.2, 0.1, 0.9), scratch, counts)  # fmt: skip
            assert loops.learn_range(0, 2, *args) == -1
            batch = HouseBatch(world, batch=4, seed=9)
            B = 4
            scores = loops.Scores(np.zeros(B), np.zeros((B, N_AGENTS), np.int64), np.zeros(B, np.int64),
                                  np.zeros((B, N_AGENTS + 2), np.int64), np.zeros(B, np.int64),
                                  np.zeros((B, 20), np.int64), np.zeros((B, 20), np.int64),
                                  np.zeros((B, K.N_EVENTS), np.int64))  # fmt: skip
            steps = np.full(B, protocol.steps // protocol.houses, np.int64)
            cid = np.array([0, 0, 1, 1], np.int64)
            rng = np.arange(1, B + 1, dtype=np.uint64)
            assert (
                loops.exploit_range(
                    0, B, mid, steps, batch.worlds, lay, q, w, cid, rng, np.zeros((B, 8), np.int64), scores
                )
                == -1
            )
            outs.append((q, w, counts, *scores))
        for a, b in zip(*outs, strict=True):
            assert np.array_equal(a, b), method
        assert outs[0][2][:, 0].sum() == 4000 and outs[0][3].any()  # it learnt and it scored


def test_a_crowd_cycles_its_kinds_and_draws_its_strengths():
    spec = C.crowd_spec(16, np.random.default_rng(3))
    assert spec.sense.tolist() == [0, 1, 2, 3] * 4 and spec.reward.tolist() == [0] * 4 + [1] * 4 + [0] * 4 + [1] * 4
    assert ((0.2 <= spec.r) & (spec.r <= 1.0)).all() and len(set(spec.r)) == 16
    assert spec.q_size == 9 * (20 + 10 + 200 + 200) * 4 and spec.w_size == (20 + 10 + 200 + 200) * 4
    with pytest.raises(WlError, match="1 or more"):
        C.crowd_spec(0, np.random.default_rng(0))


def test_an_absent_agent_never_decides_and_one_agent_is_obeyed_always():
    spec = C.crowd_spec(8, np.random.default_rng(1))
    learnt = C.learn_crowd("w-learning", spec, WorldConfig(), SMALL, 2)
    present = np.array([True, False] * 4)
    for method in C.METHODS:
        ev = C.evaluate_crowd(method, spec, learnt, WorldConfig(), PROTOCOL, seed=5, present=present)
        assert (ev["win_share"][~present] == 0).all() and ev["win_share"].sum() == pytest.approx(1.0)
    alone = np.zeros(8, bool)
    alone[3] = True
    a = C.evaluate_crowd("w-learning", spec, learnt, WorldConfig(), PROTOCOL, seed=5, present=alone)
    b = C.evaluate_crowd("negotiated", spec, learnt, WorldConfig(), PROTOCOL, seed=5, present=alone)
    assert a["win_share"][3] == 1.0 and np.array_equal(a["score"], b["score"])  # one agent: no competition
    with pytest.raises(WlError, match="at least one present"):
        C.evaluate_crowd("negotiated", spec, learnt, WorldConfig(), PROTOCOL, seed=5, present=np.zeros(8, bool))


def test_the_goals_score_is_the_fire_terms():
    # No humans and no dirt: the global reward is the fire's terms alone (the plug pays only a bag).
    world = WorldConfig(p_enter=0.0, initial_dirt=0, p_ignite=0.05)
    spec = C.crowd_spec(4, np.random.default_rng(0))
    learnt = C.learn_crowd("negotiated", spec, world, SMALL, 1)
    ev = C.evaluate_crowd("negotiated", spec, learnt, world, PROTOCOL, seed=2)
    assert np.allclose(ev["fire_score"], ev["score"]) and (ev["fire_score"] != 0).any()
    ev = C.evaluate_crowd("negotiated", spec, learnt, WorldConfig(), PROTOCOL, seed=2)
    assert not np.allclose(ev["fire_score"], ev["score"])  # with humans and dirt, it is a part


def test_learning_writes_w_only_for_w_learning_and_is_repeatable():
    spec = C.crowd_spec(8, np.random.default_rng(1))
    wl = C.learn_crowd("w-learning", spec, WorldConfig(), SMALL, 4)
    ng = C.learn_crowd("negotiated", spec, WorldConfig(), SMALL, 4)
    again = C.learn_crowd("w-learning", spec, WorldConfig(), SMALL, 4)
    assert np.array_equal(wl.q, again.q) and np.array_equal(wl.w, again.w)
    assert (ng.w <= 0).all() and (wl.w > 0).any()  # W starts at or below 0; only the W phase lifts it
    # The Q phase is the same for both (same seed, same random actions); W-learning's W phase goes on.
    short = C.learn_crowd("w-learning", spec, WorldConfig(), LearnConfig(q_steps=4000, w_steps=0, house_steps=500), 4)
    assert np.array_equal(short.q, ng.q)
    with pytest.raises(WlError, match="arbitrated by"):
        C.learn_crowd("wq", spec, WorldConfig(), SMALL, 4)


def test_a_crowd_of_af_learns_the_house_robots_af_table():
    # The same houses, the same random actions, tables from 0: the crowd's (f, w_f) put-out agent at
    # strength 1 ends its Q phase with the house robot's A_f table, to the bit.
    from wlcli.agents.collection import N_STATES, Q_OFFSET
    from wlcli.families.tabular import learn
    from wlcli.learning import root
    from wlcli.selection.registry import get_method

    learning = LearnConfig(q_steps=6000, w_steps=0, house_steps=1000, q_init=0.0, w_init=0.0)
    seed = root(7)
    house = learn(get_method("wq"), np.ones((1, 8)), WorldConfig(), learning, [seed]).q[0]
    crowd = C.learn_crowd("negotiated", C.single_spec(), WorldConfig(), learning, seed).q[0]
    af = house[Q_OFFSET[7] : Q_OFFSET[7] + N_STATES[7] * 9]
    assert np.abs(af).sum() > 0 and np.array_equal(crowd, af)
