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

    plan = resolve(None, recipe="q", seed=2, scale="quick", steps=600, houses=3, repeats=2)
    out = capacity_probe(plan, samples=2_000, sweeps=2)
    assert out["samples"] == 2_000 and 0.0 <= out["greedy_agreement"] <= 1.0
    assert out["fit_rmse"] > 0 and out["value_sd"] > 0
    for name in ("table", "nets"):
        lo, hi = out[name]["ci95"]
        assert lo <= out[name]["score"] <= hi
    assert out == capacity_probe(plan, samples=2_000, sweeps=2)  # same seed, same record


def test_the_imitations_fixed_switch_is_the_compiled_one_on_every_state():
    from wlcli.experiment.probes import fixed_switch

    rng = np.random.default_rng(4)
    obs = np.stack([rng.integers(0, n, 4000) for n in K.STATE_NVEC], axis=1)
    compiled = np.array([_winner(obs[i : i + 1]) for i in range(len(obs))])
    assert (fixed_switch(obs) == compiled).all()
    assert set(compiled) == {0, 1, 5, 6, 7}  # every branch met


def test_the_switch_probe_runs_small_and_its_imitation_copies_the_fixed_switch():
    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import switch_probe

    plan = resolve(None, recipe="hierarchical", seed=2, scale="quick")
    out = switch_probe(plan, samples=2000, sweeps=20)
    names = [r["switch"] for r in out["rows"]]
    assert names == [
        "learnt from scratch",
        "the fixed switch",
        "imitating the fixed switch",
        "imitation, then Q-learning",
    ]
    # the nets learnt the order: well above always naming the commonest agent
    assert out["agreement"] > out["majority"] + 0.1 and out["agreement"] > 0.75
    assert all(r["ci95"][0] <= r["score"] <= r["ci95"][1] for r in out["rows"])
    with pytest.raises(Exception, match="switch probe is hierarchical's"):
        switch_probe(resolve(None, recipe="q", seed=2, scale="quick"), samples=200)


def test_learning_from_start_nets_goes_on_from_them():
    from dataclasses import replace

    from wlcli.errors import WlError
    from wlcli.experiment.plan import resolve
    from wlcli.families.fullspace.methods import NET_PREFIX, learn_full
    from wlcli.families.fullspace.nets import NetStack
    from wlcli.learning import child, root

    plan = resolve(None, recipe="hierarchical", seed=3, scale="quick")
    L = replace(plan.learn, trials=1)
    seeds = [child(root(3), 0, 0)]
    start = NetStack.create(1, 5, L.hidden, init=0.05, rngs=[np.random.default_rng(9)], activation=L.activation)
    before = {k: v.copy() for k, v in start.arrays(NET_PREFIX).items() if k != f"{NET_PREFIX}layout"}
    frozen = learn_full(plan.method, plan.weights[None], plan.world, replace(L, net_lr=1e-12), seeds, start_nets=start)
    for k, v in before.items():  # a step of 1e-12 leaves float32 weights where they started
        assert np.allclose(frozen.extra[k], v, atol=1e-6), k
    with pytest.raises(WlError, match="start_nets' shape"):
        wrong = NetStack.create(1, 9, L.hidden, init=0.05, rngs=[np.random.default_rng(9)], activation=L.activation)
        learn_full(plan.method, plan.weights[None], plan.world, L, seeds, start_nets=wrong)


def test_an_action_serves_the_agents_whose_best_it_is_near_but_not_the_winner():
    from wlcli.experiment.probes import served

    rows = np.zeros((8, 9))
    rows[0] = np.arange(9.0)  # A_d: action 8 best; within 10% of its range 8 means at least 7.2
    rows[0, 7] = 7.5
    rows[1] = -np.arange(9.0)  # A_p: action 0 best
    rows[2, 3] = 1e-3  # A_c: a tiny stake
    rows[3] = np.arange(9.0)  # A_w: the winner, never counted
    got = served(rows, 8, winner=3)
    assert got.tolist() == [True, False, False, False, False, False, False, False]
    assert served(rows, 7, winner=3)[0] and not served(rows, 6, winner=3)[0]
    assert served(rows, 3, winner=-1)[2]  # any stake counts without a yardstick
    widest = np.full(8, 8.0)
    assert not served(rows, 3, winner=-1, widest=widest)[2]  # 1e-3 of a widest 8 is no stake
    assert served(rows, 0, winner=-1, widest=widest)[1]


def test_the_opportunism_probe_runs_small():
    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import opportunism_probe

    out = opportunism_probe(resolve("wq", seed=2, scale="quick"), houses=2, steps=50)
    assert 0.0 <= out["opportune_share"] <= 1.0 and out["goal_switches_per_100"] is not None
    assert max(out["served_share"].values()) <= out["opportune_share"] + 1e-12
    assert (
        opportunism_probe(resolve("random", seed=2, scale="quick"), houses=1, steps=20)["goal_switches_per_100"] is None
    )


