"""Single-goal crowds (issue 24, experiment 3; docs/further.md)."""

from __future__ import annotations

import numpy as np
import pytest

from wlcli.agents.collection import agent_signal, agent_state
from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.experiment import crowd as C
from wlcli.learning import LearnConfig, Protocol
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch

pytestmark = pytest.mark.study  # `make test-studies`: minutes of compiling for one experiment

SMALL = LearnConfig(q_steps=4000, w_steps=2000, house_steps=500)
PROTOCOL = Protocol(steps=2000, houses=4, repeats=2)


def test_the_af_kind_senses_and_is_rewarded_as_af():
    # Sense 0 with reward 0 is the house robot's A_f (agent 7), state by state and event by event.
    hb = HouseBatch(WorldConfig(p_ignite=0.1, p_grow=0.5), batch=4, seed=1)
    hb.reset()
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(2000):
        out = hb.step(rng.integers(0, 9, size=4))
        for b in range(4):
            assert C.crowd_state(0, out.obs, b) == agent_state(7, out.obs, b)
            assert C.crowd_signal(0, out.events, b) == agent_signal(7, out.events, b)
            assert C.crowd_state(1, out.obs, b) == out.obs[b, K.S_F]
            assert C.crowd_signal(1, out.events, b) == (0.0 if out.events[b, K.E_FIRE_LARGE] else 1.0)
            s2, s3 = C.crowd_state(2, out.obs, b), C.crowd_state(3, out.obs, b)
            assert 0 <= s2 < 200 and 0 <= s3 < 200
            seen.add(s2)
    assert len(seen) > 20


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
        ev = C.evaluate_crowd(method, spec, learnt, WorldConfig(), PROTOCOL, 5, present=present)
        assert (ev["win_share"][~present] == 0).all() and ev["win_share"].sum() == pytest.approx(1.0)
    alone = np.zeros(8, bool)
    alone[3] = True
    a = C.evaluate_crowd("w-learning", spec, learnt, WorldConfig(), PROTOCOL, 5, present=alone)
    b = C.evaluate_crowd("negotiated", spec, learnt, WorldConfig(), PROTOCOL, 5, present=alone)
    assert a["win_share"][3] == 1.0 and np.array_equal(a["score"], b["score"])  # one agent: no competition
    with pytest.raises(WlError, match="at least one present"):
        C.evaluate_crowd("negotiated", spec, learnt, WorldConfig(), PROTOCOL, 5, present=np.zeros(8, bool))


def test_the_goals_score_is_the_fire_terms():
    # No humans and no dirt: the global reward is the fire's terms alone (the plug pays only a bag).
    world = WorldConfig(p_enter=0.0, initial_dirt=0, p_ignite=0.05)
    spec = C.crowd_spec(4, np.random.default_rng(0))
    learnt = C.learn_crowd("negotiated", spec, world, SMALL, 1)
    ev = C.evaluate_crowd("negotiated", spec, learnt, world, PROTOCOL, 2)
    assert np.allclose(ev["fire_score"], ev["score"]) and (ev["fire_score"] != 0).any()
    ev = C.evaluate_crowd("negotiated", spec, learnt, WorldConfig(), PROTOCOL, 2)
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
