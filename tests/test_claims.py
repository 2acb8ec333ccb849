"""Claims across independent runs (issue 23): the aggregates and their intervals on synthetic runs
of known distribution, P(X > Y) against its closed form, the verdicts, and `wl runs` itself
(seeds, folders, resume, bad input)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.errors import WlError
from wlcli.experiment import pipeline
from wlcli.experiment import runs as R
from wlcli.experiment.jobs import pending, run_job
from wlcli.results import claims as C
from wlcli.results import stats as S

runner = CliRunner()


def phi(z: float) -> float:
    return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))


@pytest.mark.parametrize("agg, truth", [("mean", 1.0), ("median", 1.0), ("iqm", 1.0)])
def test_the_stratified_intervals_cover_a_normal_centre_at_about_the_stated_rate(agg, truth):
    rng = np.random.default_rng(11)
    trials, covered = 300, 0
    for _ in range(trials):
        x = rng.normal(truth, 2.0, size=20)
        _, lo, hi = S.interval_estimate(x, agg, rng, resamples=2000)
        covered += lo <= truth <= hi
    # the percentile bootstrap runs a little short of 95% at 20 runs; far off either way is a bug
    assert 0.88 <= covered / trials <= 0.99


def test_p_of_improvement_matches_the_closed_form_of_two_normals():
    rng = np.random.default_rng(5)
    x, y = rng.normal(1.0, 1.0, 1500), rng.normal(0.0, 2.0, 1500)
    p, lo, hi = S.probability_of_improvement(x, y, rng, resamples=20)
    truth = phi(1.0 / math.sqrt(1.0 + 4.0))  # P(X - Y > 0), X - Y ~ N(1, 5)
    assert abs(p - truth) < 0.03 and lo <= p <= hi


def test_the_interval_of_p_covers_the_closed_form_at_about_the_stated_rate():
    rng = np.random.default_rng(8)
    truth = phi(0.8 / math.sqrt(2.0))
    trials, covered = 200, 0
    for _ in range(trials):
        x, y = rng.normal(0.8, 1.0, 25), rng.normal(0.0, 1.0, 25)
        _, lo, hi = S.probability_of_improvement(x, y, rng, resamples=1000)
        covered += lo <= truth <= hi
    assert 0.88 <= covered / trials <= 0.99


def test_ties_count_half_and_p_is_symmetric():
    rng = np.random.default_rng(0)
    x = np.array([1.0, 2.0, 2.0, 3.0])
    assert S.probability_of_improvement(x, x, rng, resamples=10)[0] == 0.5
    y = np.array([2.0, 0.0, 5.0])
    pxy, pyx = (S.probability_of_improvement(a, b, rng, resamples=10)[0] for a, b in ((x, y), (y, x)))
    assert pxy + pyx == pytest.approx(1.0)
    # by hand: x > y in (1>0, 2>0, 2>0, 3>0, 3>2) = 5 of 12, ties (2=2 twice) count half
    assert pxy == pytest.approx((5 + 0.5 * 2) / 12)


def test_resamples_are_stratified_by_task():
    rng = np.random.default_rng(1)
    tasks = [np.zeros(5), np.full(5, 10.0)]
    point, lo, hi = S.interval_estimate(tasks, "mean", rng, resamples=500)
    assert point == lo == hi == 5.0  # each resample keeps 5 runs of each task
    sample = S.stratified_resample([np.arange(3.0), 100 + np.arange(7.0)], rng, 50)
    assert sample.shape == (50, 10) and (sample[:, :3] < 3).all() and (sample[:, 3:] >= 100).all()
    # P over tasks is the mean of the per-task P's
    x, y = [np.array([1.0, 2.0]), np.array([0.0])], [np.array([0.0, 3.0]), np.array([1.0])]
    assert S.probability_of_improvement(x, y, rng, resamples=10)[0] == pytest.approx((0.5 + 0.0) / 2)


def test_iqm_cuts_a_quarter_from_each_end():
    assert S.iqm(np.arange(12.0)) == pytest.approx(np.mean(np.arange(3.0, 9.0)))
    assert S.iqm([5.0, -100.0, 5.0, 100.0]) == 5.0
    assert S.iqm([1.0, 2.0, 3.0]) == 2.0  # int(0.75) = 0 cut: the mean


def test_runs_to_decide_scales_the_interval_as_one_over_root_runs():
    assert S.runs_to_decide(0.6, 0.4, 0.8, 10) == 40  # half-width 0.2 against a gap of 0.1
    assert S.runs_to_decide(0.7, 0.45, 0.95, 10) == 16  # ceil(10 * 1.5625)
    assert math.isinf(S.runs_to_decide(0.5, 0.3, 0.7, 10))
    assert S.improvement_verdict(0.51, 0.9) == "holds" and S.improvement_verdict(0.1, 0.49) == "reversed"
    assert S.improvement_verdict(0.4, 0.6) == "undecided"


def fake_runs(values_by_method: dict[str, list[float]], world: str = "default") -> dict:
    """{method: {k: record}} as read_runs returns it, from each run's score."""
    out = {}
    for name, values in values_by_method.items():
        out[name] = {
            k + 1: {"method": name, "summary": {"score_per_100": v, "scores": [v - 1, v + 1]}, "config": {}}
            for k, v in enumerate(values)
        }
    return out


