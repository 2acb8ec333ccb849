"""The ecosystem probe (issue 24, experiment 4; docs/further.md): agents arriving and leaving while the
animat runs, nothing re-learnt."""

from __future__ import annotations

import numpy as np
import pytest

from wlcli.agents.collection import N_AGENTS, N_STATES, Q_OFFSET, Q_SIZE, init_tables
from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.experiment import ecosystem as E
from wlcli.families import loops
from wlcli.learning import MAX_ROUNDS, child, root, run_kernel
from wlcli.selection.registry import NEGOTIATED, WQ
from wlcli.world.engine import N_EVENTS, HouseBatch

pytestmark = pytest.mark.study  # `make test-studies`: minutes of compiling for one experiment

WORLD = WorldConfig()


def tables(seed: int = 0) -> np.ndarray:
    """A random collection (as learning starts from): every agent has views on every state."""
    q, _ = init_tables(np.ones((1, N_AGENTS)), [np.random.default_rng(seed)], 1.0, 0.0)
    return q


def run(method, q, houses=4, steps=600, arrive=200, leave=400, newcomer=7, seed=3):
    seeds = [child(root(seed), 50, h) for h in range(houses)]
    batch = HouseBatch(WORLD, seeds=seeds, threads=1)
    rng = np.array([child(h, 0).generate_state(1, np.uint64)[0] for h in seeds], dtype=np.uint64)
    B = houses
    windows = np.zeros((B, steps))  # a window of one step: the reward of every step
    stats = np.zeros((B, E.N_STATS))
    cf_rng = np.array([child(h, 1).generate_state(1, np.uint64)[0] for h in seeds], dtype=np.uint64)
    args = (method, steps, arrive, leave, newcomer, 1, batch.worlds, q, rng, cf_rng, np.zeros((B, N_AGENTS), np.int64),
            np.zeros((B, N_AGENTS), np.bool_), windows, stats)  # fmt: skip
    run_kernel(E.ecosystem_range, batch, args)
    return windows, stats, seeds, rng


@pytest.mark.parametrize("method", [WQ, NEGOTIATED])
def test_every_agent_present_is_the_method_itself(method):
    # The newcomer there throughout: the same steps as the method's own exploiting loop.
    q = tables()
    windows, _, seeds, _ = run(method, q, arrive=0, leave=600)
    batch = HouseBatch(WORLD, seeds=seeds, threads=1)
    B = len(seeds)
    rng = np.array([child(h, 0).generate_state(1, np.uint64)[0] for h in seeds], dtype=np.uint64)
    scores = loops.Scores(np.zeros(B), np.zeros((B, N_AGENTS), np.int64), np.zeros(B, np.int64),
                          np.zeros((B, MAX_ROUNDS), np.int64), np.zeros(B, np.int64), np.zeros((B, 0), np.int64),
                          np.zeros((B, 0), np.int64), np.zeros((B, N_EVENTS), np.int64))  # fmt: skip
    args = (method, np.full(B, 600), batch.worlds, None, q, np.zeros((1, 160)), np.zeros(B, np.int64), rng,
            np.zeros((B, N_AGENTS), np.int64), scores)  # fmt: skip
    run_kernel(loops.exploit_range, batch, args)
    assert np.allclose(windows.sum(axis=1), scores.totals)


def newcomer_rules(q, newcomer):
    """A collection in which `newcomer` would win every state by a wide margin (W=Q and negotiated)."""
    q = q.copy()
    lo, n = Q_OFFSET[newcomer], N_STATES[newcomer] * 9
    q[0, lo : lo + n] = 0.0
    q[0, lo : lo + n : 9] = 100.0  # action 0 (north) worth 100 in every state, every other 0
    return q


@pytest.mark.parametrize("method", [WQ, NEGOTIATED])
def test_an_agent_bids_only_while_present(method):
    # A newcomer that wins every state it bids in: the steps it decides are exactly its stay.
    q = newcomer_rules(tables(), 7)
    _, stats, _, _ = run(method, q, arrive=200, leave=400)
    assert (stats[:, 4] == 200).all()  # present 200 steps in each house, from 200 to 399
    assert (stats[:, 5] == 200).all()  # and won each of them
    # The steps outside its stay are the residents' alone: the same as never letting it in.
    w_sched, *_ = run(method, q, arrive=200, leave=400)
    w_never, *_ = run(method, q, arrive=600, leave=600)
    assert np.array_equal(w_sched[:, :200], w_never[:, :200])
    assert not np.array_equal(w_sched[:, 200:400], w_never[:, 200:400])


def test_arrivals_and_departures_write_no_table():
    q = tables(1)
    before = q.copy()
    for method in (WQ, NEGOTIATED):
        run(method, q)
        assert np.array_equal(q, before)
    rec = E.run_ecosystem("negotiated", q[0], WORLD, 1, newcomer=3, houses=3, steps=300)
    assert np.array_equal(q, before) and rec["before_difference"] == 0.0


