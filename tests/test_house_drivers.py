"""The house robot through both drivers (issue 36): its compiled engine (`wlcli.families.tabular` over the loops
of `wlcli.families.loops`) and the problem interface's Python driver (`wlcli.problems.core`) over the house's
Gymnasium env (`wlcli.experiment.house_problem`), given the engine's random streams (`engine_learning`,
`engine_episodes`), learn the same tables to the bit and score the same episodes, for every tabular method
the two share. Both call the same kernels (the layout's states and signals, `arbiters.decide`, `learn_step`);
what this holds to is everything around them: the agents' subspaces and rewards read through the interface,
the phases, the new house every `house_steps`, the draws' order."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wlcli.agents.layout import flat
from wlcli.config import WorldConfig
from wlcli.experiment.house_problem import EngineDraws, EngineHouses, engine_episodes, engine_learning, house_problem
from wlcli.families import tabular
from wlcli.learning import LearnConfig, Protocol
from wlcli.problems import learn
from wlcli.problems.core import ProblemError, play
from wlcli.selection.registry import get_method
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch

# The house's tabular and fixed methods that a problem runs too, as each names them (the plain program is
# `program` on a problem); hand-coded-plus is the house's alone.
SHARED = {
    "random": "random",
    "hand-coded": "program",
    "agent-hierarchy": "agent-hierarchy",
    "wq": "wq",
    "w-learning": "w-learning",
    "negotiated": "negotiated",
    "collective-happiness": "collective-happiness",
    "collective-unhappiness": "collective-unhappiness",
}
# 2,500 + 1,500 steps of learning, a new house every 1,000 (three new houses), then three houses scored.
LEARNING = LearnConfig(q_steps=2500, w_steps=1500, house_steps=1000, alpha=0.2, beta=0.3, gamma=0.8)
SCORING = Protocol(steps=2000, houses=3, repeats=1)
STRENGTHS = np.random.default_rng(36).uniform(0.2, 1.0, 8)


def _problem():
    return house_problem(strengths=STRENGTHS, learning=LEARNING)


def test_the_env_on_the_engines_houses_steps_the_engines_world():
    """The env on the engine's houses steps the world the engine steps, across new houses."""
    seq = np.random.SeedSequence(5)
    p, _given = engine_learning(_problem(), seq, house_steps=50)
    env = p.make_env()
    obs, _ = env.reset(seed=0)
    batch = HouseBatch(WorldConfig(), seeds=[np.random.SeedSequence(5, spawn_key=(0,))])
    assert np.array_equal(obs, batch.obs[0])
    draws = EngineDraws(np.random.SeedSequence(9))
    for t in range(1, 200):  # past three new houses
        a = draws.integers(9)
        obs, _r, _term, trunc, _info = env.step(a)
        batch.step([a])
        assert np.array_equal(obs, batch.obs[0]), t
        if trunc:
            assert t % 50 == 0
            obs, _ = env.reset()
            K.reset_world(0, *batch.kernel_args, batch.obs)
            assert np.array_equal(obs, batch.obs[0])


@pytest.mark.parametrize("house_name", list(SHARED))
def test_both_drivers_learn_the_same_tables_and_score_the_same_episodes(house_name):
    method, name = get_method(house_name), SHARED[house_name]
    seq, world = np.random.SeedSequence(7), WorldConfig()
    engine = tabular.learn(method, STRENGTHS[None], world, LEARNING, [seq])
    p, given = engine_learning(_problem(), seq, house_steps=LEARNING.house_steps)
    ours = learn(p, name, driver="python", given=given)
    if method.uses_q:
        assert np.array_equal(flat(ours.q), engine.q)  # every agent's table, bit for bit
        assert not np.array_equal(engine.q, tabular.learn(method, STRENGTHS[None], world, replace_q0(), [seq]).q)
        if method.uses_w:
            assert np.array_equal(flat(ours.w), engine.w)
        assert ours.updates == int(engine.counts[0, 1] + engine.counts[0, 3])
    scored = tabular.evaluate(method, engine, world, SCORING, np.random.SeedSequence(8))
    pe, houses = engine_episodes(p, np.random.SeedSequence(8), SCORING.houses, steps=SCORING.steps)
    returns, wins, rounds = [], np.zeros(8), 0
    for n, pair in houses:
        r, w, steps, made = play(pe, ours, 0, episodes=1, max_steps=n, driver="python", given=pair)
        assert steps == n
        returns += r
        wins += w
        rounds += made
    assert np.array(returns).sum() / SCORING.steps * 100.0 == scored.scores[0, 0]
    assert np.array_equal(wins, scored.wins[0])  # the plain program's too: it names the goal each move serves
    if name == "program":
        assert 0 < wins.sum() < SCORING.steps  # its moves when nothing is sensed serve no agent
    assert rounds == int((scored.comp_hist[0] * np.arange(scored.comp_hist.shape[1])).sum())
    if house_name == "negotiated":
        assert rounds > 0


def replace_q0():
    """The same learning with a shorter Q phase: its tables differ (the comparison above can fail)."""
    return dataclasses.replace(LEARNING, q_steps=LEARNING.q_steps - 1)


def test_given_streams_are_the_python_drivers():
    from wlcli.problems.ant import ANT
    from wlcli.problems.core import streams

    p = dataclasses.replace(ANT, q_steps=50, w_steps=50)
    with pytest.raises(ProblemError, match="allowed with them is driver 'python'"):
        learn(p, "wq", driver="compiled", given=streams(1))
    # driver auto takes the Python driver with them: the same tables as from the seed they come from
    a, b = learn(p, "wq", given=streams(3)), learn(p, "wq", seed=3, driver="python")
    assert np.array_equal(flat(a.q), flat(b.q))
    with pytest.raises(ProblemError, match="2 episode seeds for 3 episodes"):
        play(p, a, 0, episodes=3, max_steps=5, given=([1, 2], np.random.default_rng(0)))
    env = EngineHouses.__new__(EngineHouses)
    env.seeds, env.started = [np.random.SeedSequence(1)], False
    with pytest.raises(ProblemError, match="world index 0-0"):
        env.reset(seed=3)


def test_the_bench_times_both_drivers_on_the_same_learning():
    from wlcli.experiment.house_problem import bench_engine

    out = bench_engine(house_problem(), steps=300, repeats=1, factor=2)
    assert out["same_tables"] and out["engine_steps"] == 600
    assert out["python_steps_per_s"] > 0 and out["engine_steps_per_s"] > 0