def test_claims_follow_the_runs():
    rng = np.random.default_rng(3)
    n = 10
    runs = {
        "hand-coded": rng.normal(8, 1, n),
        "q": rng.normal(2, 1, n),
        "hierarchical": rng.normal(0, 1, n),
        "w-learning": rng.normal(11, 1, n),
        "w-learning-full": rng.normal(11, 1, n),
        "wq": rng.normal(12, 1, n),
        "negotiated": rng.normal(20, 1, n),
    }
    pairs, claims = C.claims_tidy({"default": fake_runs({k: list(v) for k, v in runs.items()})}, resamples=2000)
    verdict = dict(zip(claims.claim, claims.verdict))
    assert verdict["negotiated > wq"] == "holds"
    assert verdict["hierarchical > hand-coded"] == "reversed"
    assert verdict["hierarchical ~ w-learning"] == "differs"
    assert verdict["every W-method > hand-coded"] == "holds"
    assert verdict["negotiated is best"] == "holds"
    # hierarchical (0) is below q (2): one comparison reversed reverses the general claim
    assert verdict["monolithic q is the worst learner"] == "reversed"
    row = claims.set_index("claim").loc["monolithic q is the worst learner"]
    assert row.weakest == "hierarchical > q" and row.holding == 4 and row.reversed == 1
    # two methods drawn alike: undecided, with a number of runs that would decide it
    same = pairs.set_index("claim").loc["w-learning-full > w-learning"]
    assert same.verdict == "undecided" and (pd_isna(same.runs_to_decide) or same.runs_to_decide > n)


