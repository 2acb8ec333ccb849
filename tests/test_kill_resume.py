"""Kill -9 at every point a record is written, then resume: the records equal an uninterrupted run's.

Each crash point (`wlcli.results.store.crash_point`, named by WL_KILL_AT=NAME or NAME#N) is reached
by a `wl` subprocess that kills itself there with SIGKILL; the next subprocess resumes the folder
(and is killed at the next point), and the last one's folder is compared file by file, config.json
included, to the same command run once without interruption (wall times and time stamps aside).
Also: a resume asked for other settings is refused in one line with exit 2 and nothing on disk
changes, grids with non-finite numbers are refused, and sizes too large are refused before any work.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.errors import WlError

runner = CliRunner()
VOLATILE = {"created", "wall_s", "seconds", "seconds_per_generation"}
"""Keys whose values are wall times or time stamps: the only ones allowed to differ after a resume."""
EVOLVE = ["evolve", "--method", "wq", "--scale", "quick", "--population", "3", "--generations", "2"]
EVOLVE += ["--finalists", "1", "--seed", "3"]


def wl(args: list[str], kill: str | None = None) -> subprocess.CompletedProcess:
    """`wl ARGS` as a process of its own; with `kill`, it kills itself at that crash point."""
    env = {k: v for k, v in os.environ.items() if k != "WL_KILL_AT"}
    if kill:
        env["WL_KILL_AT"] = kill
    proc = subprocess.run([sys.executable, "-m", "wlcli", *args], env=env, capture_output=True, text=True, timeout=300)
    if kill:
        assert proc.returncode == -signal.SIGKILL, f"never reached {kill}: {proc.stdout}{proc.stderr}"
    else:
        assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def _strict(text: str):
    def refuse(name):
        raise AssertionError(f"{name} in a record: not JSON")

    return json.loads(text, parse_constant=refuse)


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [_clean(v) for v in x]
    return x


def records(folder: Path) -> dict:
    """Every file under `folder` (hidden ones too: no temporary file may be left behind), its path
    inside `folder` written as <OUT>; JSON parsed strictly, arrays as lists."""
    out = {}
    for path in sorted(folder.rglob("*")):
        if path.is_dir():
            continue
        rel = str(path.relative_to(folder))
        if path.suffix == ".npz":
            with np.load(path) as data:
                out[rel] = {k: data[k].tolist() for k in data.files}
            continue
        text = path.read_text().replace(str(folder), "<OUT>")
        out[rel] = _clean(_strict(text)) if path.suffix == ".json" else text
    return out


def files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}


def disk(folder: Path) -> dict:
    """Every file with its bytes and modification time, to show a refusal changed nothing."""
    return {str(p): (p.read_bytes(), p.stat().st_mtime_ns) for p in folder.rglob("*") if p.is_file()}


# -- wl evolve -------------------------------------------------------------------------------------


def test_evolve_killed_at_every_record_resumes_to_the_uninterrupted_search(tmp_path):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    done = runner.invoke(app, [*EVOLVE, "--out", str(whole)])
    assert done.exit_code == 0, done.output
    wl([*EVOLVE, "--out", str(cut)], kill="evolve.config")  # config.json, before the first checkpoint
    assert files(cut) == {"config.json"}
    again = runner.invoke(app, [*EVOLVE, "--out", str(cut)])
    assert again.exit_code == 2 and f"use --resume {cut}" in " ".join(again.output.split())  # --out takes up nothing
    wl(["evolve", "--resume", str(cut)], kill="evolve.csv")  # generation 0 in the csv, no checkpoint yet
    assert files(cut) == {"config.json", "generations.csv"}
    wl(["evolve", "--resume", str(cut)], kill="evolve.checkpoint")  # generation 0 checkpointed
    assert json.loads((cut / "checkpoint.json").read_text())["generation"] == 1
    refused_if_its_config_is_not_its_own(cut, tmp_path / "other")
    wl(["evolve", "--resume", str(cut)], kill="run")  # best/ written, search.json not
    assert (cut / "best" / "tables.npz").is_file() and not (cut / "search.json").exists()
    wl(["evolve", "--resume", str(cut)], kill="evolve.search")  # search.json written, result.json not
    assert not (cut / "result.json").exists()
    resumed = runner.invoke(app, ["evolve", "--resume", str(cut)])
    assert resumed.exit_code == 0, resumed.output
    assert records(cut) == records(whole)
    config = json.loads((cut / "config.json").read_text())
    assert config["learn_from"] == "recipes/found/wq.toml [learn]" and config["tune"]  # the tuned settings, named


def refused_if_its_config_is_not_its_own(folder: Path, copy: Path) -> None:
    """A checkpoint whose config.json names other settings: --resume refuses it in one line, changes nothing."""
    import shutil

    shutil.copytree(folder, copy)
    config = json.loads((copy / "config.json").read_text())
    config["ga"]["population"] = 4
    (copy / "config.json").write_text(json.dumps(config))
    before = disk(copy)
    result = runner.invoke(app, ["evolve", "--resume", str(copy)])
    assert result.exit_code == 2 and "Traceback" not in result.output
    line = " ".join(result.output.split())
    assert f"{copy / 'checkpoint.json'}: made with ga.population = 3, but its config.json says 4" in line
    assert disk(copy) == before


# -- wl runs ---------------------------------------------------------------------------------------

RUNS = ["runs", "--n", "1", "--methods", "wq", "--scale", "quick", "--steps", "run"]


def test_a_runs_search_killed_between_its_settings_and_its_checkpoint_resumes(tmp_path):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert runner.invoke(app, [*RUNS, "--out", str(whole)]).exit_code == 0
    wl([*RUNS, "--out", str(cut)], kill="evolve.config")
    assert files(cut) == {"default/run-01/evolve-wq/config.json"}
    resumed = runner.invoke(app, [*RUNS, "--out", str(cut)])
    assert resumed.exit_code == 0, resumed.output
    assert records(cut) == records(whole)

    # the same folder asked for by a recipe tuned since: refused before any work, nothing changed
    config = cut / "default/run-01/evolve-wq/config.json"
    (cut / "default/run-01/evolve-wq/result.json").unlink()
    made = json.loads(config.read_text())
    made["learn"]["w_steps"] += 1
    config.write_text(json.dumps(made))
    before = disk(cut)
    result = runner.invoke(app, [*RUNS, "--out", str(cut)])
    assert result.exit_code == 2 and "Traceback" not in result.output
    line = " ".join(result.output.split())
    assert f"{config}: made with learn.w_steps = {made['learn']['w_steps']}, but this run asks" in line
    assert disk(cut) == before


# -- wl map ----------------------------------------------------------------------------------------


def map_grid(tmp_path: Path, target: str = "8.612", tolerance: str = "100.0") -> Path:
    path = tmp_path / f"grid-{target}-{tolerance}.toml"
    path.write_text(
        "base = 'default'\n[grid]\naction_noise = [0.3]\nwall_slide = [false]\ninternal_walls = [1]\n"
        f"[calibration]\ntarget = {target}\ntolerance = {tolerance}\nrepetitions = 2\n"
        "[[calibration.knobs]]\nfield = 'p_grow'\nlow = 0.0\nhigh = 0.6\n"
        "[runs]\nseed = 1\nrepeats = 2\nscale = 'quick'\nfixed = ['hand-coded', 'random']\n"
    )
    return path


def test_a_map_killed_at_every_record_resumes_to_the_uninterrupted_map(tmp_path):
    grid = map_grid(tmp_path)
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    steps = ["--steps", "calibrate,run"]
    assert runner.invoke(app, ["map", "--grid", str(grid), "--out", str(whole), *steps]).exit_code == 0
    args = ["map", "--grid", str(grid), "--out", str(cut), *steps]
    cell = "cells/noise0.30-noslide-walls1"
    wl(args, kill="map.world")  # the world file, not yet its calibration
    assert files(cut) == {f"{cell}/world.toml"}
    wl(args, kill="map.calibration")
    assert files(cut) == {f"{cell}/world.toml", f"{cell}/calibration.json"}
    wl(args, kill="result")  # hand-coded's record, random not begun
    assert files(cut) == {f"{cell}/world.toml", f"{cell}/calibration.json", f"{cell}/runs/hand-coded/result.json"}
    resumed = runner.invoke(app, args)
    assert resumed.exit_code == 0, resumed.output
    assert records(cut) == records(whole)


def test_a_map_asked_for_another_calibration_is_refused_and_changes_nothing(tmp_path):
    out = tmp_path / "m"
    args = ["--out", str(out), "--steps", "calibrate"]
    assert runner.invoke(app, ["map", "--grid", str(map_grid(tmp_path)), *args]).exit_code == 0
    before = disk(out)
    result = runner.invoke(app, ["map", "--grid", str(map_grid(tmp_path, tolerance="0.5")), *args])
    assert result.exit_code == 2 and "Traceback" not in result.output
    line = " ".join(result.output.split())
    assert "calibration.json: made with tolerance = 100.0, but the grid asks 0.5" in line
    assert disk(out) == before


def test_a_calibration_an_older_wl_wrote_with_nan_is_not_reused(tmp_path):
    # The case: a grid with target = nan calibrated, and NaN written into calibration.json.
    from wlcli.experiment import worldmap as M

    grid = M.load_grid(map_grid(tmp_path))
    shape = grid.cells()[0]
    rec = M.calibrate_cell(grid, shape, tmp_path / "m", score=lambda w: 8.0)
    path = tmp_path / "m/cells" / M.cell_id(shape) / "calibration.json"
    old = {k: v for k, v in rec.items() if k != "settings"} | {"format": 1, "target": math.nan}
    path.write_text(json.dumps(old))
    with pytest.raises(WlError, match="made with target = NaN, but the grid asks 8.612"):
        M.calibrate_cell(grid, shape, tmp_path / "m", score=lambda w: 8.0)
    with pytest.raises(WlError, match="target = NaN"):
        M.map_jobs(grid, tmp_path / "m")


@pytest.mark.parametrize(
    "target, tolerance, knob, message",
    [
        ("nan", "0.3", "0.6", "target = nan is not a finite number"),
        ("inf", "0.3", "0.6", "target = inf is not a finite number"),
        ("8.6", "nan", "0.6", "tolerance = nan is not a finite number"),
        ("8.6", "inf", "0.6", "tolerance = inf is not a finite number"),
        ("8.6", "0.3", "nan", "high = nan is not a finite number"),
    ],
)
def test_a_grid_with_a_non_finite_number_is_one_line_and_exit_2(tmp_path, target, tolerance, knob, message):
    path = map_grid(tmp_path, target, tolerance)
    path.write_text(path.read_text().replace("high = 0.6", f"high = {knob}"))
    result = runner.invoke(app, ["map", "--grid", str(path), "--out", str(tmp_path / "m"), "--steps", "calibrate"])
    assert result.exit_code == 2 and message in " ".join(result.output.split()) and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) <= 3  # one message, folded by the terminal width at most
    assert not (tmp_path / "m").exists()


def test_the_committed_calibrations_are_those_of_the_committed_grids():
    # `make map` (and the further maps) resume over the committed cells: each must pass the check.
    from wlcli.experiment import worldmap as M

    checked = 0
    for grid_file, out in (
        ("recipes/map/grid.toml", "results/map"),
        ("recipes/further/opportunity.toml", "results/further/opportunity"),
        ("recipes/further/burn.toml", "results/further/burn"),
    ):
        grid = M.load_grid(grid_file)
        for shape in grid.cells():
            path = Path(out) / "cells" / M.cell_id(shape) / M.CALIBRATION_FILE
            if path.is_file():
                assert M.read_calibration(grid, shape, path)["cell"] == M.cell_id(shape)
                checked += 1
    assert checked >= 36


# -- sizes, records --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["--population", "1000000000"], "allowed is 2 to 10,000 (a generation learns its collections side by side"),
        (["--generations", "1000000000000"], "--generations 1,000,000,000,000 is out of range"),
        (["--fitness-repeats", "100000000"], "world steps"),
        (["--set", "learn.q_steps=1000000000000"], "steps"),
    ],
)
def test_a_search_too_large_is_refused_before_any_work(tmp_path, args, message):
    out = tmp_path / "s"
    result = runner.invoke(app, ["evolve", "--method", "wq", "--scale", "quick", *args, "--out", str(out)])
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert message in " ".join(result.output.split())
    assert not out.exists()


def test_a_fitness_that_is_not_a_number_stops_the_search_before_it_is_saved(tmp_path):
    from wlcli.config import WorldConfig
    from wlcli.experiment import evolve as core
    from wlcli.experiment.collection import LearnConfig, Protocol

    state = core.initial_state(
        "wq", 0, core.GAConfig(3, 1, finalists=0), world=WorldConfig(), learning=LearnConfig(), protocol=Protocol()
    )
    nan_executor = lambda st, genes: np.where(np.arange(genes.shape[0]) == 1, np.nan, 1.0)  # noqa: E731
    with pytest.raises(WlError, match="generation 0, individual 1 .*its fitness is nan"):
        core.run(tmp_path / "s", state, nan_executor)
    assert not (tmp_path / "s" / "checkpoint.json").exists()


def test_a_record_with_nan_is_refused_before_it_is_written_and_null_is_read(tmp_path):
    from wlcli.results import compare
    from wlcli.results.records import load_records
    from wlcli.results.store import save_result

    summary = {"method": "random", "score_per_100": math.nan, "ci95": [1.0, 2.0]}
    with pytest.raises(WlError, match="score_per_100 is nan"):
        save_result(tmp_path / "nan", "evaluate", summary, {"seed": 0})
    assert not (tmp_path / "nan").exists()
    fields = {"memory": 0, "updates_learning": 0.0, "updates_exploiting": 0.0, "win_share": {}}
    fields["leader_switch_rate"] = 0.0
    save_result(tmp_path / "r" / "random", "evaluate", {**summary, **fields, "score_per_100": 1.5, "ci95": None}, {})
    save_result(tmp_path / "r" / "hand-coded", "evaluate", {**summary, **fields, "method": "hand-coded"} | {
        "score_per_100": None}, {})  # fmt: skip
    loaded = load_records(tmp_path / "r")
    assert list(loaded.records) == ["random"]  # no score: skipped, with the reason
    assert "score_per_100 is null" in loaded.skipped[0][1]
    table = compare.house_robot_table(loaded)
    row = table[table.method == compare.METHODS["random"].title]
    assert row["score [95% CI]"].item() == "1.500 [-, -]"
    assert compare.ordering_verdict(loaded.records["random"]["summary"], ">", {"ci95": [0, 1]}) == "no interval"


def test_a_world_file_named_by_another_path_resumes_and_another_world_does_not(tmp_path, monkeypatch):
    # `wl map --out results/map`, then `--out` that folder's absolute path: world files named two ways
    from wlcli.experiment import evolve as core

    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.toml").write_text("[world]\n")
    made = {k: None for k in core.SETTINGS} | {"method": "wq", "world_name": str(tmp_path / "w.toml")}
    (tmp_path / "config.json").write_text(json.dumps(made))
    assert core.check_resume(tmp_path, made | {"world_name": "w.toml"})
    with pytest.raises(WlError, match="made with world_name = .*w.toml., but this run asks .other.toml."):
        core.check_resume(tmp_path, made | {"world_name": "other.toml"})
    assert not core.check_resume(tmp_path / "empty", made)