def test_the_q_phase_probe_changes_one_setting_and_its_recipe_row_is_a_separate_evaluation():
    import pandas as pd

    from wlcli.errors import WlError
    from wlcli.experiment.pipeline import score_plan
    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import Q_PHASE_VARIANTS, q_phase_probe, q_phase_summary

    sets = ["evaluate.steps=600", "evaluate.houses=3", "evaluate.repeats=2", "learn.q_steps=4000"]
    record = q_phase_probe(["agent-hierarchy", "wq"], [2, 3], "quick", sets)
    both = pd.DataFrame(record["scores"])
    s = both[both.seed == 2].set_index(["method", "variant"])
    assert len(s) == 2 * len(Q_PHASE_VARIANTS) and len(both) == 2 * len(s)
    for method in ("agent-hierarchy", "wq"):
        base = resolve(method, seed=2, scale="quick", sets=sets)
        recipe = s.loc[(method, "the recipe's")]
        # the recipe's row is `wl evaluate`'s score of the same plan
        assert recipe.score == pytest.approx(score_plan(base)["score_per_100"], abs=1e-12)
        assert (recipe.q_steps, recipe.alpha, recipe.q_init) == (4000, base.learn.alpha, base.learn.q_init)
        # each variant changes the one setting it names, from the recipe's
        assert s.loc[(method, "a quarter as long"), ["q_steps", "alpha"]].tolist() == [1000, base.learn.alpha]
        assert s.loc[(method, "5 x as long"), "q_steps"] == 20000
        assert s.loc[(method, "rate / 4"), "alpha"] == pytest.approx(base.learn.alpha / 4)
        assert s.loc[(method, "rate x 4"), ["q_steps", "alpha"]].tolist() == [4000, min(1.0, 4 * base.learn.alpha)]
        assert s.loc[(method, "no starting noise"), ["q_steps", "q_init"]].tolist() == [4000, 0.0]
    # a different Q phase learns different tables: not every variant scores alike
    assert s.score.nunique() > 2
    agents = pd.DataFrame(record["agents"])
    assert len(agents) == 2 * 2 * len(Q_PHASE_VARIANTS) * 7  # 5 agents, 7 cases
    rows = q_phase_summary(record)
    by = both.set_index(["method", "variant", "seed"]).score
    for r in rows:
        # paired by seed: each seed's variant minus that seed's recipe row
        diffs = [by[(r["method"], r["variant"], k)] - by[(r["method"], "the recipe's", k)] for k in (2, 3)]
        assert r["diff"] == pytest.approx(np.mean(diffs)) and r["seeds"] == 2
        assert min(diffs) - 1e-12 <= r["diff_low"] <= r["diff"] <= r["diff_high"] <= max(diffs) + 1e-12
        assert r["higher"] == sum(d > 0 for d in diffs)
        assert r["fire_wall_states"] == 16
    assert [r["variant"] for r in rows[: len(Q_PHASE_VARIANTS)]] == [v for v, _ in Q_PHASE_VARIANTS]
    with pytest.raises(WlError, match="no agents' tables"):  # refused before wq learns anything
        q_phase_probe(["wq", "hand-coded"], [2], "quick", sets)
    for methods, seeds in ((["wq", "wq"], [2]), (["wq"], [2, 2]), ([], [2])):
        with pytest.raises(WlError, match="none twice"):
            q_phase_probe(methods, seeds, "quick", sets)


def test_wl_probe_q_phase_writes_its_tables_and_refuses_unknown_methods(tmp_path):
    import pandas as pd
    from typer.testing import CliRunner

    from wlcli.cli import app

    runner = CliRunner()
    base = ["probe", "q-phase", "--scale", "quick", "--seeds", "3", "--set", "evaluate.steps=300"]
    base += ["--set", "evaluate.houses=2", "--set", "evaluate.repeats=2", "--set", "learn.q_steps=2000"]
    result = runner.invoke(app, [*base, "--methods", "wq", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    scores = pd.read_csv(tmp_path / "q_phase_scores.csv")
    assert set(scores.method) == {"wq"} and set(scores.seed) == {3} and len(scores) == 6
    md = (tmp_path / "q_phase.md").read_text()
    assert md.count("\n| wq |") == 6 and "2 repetitions of 300 steps over 2 houses" in md
    cases = (("nope", "'nope' is not a method"), ("hand-coded", "no agents' tables"), ("wq,wq", "given twice"))
    for bad, says in cases:
        out = runner.invoke(app, [*base, "--methods", bad])
        assert out.exit_code == 2 and says in out.output and "Traceback" not in out.output