def pd_isna(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def test_too_few_runs_decide_nothing_and_a_missing_method_is_not_run():
    few = fake_runs({"negotiated": [20.0, 21.0, 22.0], "wq": [1.0, 2.0, 3.0], "hand-coded": [8.0, 8.0, 8.0]})
    pairs, claims = C.claims_tidy({"default": few}, resamples=500)
    verdict = dict(zip(claims.claim, claims.verdict))
    assert verdict["negotiated > wq"] == "too few runs"  # separated, but 3 a side is not evidence
    assert verdict["hand-coded > q"] == "not run"
    row = pairs.set_index("claim").loc["negotiated > wq"]
    assert row.runs_to_decide >= C.MIN_RUNS


def test_the_across_runs_table_and_all_worlds():
    a = fake_runs({"hand-coded": [8.0, 9.0, 10.0, 7.0, 6.0], "wq": [10.0, 12.0, 11.0, 13.0, 9.0]})
    b = fake_runs({"hand-coded": [1.0, 2.0, 1.5, 0.5, 2.5], "wq": [3.0, 2.0, 4.0, 5.0, 3.5]})
    table = C.across_runs_tidy({"default": a, "open": b}, resamples=500)
    row = table[(table.world == "default") & (table.method == "wq")].iloc[0]
    assert row.runs == 5 and row["mean"] == 11.0 and row.best_run == 4 and row.best_run_score == 13.0
    assert row.run1_score == 10.0 and row.mean_lo < 11.0 < row.mean_hi
    pairs, claims = C.claims_tidy({"default": a, "open": b}, resamples=500)
    both = pairs[(pairs.world == C.ALL_WORLDS) & (pairs.comparison == "wq > hand-coded")].iloc[0]
    per = pairs[(pairs.world != C.ALL_WORLDS) & (pairs.comparison == "wq > hand-coded")]
    assert both.p_improve == pytest.approx(per.p_improve.mean()) and both.runs_x == 10


def test_over_every_world_a_pair_run_too_few_times_everywhere_is_too_few_runs_not_not_run():
    a = fake_runs({"hand-coded": [8.0, 9.0, 10.0], "wq": [10.0, 12.0, 11.0]})  # 3 runs: fewer than MIN_RUNS
    b = fake_runs({"hand-coded": [1.0, 2.0, 1.5], "wq": [3.0, 2.0, 4.0]})
    pairs, claims = C.claims_tidy({"cell-a": a, "cell-b": b}, resamples=300)
    pooled = claims[claims.world == C.ALL_WORLDS].set_index("claim")
    assert pooled.loc["wq > hand-coded", "verdict"] == "too few runs"  # both ran, in no world 5 times
    assert pooled.loc["wq > hand-coded", "runs_to_decide"] == C.MIN_RUNS
    assert pooled.loc["negotiated > wq", "verdict"] == "not run"  # negotiated ran nowhere
    assert pooled.loc["every W-method > hand-coded", "verdict"] == "not run"  # not every W-method ran
    per = claims[(claims.world == "cell-a") & (claims.claim == "wq > hand-coded")].iloc[0]
    assert per.verdict == "too few runs" and per.p_improve == pytest.approx(8.5 / 9)  # one tie, counted half


def test_runs_jobs_seed_run_k_at_k_in_its_own_folder(tmp_path):
    jobs = R.runs_jobs("default", 2, tmp_path, ["hand-coded", "wq"], first=3)
    assert [(Path(j.folder).relative_to(tmp_path).as_posix(), j.seed) for j in jobs] == [
        ("default/run-03/hand-coded", 3),
        ("default/run-03/evolve-wq", 3),
        ("default/run-04/hand-coded", 4),
        ("default/run-04/evolve-wq", 4),
    ]
    with pytest.raises(WlError, match="allowed is an integer from 1"):
        R.runs_jobs("default", 0, tmp_path)
    with pytest.raises(WlError, match="no such preset"):
        R.runs_jobs("nowhere", 2, tmp_path)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--n", "0"], "--n 0 is out of range"),
        (["--n", "ten"], "--n 'ten' is not a number of runs"),
        (["--world", "atlantis"], "--world 'atlantis': no such preset"),
        (["--methods", "sarsa"], "'sarsa' is not a method"),
        (["--steps", "fly"], "--steps 'fly'"),
    ],
)
def test_bad_input_to_wl_runs_is_one_line_and_exit_2(tmp_path, args, message):
    result = runner.invoke(app, ["runs", "--out", str(tmp_path / "r"), *args])
    assert result.exit_code == 2
    assert message in result.output and len(result.output.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_a_run_killed_mid_search_resumes_to_the_uninterrupted_result(tmp_path):
    from wlcli.experiment import evolve as core

    args = ["runs", "--n", "2", "--methods", "hand-coded,wq", "--scale", "quick", "--steps", "run"]
    whole = runner.invoke(app, [*args, "--out", str(tmp_path / "whole")])
    assert whole.exit_code == 0, whole.output
    jobs = R.runs_jobs("default", 2, tmp_path / "cut", ["hand-coded", "wq"], scale="quick")
    run_job(jobs[0])
    plan = jobs[1].plan()
    state = pipeline.start_search(jobs[1].folder, plan, pipeline.search_config(plan))

    def stop(st, fitness, seconds):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        core.run(Path(jobs[1].folder), state, core.Executor(), stop)
    assert pending(jobs) == jobs[1:]
    status = runner.invoke(app, [*args[:-2], "--steps", "status", "--out", str(tmp_path / "cut")])
    cells = [[c.strip() for c in line.strip("│").split("│")] for line in status.output.splitlines()]
    rows = {c[0]: c[1:] for c in cells if len(c) == 4}  # method: finished, cut short, not begun
    assert rows["hand-coded"] == ["1", "0", "1"] and rows["wq"] == ["0", "1", "1"], status.output
    again = runner.invoke(app, [*args, "--out", str(tmp_path / "cut")])
    assert again.exit_code == 0, again.output
    for run in ("run-01", "run-02"):
        for name in ("hand-coded", "evolve-wq"):
            a, b = (
                json.loads((tmp_path / o / "default" / run / name / "result.json").read_text())
                for o in ("whole", "cut")
            )
            assert a["summary"]["scores"] == b["summary"]["scores"]
    one, two = (R.read_runs(tmp_path / "whole", "default")["wq"][k]["summary"]["scores"] for k in (1, 2))
    assert one != two  # runs 1 and 2 are different learnings on different houses


def test_read_runs_refuses_a_record_of_another_world(tmp_path):
    folder = tmp_path / "default" / "run-01" / "hand-coded"
    folder.mkdir(parents=True)
    rec = {"method": "hand-coded", "summary": {"score_per_100": 1.0}, "config": {"world_name": "open"}}
    (folder / "result.json").write_text(json.dumps(rec))
    with pytest.raises(WlError, match="made in world 'open'"):
        R.read_runs(tmp_path, "default")
    assert R.worlds_in(tmp_path) == ["default"]


def test_the_tables_step_writes_every_table_and_figure(tmp_path):
    out = tmp_path / "runs"
    for world, base in (("default", 8.0), ("open", 1.0)):
        for k in range(1, 6):
            for name, shift in (("hand-coded", 0.0), ("wq", 2.0 + k % 2)):
                folder = out / world / f"run-{k:02d}" / name
                folder.mkdir(parents=True)
                summary = {"score_per_100": base + shift + 0.1 * k, "scores": [base, base + 1]}
                rec = {"method": name, "summary": summary, "config": {"world_name": world}}
                (folder / "result.json").write_text(json.dumps(rec))
    tables, figures = tmp_path / "t", tmp_path / "f"
    result = runner.invoke(
        app, ["runs", "--out", str(out), "--steps", "tables", "--tables", str(tables), "--figures", str(figures)]
    )
    assert result.exit_code == 0, result.output
    claims = (tables / "claims.csv").read_text()
    assert "default,wq > hand-coded" in claims and "all,wq > hand-coded" in claims
    assert "## open" in (tables / "across_runs.md").read_text()
    for name in ("runs_intervals.png", "runs_profiles.png", "runs_improvement.png"):
        assert (figures / name).stat().st_size > 1000


def _write(out: Path, world: str, k: int, name: str, score: float, **config) -> Path:
    folder = out / R.world_label(world) / f"run-{k:02d}" / name
    folder.mkdir(parents=True, exist_ok=True)
    method = name.removeprefix("evolve-")
    rec = {"method": method, "summary": {"score_per_100": score, "scores": [score, score]}}
    rec["config"] = {"world_name": world, "seed": k, **config}
    (folder / "result.json").write_text(json.dumps(rec))
    return folder


@pytest.mark.parametrize(
    "name, score, config, message",
    [
        ("hand-coded", 1.0, {"seed": 2}, "made at seed 2, but run 1 is seeded 1"),
        ("hand-coded", float("nan"), {}, "its score is nan"),
        ("q", 1.0, {"scale": "quick"}, "made at --scale quick"),
    ],
)
def test_a_finished_folder_that_is_not_the_jobs_own_stops_the_runs(tmp_path, name, score, config, message):
    _write(tmp_path, "default", 1, name, score, **config)
    with pytest.raises(WlError, match=message):
        R.runs_jobs("default", 1, tmp_path, ["hand-coded", "q"])


def test_a_world_file_named_like_a_preset_cannot_share_its_folder(tmp_path):
    _write(tmp_path, "default", 1, "hand-coded", 1.0)
    own = tmp_path / "x" / "default.toml"
    own.parent.mkdir()
    own.write_text((Path(__file__).parent.parent / "recipes" / "worlds" / "open.toml").read_text())
    with pytest.raises(WlError, match="give this world its own --out"):
        R.runs_jobs(str(own), 1, tmp_path, ["hand-coded"])
    _write(tmp_path, str(own), 2, "hand-coded", 1.0)  # a foreign record slipped in by hand
    with pytest.raises(WlError, match="made in world"):
        R.read_runs(tmp_path, "default")
    folder = _write(tmp_path, "open", 1, "wq", 1.0)
    folder.rename(folder.parent / "evolve-q")
    with pytest.raises(WlError, match="a record of 'wq' in folder 'evolve-q'"):
        R.read_runs(tmp_path, "open")


def test_a_general_claim_is_reversed_by_one_reversed_comparison_whatever_else():
    runs = fake_runs(
        {
            "hand-coded": [8.0, 8.1, 8.2, 8.3, 8.4],
            "w-learning": [1.0, 1.1, 1.2, 1.3, 1.4],  # 5 runs, all below: reversed
            "wq": [9.0, 9.5, 10.0],  # 3 runs: too few
        }
    )
    _, claims = C.claims_tidy({"default": runs}, resamples=300)
    verdict = dict(zip(claims.claim, claims.verdict))
    assert verdict["every W-method > hand-coded"] == "reversed"  # w-learning-full not run, wq too few
    assert C._general_verdict(["holds", "too few runs"]) == "too few runs"
    assert C._general_verdict(["holds", "not run", "holds"]) == "not run"
    assert C._general_verdict(["holds", "undecided"]) == "undecided"


def test_all_worlds_use_the_worlds_that_ran_both_and_nothing_crashes_without_comparisons():
    five = [1.0, 2.0, 3.0, 4.0, 5.0]
    a = fake_runs({"hand-coded": five, "wq": [x + 10 for x in five]})
    b = fake_runs({"hand-coded": five})  # wq never ran here
    pairs, _ = C.claims_tidy({"default": a, "open": b}, resamples=300)
    row = pairs[(pairs.world == C.ALL_WORLDS) & (pairs.comparison == "wq > hand-coded")].iloc[0]
    assert row.worlds == 1 and row.verdict == "holds" and row.p_improve == 1.0
    lone = fake_runs({"hand-coded": five, "random": five})  # no claim compares these two
    pairs, claims = C.claims_tidy({"default": lone}, resamples=100)
    assert set(pairs.verdict) == {"not run"} and set(claims.verdict) == {"not run"}


def test_p_at_one_half_by_rounding_needs_no_finite_number_of_runs():
    p = float(np.mean([1.0, 0.39, 0.11]))  # 0.5000000000000001
    assert p != 0.5 and math.isinf(S.runs_to_decide(p, 0.2, 0.8, 10))
    assert math.isinf(S.runs_to_decide(0.5001, 0.1, 0.9, 10))  # past a million runs
    # the reach toward 1/2, not the half-width: a lopsided interval near 1
    assert S.runs_to_decide(0.9, 0.45, 0.95, 10) == 13  # ceil(10 * (0.45 / 0.4) ** 2) = 13


def test_similar_methods_are_not_separated_and_the_bootstrap_iqm_is_the_iqm():
    runs = fake_runs({"hierarchical": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "w-learning": [1.5, 2.5, 3.5, 4.5, 5.5, 6.5]})
    pairs, _ = C.claims_tidy({"default": runs}, resamples=500)
    row = pairs.set_index("claim").loc["hierarchical ~ w-learning"]
    assert row.verdict == "not separated" and row.runs_to_decide > 6
    sample = np.random.default_rng(0).normal(size=(50, 12))
    assert np.allclose(S._batched("iqm", sample), [S.iqm(r) for r in sample])


def test_the_claims_map_has_every_world_and_ran_ordering_and_draws_them(tmp_path):
    import pandas as pd

    from wlcli.results.figures import claims_grid, claims_map

    rows = []
    for world in ("cell-b", "cell-a", C.ALL_WORLDS):
        rows += [
            {"world": world, "claim": "negotiated > wq", "comparisons": 1,
             "p_improve": 0.9 if world == "cell-a" else 0.2, "verdict": "too few runs"},
            {"world": world, "claim": "wq > w-learning-full", "comparisons": 1, "p_improve": None,
             "verdict": "not run"},
            {"world": world, "claim": "hand-coded > q", "comparisons": 1, "p_improve": 1.0,
             "verdict": "not run" if world == "cell-b" else "holds"},
            {"world": world, "claim": "every W-method > hand-coded", "comparisons": 4, "p_improve": 1.0,
             "verdict": "holds"},
        ]  # fmt: skip
    grid, verdict = claims_grid(pd.DataFrame(rows))
    assert list(grid.index) == ["cell-b", "cell-a"]  # in the table's order, the pooled world left out
    assert list(grid.columns) == ["negotiated > wq", "hand-coded > q"]  # run somewhere, single orderings
    assert grid.loc["cell-a", "negotiated > wq"] == 0.9 and verdict.loc["cell-b", "hand-coded > q"] == "not run"
    assert claims_map(pd.DataFrame(rows), tmp_path / "m.png").stat().st_size > 0
    nothing = pd.DataFrame(rows[1:2])
    assert claims_map(nothing, tmp_path / "none.png") is None and not (tmp_path / "none.png").exists()