def test_wq_residents_bids_do_not_move_with_a_newcomer():
    # W=Q's W_i(x) = Q_i(x, a_i), whoever else bids: in every contested state the same.
    rec = E.run_ecosystem("wq", tables(2)[0], WORLD, 1, newcomer=7, houses=4, steps=600)
    assert rec["contested_share"] > 0.1
    assert rec["residents_bid_with"] == rec["residents_bid_without"]
    assert rec["bid_rose_share"] == 0.0 and rec["bid_fell_share"] == 0.0


def test_negotiated_residents_bid_against_the_newcomers_action():
    # Every resident loses 1 if the animat goes north (action 0), the newcomer's only wish, and 0.1 for
    # any other action it does not want. So when the newcomer leads, the residents' best bid is their
    # loss against north, 1 - 0; without it, a resident leads with W = 0.1 or less.
    q = np.zeros((1, Q_SIZE))
    for i in range(N_AGENTS):
        lo, n = Q_OFFSET[i], N_STATES[i] * 9
        block = np.full((N_STATES[i], 9), 0.9)
        block[:, 0] = 0.0  # north: the residents' loss
        block[:, 1 + i % 8] = 1.0  # its own wish, one of 1..8
        q[0, lo : lo + n] = block.ravel()
    n = 7
    lo, size = Q_OFFSET[n], N_STATES[n] * 9
    block = np.zeros((N_STATES[n], 9))
    block[:, 0] = 50.0
    q[0, lo : lo + size] = block.ravel()
    rec = E.run_ecosystem("negotiated", q[0], WORLD, 1, newcomer=n, houses=3, steps=300)
    assert rec["newcomer_wins_contested"] == 1.0 and rec["contested_share"] == 1.0
    assert rec["residents_bid_with"] == pytest.approx(1.0)
    assert rec["residents_bid_without"] == pytest.approx(0.1)
    assert rec["bid_rose_share"] == 1.0


def test_a_newcomer_that_never_wins_moves_no_compared_bid():
    # A newcomer whose Q is 0 everywhere loses every competition it enters (its W is never above the
    # leader's), so where the same resident leads first with and without it, the competition runs
    # exactly as without it: every compared bid is unchanged. (Where it is drawn to lead first, the
    # residents start elsewhere; those steps are counted apart and not compared.)
    q = tables(4)
    lo, n = Q_OFFSET[2], N_STATES[2] * 9
    q[0, lo : lo + n] = 0.0
    rec = E.run_ecosystem("negotiated", q[0], WORLD, 1, newcomer=2, houses=4, steps=600)
    assert rec["contested_share"] > 0.5 and 0.05 < rec["newcomer_led_first"] < 0.25
    assert rec["bid_rose_share"] == 0.0 and rec["bid_fell_share"] == 0.0
    assert rec["residents_bid_with"] == rec["residents_bid_without"]


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"method": "w-learning"}, "runs wq or negotiated"),
        ({"newcomer": 8}, "newcomer 8"),
        ({"arrive": 0}, "0 < arrive < leave < steps"),
        ({"arrive": 200, "leave": 100}, "0 < arrive < leave < steps"),
        ({"houses": 0}, "at least"),
        ({"arrive": 101, "window": 50}, "multiples of the window"),
    ],
)
def test_bad_schedules_are_one_clear_error(kw, message):
    args = {"method": "wq", "newcomer": 7, **kw}
    with pytest.raises(WlError, match=message):
        E.run_ecosystem(
            args.pop("method"),
            tables()[0],
            WORLD,
            1,
            houses=args.pop("houses", 2),
            steps=300,
            window=args.pop("window", 1),
            **args,
        )


def test_the_command_writes_its_record_and_refuses_bad_input(tmp_path):
    import json

    from typer.testing import CliRunner

    from wlcli.cli.app import app

    runner = CliRunner()
    base = ["probe", "ecosystem", "--scale", "quick", "--seed", "2", "--houses", "2", "--steps", "300"]
    r = runner.invoke(app, [*base, "--method", "negotiated", "--newcomer", "f", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    rec = json.loads((tmp_path / "ecosystem-negotiated.json").read_text())
    assert [n["newcomer"] for n in rec["newcomers"]] == ["A_f"] and rec["seed"] == 2
    assert (rec["newcomers"][0]["arrive"], rec["newcomers"][0]["leave"]) == (100, 200)
    for bad, message in (
        (["--method", "w-learning"], "runs wq or negotiated"),
        (["--method", "wq", "--newcomer", "z"], "allowed are d, p"),
    ):
        r = runner.invoke(app, [*base, *bad, "--out", str(tmp_path / "bad")])
        assert r.exit_code == 2 and message in r.output and "Traceback" not in r.output
        assert not (tmp_path / "bad").exists()


def test_run_strips_draws_every_group_and_skips_empty_labels(tmp_path):
    from wlcli.results.figures import run_strips

    groups = {"default": {"wq": np.array([1.0, 2.0, 3.0]), "negotiated": np.array([2.0, 2.5])},
              "burn-down": {"wq": np.array([-4.0, 0.0])}}  # fmt: skip
    path = run_strips([("score", groups, "points")], tmp_path / "f.png", "title")
    assert path.is_file() and path.stat().st_size > 1000 and not list(tmp_path.glob(".f.*"))
