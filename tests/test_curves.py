"""Learning curves: a point is the evaluation of its checkpoint; bad options are one line, exit 2."""

from __future__ import annotations

import pandas as pd
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.experiment.curves import learning_curve
from wlcli.experiment.pipeline import score_plan
from wlcli.experiment.plan import resolve

runner = CliRunner()
SMALL = ["learn.trials=4", "learn.trial_steps=150", "learn.sweeps=2", "learn.q_steps=3000"]


@pytest.mark.parametrize(
    "method, unit, size", [("q", "trials", 4), ("hierarchical", "trials", 4), ("w-learning-full", "sweeps", 3)]
)
def test_a_curve_point_is_the_score_of_a_run_stopped_there(method, unit, size):
    sets = [*SMALL, "learn.wfull_steps=400", f"learn.wfull_sweeps={size}"]
    plan = resolve(method, seed=5, scale="paper", steps=600, houses=3, repeats=3, sets=sets)
    points = learning_curve(plan, [5, 6], every=2)
    every_second = [2, 4] if size == 4 else [2, 3]  # every 2nd checkpoint, and the last
    assert [p.checkpoint for p in points] == every_second * 2
    assert {p.seed for p in points} == {5, 6} and all(p.unit == unit for p in points)
    first = [p for p in points if p.seed == 6 and p.checkpoint == 2][0]
    key = "trials" if unit == "trials" else "wfull_sweeps"
    stopped = resolve(method, seed=6, scale="paper", steps=600, houses=3, repeats=3, sets=[*sets, f"learn.{key}=2"])
    alone = score_plan(stopped)
    assert first.score == alone["score_per_100"] and [first.ci_low, first.ci_high] == alone["ci95"]
    last = [p for p in points if p.seed == 6][-1]
    assert (
        last.checkpoint == size
        and last.score
        == score_plan(resolve(method, seed=6, scale="paper", steps=600, houses=3, repeats=3, sets=sets))[
            "score_per_100"
        ]
    )


def test_the_command_writes_a_tidy_csv_and_a_figure(tmp_path):
    args = ["curve", "-m", "q", "--seeds", "1-2", "--every", "2", "--repeats", "2", "--out", str(tmp_path / "c")]
    args += ["--figure", str(tmp_path / "curves.png"), "--set", "evaluate.steps=600", "--set", "evaluate.houses=3"]
    result = runner.invoke(app, [*args, *(x for s in SMALL for x in ("--set", s))])
    assert result.exit_code == 0, result.output
    frame = pd.read_csv(tmp_path / "c" / "q.csv")
    assert list(frame.seed) == [1, 1, 2, 2] and list(frame.checkpoint) == [2, 4, 2, 4]
    assert (frame.ci_low <= frame.score).all() and (frame.score <= frame.ci_high).all()
    assert (tmp_path / "curves.png").is_file()


@pytest.mark.parametrize(
    "args, message",
    [
        (["-m", "wq"], "curves are drawn for"),
        (["-m", "q", "--seeds", "a,b"], "--seeds"),
        (["-m", "q", "--every", "0"], "--every"),
        (["-m", "q", "--repeats", "1"], "--repeats"),
    ],
)
def test_bad_options_are_one_line_and_exit_2(tmp_path, args, message):
    result = runner.invoke(app, ["curve", *args, "--scale", "quick", "--out", str(tmp_path / "c")])
    assert result.exit_code == 2 and message in result.output and "Traceback" not in result.output
