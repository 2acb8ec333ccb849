"""The burn-down rule of issue 24, experiment 2 (docs/further.md): a fire that stays large for
`burn_after` steps in a row burns the house down, costs `reward.burnt_down` once, and the house
starts again from its start state; 0 (the default) never burns. Hand-made houses as in
tests/test_world_rules.py (deterministic: no growth, no ignition, no entries)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import SPEC_POINTS
from tests.test_world_rules import grid
from wlcli.config import WorldConfig
from wlcli.errors import ConfigError
from wlcli.world import kernels as K

FIRE5 = [(1, 5), (1, 6), (1, 7), (2, 7), (3, 7)]
"""Five burning cells: a large fire (SPEC §2.5), far from the animat, which stands still."""


def burning(room, burn_after, fire=FIRE5, **kw):
    marks = {(4, 1): "A", (5, 1): "P", (5, 4): "S", **{c: "*" for c in fire}}
    r = room(grid(7, 9, marks), burn_after=burn_after, **kw)
    r.put_dirt(2, 2)
    r.put_dirt(3, 3)
    return r


def test_a_large_fire_left_alone_burns_the_house_down_on_the_kth_step(room):
    r = burning(room, burn_after=4)
    walls = r.a.cells[0] & K.WALL
    doors = r.a.cells[0] & K.DOOR
    r.bag = 2
    for t in range(3):
        _, reward, events = r.step(8)
        assert "burnt_down" not in events and "fire_large" in events
        assert reward == pytest.approx(
            SPEC_POINTS["fire_exists"]
            + SPEC_POINTS["fire_large"]
            + SPEC_POINTS["stranger_unseen"] * ("stranger_unseen" in events)
        )
        assert r.n_fire == 5 and r.a.ws[0, K.WS_LARGE_RUN] == t + 1
    _, reward, events = r.step(8)
    assert "burnt_down" in events
    # The house ends: nothing burns, the animat is back on the plug with an empty bag, the humans
    # are gone, and the dirt is swept (a house from a map starts with none: `from_text`); the
    # layout stands as it was. (A drawn house's fresh dirt: the last test.)
    assert r.n_fire == 0 and r.fire_cells() == set()
    assert r.animat == (5, 1) and r.bag == 0 and r.humans() == []
    assert r.dirt_cells() == set()
    assert (r.a.cells[0] & K.WALL == walls).all() and (r.a.cells[0] & K.DOOR == doors).all()
    # Its points: the penalty once, and none of the fire's (the new house does not burn).
    assert "fire_exists" not in events and "fire_large" not in events
    assert reward == pytest.approx(WorldConfig().reward.burnt_down)
    assert r.obs["f"] == K.NONE_VISIBLE
    _, reward, events = r.step(8)  # and it goes on as a fresh house
    assert "burnt_down" not in events and reward == 0.0


def test_putting_a_cell_out_restarts_the_clock(room):
    # The animat beside the fire puts one cell out: the fire is no longer large, the clock stops.
    r = room(grid(7, 9, {(2, 6): "A", (5, 1): "P", **{c: "*" for c in FIRE5}}), burn_after=3)
    r.step(8)
    r.step(8)
    assert r.a.ws[0, K.WS_LARGE_RUN] == 2
    _, _, events = r.step(1)  # north-east onto (1, 7)
    assert "put_out_fire" in events and "fire_large" not in events and r.a.ws[0, K.WS_LARGE_RUN] == 0
    r.put_fire(2, 6)  # large again (where the animat stood): the clock starts from zero
    for _ in range(2):
        _, _, events = r.step(8)
        assert "burnt_down" not in events
    _, _, events = r.step(8)
    assert "burnt_down" in events


def test_a_small_fire_never_burns_the_house(room):
    r = burning(room, burn_after=2, fire=FIRE5[:4])
    for _ in range(50):
        _, _, events = r.step(8)
        assert "burnt_down" not in events and r.n_fire == 4


def test_burn_after_0_never_burns(room):
    r = burning(room, burn_after=0)
    for _ in range(200):
        _, _, events = r.step(8)
        assert "burnt_down" not in events and r.n_fire == 5


def test_the_penalty_is_a_point_of_the_global_reward(room):
    r = burning(room, burn_after=1, reward={"burnt_down": -7.0})
    _, reward, events = r.step(8)
    assert "burnt_down" in events and reward == pytest.approx(-7.0)


def test_burn_after_must_not_be_negative():
    with pytest.raises(ConfigError, match="burn_after"):
        WorldConfig(burn_after=-1)


DEFAULT_DIGEST = "dc699c03cfa09082c05790905090dc12bbbf7aebf915242b0f9b582511742a13"
"""sha256 of the default world's states, first 15 event columns and rewards (8 worlds, seed 11, 2,000
random steps, actions from default_rng(5)), computed by this test's code at commit 01f5e0d~1, before
the burn-down rule existed."""


def test_the_default_world_steps_as_before_the_rule_to_the_bit():
    import hashlib

    from wlcli.world.engine import HouseBatch

    for reward in ({}, {"burnt_down": -99.0}):  # burn_after 0: its points never count
        hb = HouseBatch(WorldConfig(reward=reward), batch=8, seed=11)
        hb.reset()
        rng = np.random.default_rng(5)
        h = hashlib.sha256()
        for _ in range(2000):
            out = hb.step(rng.integers(0, 9, size=8))
            h.update(out.obs.astype(np.int64).tobytes())
            h.update(out.events[:, :15].astype(np.int8).tobytes())
            h.update(out.reward.astype(np.float64).tobytes())
            assert not out.events[:, 15].any()
        assert h.hexdigest() == DEFAULT_DIGEST


def test_no_wall_event_crosses_a_burn_down(room):
    # The animat beside a wall, the plug elsewhere: the burn step must not compare the old wall
    # with the new house's.
    marks = {(3, 1): "A", (5, 1): "P", **{c: "*" for c in FIRE5}}
    r = room(grid(7, 9, marks), burn_after=1)
    _, _, events = r.step(8)
    assert "burnt_down" in events
    assert not {"wall_same_direction", "lost_sight_of_wall"} & events
    _, _, events = r.step(8)  # the next step compares as usual
    assert "wall_same_direction" in events or r.obs["w"] == K.NONE_VISIBLE


def test_a_burn_worlds_breakdown_adds_up_to_its_score():
    from wlcli.world.engine import EVENT_NAMES, HouseBatch, breakdown

    cfg = WorldConfig(burn_after=10, p_ignite=0.05, p_grow=0.5)
    hb = HouseBatch(cfg, batch=4, seed=2)
    hb.reset()
    rng = np.random.default_rng(3)
    totals, reward, steps = np.zeros(len(EVENT_NAMES)), 0.0, 3000
    for _ in range(steps):
        out = hb.step(rng.integers(0, 9, size=4))
        totals += out.events.sum(axis=0)
        reward += float(out.reward.sum())
    b = breakdown(totals, steps * 4, cfg.reward, burns=True)
    assert b["breakdown"]["burnt_down"]["events_per_100"] > 0
    points = sum(t["points_per_100"] for t in b["breakdown"].values())
    assert points == pytest.approx(reward / (steps * 4) * 100.0)
    assert "burnt_down" not in breakdown(totals, steps * 4, cfg.reward)["breakdown"]


def test_burn_downs_happen_under_random_actions_and_cost_the_score():
    from wlcli.world.engine import HouseBatch

    cfg = WorldConfig(burn_after=10, p_ignite=0.05, p_grow=0.5)
    hb = HouseBatch(cfg, batch=16, seed=5)
    hb.reset()
    rng = np.random.default_rng(1)
    burns = 0
    col = list(__import__("wlcli.world.engine", fromlist=["EVENT_NAMES"]).EVENT_NAMES).index("burnt_down")
    for t in range(3000):
        out = hb.step(rng.integers(0, 9, size=16))
        assert (hb.arrays.ws[:, K.WS_STEP] == t + 1).all()  # a burn-down keeps the world's clock
        burns += int(out.events[:, col].sum())
        hit = out.events[:, col] > 0
        # The burnt house starts again: nothing burns, the animat on the plug, the start's dirt.
        assert (hb.arrays.ws[hit, K.WS_FIRE_N] == 0).all()
        assert (hb.arrays.ws[hit, K.WS_ANIMAT] == hb.arrays.ws[hit, K.WS_PLUG]).all()
        dirt = (hb.arrays.cells[hit] & K.DIRT) > 0
        assert (dirt.sum(axis=1) == cfg.initial_dirt).all()
    assert burns > 0
