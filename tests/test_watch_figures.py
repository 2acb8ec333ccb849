"""`wl watch`, the stepper behind it, and the figures `wl compare` draws."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from test_compare import fixture
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.config import WorldConfig
from wlcli.experiment.collection import SCALES, Protocol, evaluate, learn
from wlcli.experiment.stepper import Stepper
from wlcli.results import compare as core
from wlcli.results.figures import write_figures
from wlcli.selection.registry import get_method

runner = CliRunner()
QUICK_LEARN = replace(SCALES["quick"][0], trials=2, trial_steps=100, sweeps=2)


@pytest.mark.parametrize("name", ["hand-coded", "negotiated", "q"])
def test_what_is_watched_is_what_is_scored(name):
    """The stepper plays house 0 of repetition 0 with the same draws as the protocol's world 0."""
    m, world = get_method(name), WorldConfig()
    learnt = learn(m, np.full(8, 0.5), world, QUICK_LEARN, seed=2)
    score = evaluate(m, learnt, world, Protocol(steps=300, houses=1, repeats=1), seed=9).scores[0, 0]
    stepper = Stepper(m, learnt, world, seed=9)
    transitions = [stepper.step() for _ in range(300)]
    assert sum(t.reward for t in transitions) / 3.0 == pytest.approx(score)
    assert [t.step for t in transitions[:3]] == [0, 1, 2]
    assert all(np.array_equal(a.next_state, b.state) for a, b in zip(transitions, transitions[1:]))
    if name == "negotiated":
        assert all(1 <= t.rounds <= 9 for t in transitions) and all(t.winner for t in transitions)


def test_watch_runs_and_shows_the_status_line():
    result = runner.invoke(app, ["watch", "-m", "hand-coded", "--fps", "0", "--steps", "5", "--seed", "3"])
    assert result.exit_code == 0, result.output
    assert "4 (" in result.output and ") -> (" in result.output  # the Figure-1 line of step 4
    assert "hand-coded: 5 steps" in result.output


@pytest.mark.parametrize("args", [["--fps", "-1"], ["--steps", "0"], ["-m", "nonsense"]])
def test_watch_bad_input_exits_2(args):
    result = runner.invoke(app, ["watch", *(["-m", "wq"] if "-m" not in args else []), *args])
    assert result.exit_code == 2 and "Traceback" not in result.output


def test_figures_from_records_and_skips_named(tmp_path):
    loaded = core.load_records(fixture(tmp_path))
    written, notes = write_figures(loaded, tmp_path / "figs")
    names = {p.name for p in written}
    # no best/ collection in the fixture: Figure 1 falls back to the hand-coded program, Figure 3 is skipped
    assert names == {"figure1_house.png", "scores.png"}
    assert any("figure3" in n for n in notes) and any("search_curves" in n for n in notes)
    for p in written:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
    assert not list((tmp_path / "figs").glob(".*"))  # no temporary file left behind


def test_compare_cli_draws_figures_unless_told_not(tmp_path, monkeypatch):
    runs = fixture(tmp_path)
    monkeypatch.chdir(tmp_path)  # so the default results/figures would land here
    result = runner.invoke(app, ["compare", "--runs", str(runs), "--out", str(tmp_path / "t"), "--no-figures"])
    assert result.exit_code == 0 and (tmp_path / "t" / "house_robot.md").is_file()
    assert not (tmp_path / "results").exists()
    assert runner.invoke(app, ["compare", "--runs", str(runs), "--out", str(tmp_path / "t")]).exit_code == 0
    assert (tmp_path / "t" / "figures" / "scores.png").is_file()  # the default beside a side run's tables
    assert not (tmp_path / "results").exists()
    figs = tmp_path / "f"
    result = runner.invoke(app, ["compare", "--runs", str(runs), "--out", str(tmp_path / "t"), "--figures", str(figs)])
    assert result.exit_code == 0, result.output
    assert (figs / "scores.png").is_file() and "figure3_competition.png: skipped" in result.output


def test_compare_rerun_runs_only_what_is_missing(tmp_path, monkeypatch):
    """--rerun searches the missing searched methods, scores the other missing ones, touches no record."""
    runs = fixture(tmp_path)
    have = set(core.load_records(runs).records)
    calls = []
    import wlcli.experiment.jobs as jobs

    monkeypatch.setattr(
        jobs, "run_job", lambda job: calls.append(("evolve" if job.searched else "evaluate", Path(job.folder).name))
    )
    args = ["compare", "--runs", str(runs), "--out", str(tmp_path / "t"), "--no-figures", "--rerun", "--scale", "quick"]
    assert runner.invoke(app, args).exit_code == 0
    want = [n for n in core.ROW_ORDER if n not in have]
    assert want and sorted(n.removeprefix("evolve-") for _, n in calls) == sorted(want)
    for kind, folder in calls:
        assert (kind == "evolve") == get_method(folder.removeprefix("evolve-")).searched


def test_compare_rerun_quick_fills_a_real_row(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    for name in core.ROW_ORDER:  # pretend all but `random` exist, so one real run is made
        if name != "random":
            (runs / name).mkdir()
            (runs / name / "result.json").write_text(_record(name))
    result = runner.invoke(
        app,
        ["compare", "--runs", str(runs), "--out", str(tmp_path / "t"), "--no-figures", "--rerun", "--scale", "quick"],
    )
    assert result.exit_code == 0, result.output
    rec = core.load_records(runs).records["random"]
    assert rec["summary"]["repeats"] == SCALES["quick"][1].repeats and rec["summary"]["score_per_100"] < 0


def _record(name: str) -> str:
    import json

    summary = {
        "score_per_100": 1.0,
        "ci95": [0.0, 2.0],
        "memory": 1,
        "updates_learning": 0.0,
        "updates_exploiting": 0.0,
        "win_share": {},
        "leader_switch_rate": 0.0,
    }
    return json.dumps(
        {"kind": "evaluate", "format": core.RESULT_FORMAT, "method": name, "summary": summary, "created": "2026-01-01"}
    )


def test_figure1_legend_names_every_colour_of_the_picture():
    from wlcli.results.figures import LEGEND_NAMES
    from wlcli.world import render as R

    assert set(LEGEND_NAMES) == set(R.COLOURS) - {R.FREE}
