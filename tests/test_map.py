"""The map of worlds: the calibration's bisection, cells that cannot land, the grid file's checks,
the jobs of a cell, resume, and the tables."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.errors import WlError
from wlcli.experiment import worldmap as M
from wlcli.experiment.calibrate import Knob, bisect_knob, calibrate_knobs
from wlcli.experiment.jobs import Job, pending, run_job
from wlcli.results import maptables as T

runner = CliRunner()
TARGET, TOL = 8.612, 0.3


def test_bisection_on_a_monotone_function_lands_within_its_tolerance():
    calls = []

    def f(x):
        calls.append(x)
        return 40.0 * x**2 - 3.0  # rises on [0, 0.6]; crosses 8.612 at x = 0.5387...

    status, x, y = bisect_knob(f, 0.0, 0.6, target=TARGET, tolerance=TOL, iterations=14)
    assert status == "landed" and abs(y - TARGET) <= TOL and abs(f(x) - y) < 1e-12
    assert 0.5 < x < 0.58 and len(calls) <= 2 + 14


@pytest.mark.parametrize(
    "f, status, end",
    [(lambda x: 5.0 * x, "below", 0.6), (lambda x: 20.0 + x, "above", 0.0)],
)
def test_a_knob_that_cannot_reach_the_band_stays_at_the_end_it_points_to(f, status, end):
    trail = []
    got, x, _y = bisect_knob(f, 0.0, 0.6, target=TARGET, tolerance=TOL, iterations=14, trail=trail)
    assert got == status and x == end and len(trail) == (2 if status == "below" else 1)


def test_a_noisy_function_that_never_lands_is_unsettled_at_its_nearest_point():
    # a step from 7 to 10 at 0.3: no value lies in 8.612 +- 0.3, however fine the bisection
    status, x, y = bisect_knob(lambda x: 7.0 if x < 0.3 else 10.0, 0.0, 0.6, target=TARGET, tolerance=TOL, iterations=6)
    assert status == "unsettled" and y in (7.0, 10.0)


def test_the_next_knob_starts_where_the_first_stopped():
    seen = []

    def score(values):
        seen.append(dict(values))
        return 10.0 * values.get("p_grow", 0.0) + 100.0 * values.get("p_ignite", 0.0)

    landing = calibrate_knobs(score, [Knob("p_grow", 0.0, 0.6), Knob("p_ignite", 0.0, 0.1)], TARGET, TOL, 14)
    assert landing.landed and landing.values["p_grow"] == 0.6
    assert 0.0 < landing.values["p_ignite"] < 0.1 and abs(landing.score - TARGET) <= TOL
    assert all(v.get("p_grow") == 0.6 for v in seen if "p_ignite" in v)
    assert [k for k, _v, _s in landing.trail][:2] == ["p_grow", "p_grow"]


def grid_file(tmp_path: Path, **over) -> Path:
    text = {
        "grid": "[grid]\naction_noise = [0.1, 0.3]\nwall_slide = [false]\ninternal_walls = [1]\n",
        "calibration": (
            "[calibration]\nprogram = 'hand-coded'\ntarget = 8.612\ntolerance = 0.3\nrepetitions = 2\n"
            "[[calibration.knobs]]\nfield = 'p_grow'\nlow = 0.0\nhigh = 0.6\n"
        ),
        "runs": "[runs]\nseed = 1\nrepeats = 2\nscale = 'quick'\nfixed = ['hand-coded', 'random']\nsearched = ['wq']\n",
    }
    text.update(over)
    path = tmp_path / "grid.toml"
    path.write_text("base = 'default'\n" + "".join(text.values()))
    return path


def test_a_cell_that_cannot_land_is_reported_not_dropped(tmp_path):
    grid = M.load_grid(grid_file(tmp_path))
    shapes = grid.cells()
    assert [M.cell_id(s) for s in shapes] == ["noise0.10-noslide-walls1", "noise0.30-noslide-walls1"]
    never = lambda world: 3.0 + 10.0 * world.p_grow if world.action_noise < 0.2 else 100.0  # noqa: E731
    recs = [M.calibrate_cell(grid, s, tmp_path / "map", score=never) for s in shapes]
    assert recs[0]["landed"] and not recs[1]["landed"] and "above" in recs[1]["reason"]
    assert (tmp_path / "map/cells/noise0.10-noslide-walls1/world.toml").is_file()
    assert not (tmp_path / "map/cells/noise0.30-noslide-walls1/world.toml").exists()
    # done once: calibrating again reads the record instead of measuring
    assert M.calibrate_cell(grid, shapes[1], tmp_path / "map", score=lambda w: 1 / 0) == recs[1]
    cells = M.read_map(grid, tmp_path / "map")
    cal = T.calibration_tidy(cells)
    assert list(cal.landed) == [True, False]
    text = T.map_markdown(grid, cells)
    assert "noise0.30-noslide-walls1" in text and "no: the score stays above the band" in text
    jobs = M.map_jobs(grid, tmp_path / "map")
    assert {Path(j.folder).parts[-3] for j in jobs} == {"noise0.10-noslide-walls1"}
    assert [j.method for j in jobs] == ["hand-coded", "random", "wq"]


def test_the_world_file_of_a_cell_loads_as_the_world_calibrated(tmp_path):
    from wlcli.recipe import load_world

    grid = M.load_grid(grid_file(tmp_path))
    shape = grid.cells()[0]
    rec = M.calibrate_cell(grid, shape, tmp_path / "map", score=lambda w: 3.0 + 10.0 * w.p_grow)
    world = load_world(str(tmp_path / "map/cells" / M.cell_id(shape) / "world.toml"))
    assert world.config == M.cell_world(grid, shape, rec["knobs"])
    assert world.calibration["program"] == "hand-coded"


def test_a_cell_keeps_the_base_worlds_points_and_rules(tmp_path):
    # A base world that moves a reward point (the burn-down world of issue 24): the cell's world
    # file carries the point, so the runs in it score what the calibration scored.
    from wlcli.recipe import load_world

    base = tmp_path / "base.toml"
    base.write_text("[world]\nburn_after = 20\n\n[world.reward]\nburnt_down = -50.0\n")
    path = grid_file(tmp_path)
    path.write_text(path.read_text().replace("base = 'default'", f"base = '{base}'"))
    grid = M.load_grid(path)
    shape = grid.cells()[0]
    seen = []
    rec = M.calibrate_cell(grid, shape, tmp_path / "map", score=lambda w: seen.append(w) or 3.0 + 10.0 * w.p_grow)
    world = load_world(str(tmp_path / "map/cells" / M.cell_id(shape) / "world.toml")).config
    assert world == M.cell_world(grid, shape, rec["knobs"])
    assert (world.burn_after, world.reward.burnt_down) == (20, -50.0)
    assert all(w.reward.burnt_down == -50.0 for w in seen)


@pytest.mark.parametrize(
    "over, message",
    [
        ({"grid": "[grid]\naction_noise = []\n"}, "action_noise must be a non-empty list"),
        ({"grid": "[grid]\naction_noise = [1.5]\n"}, "action_noise value 1.5"),
        ({"grid": "[grid]\nrooms = [1]\n"}, "unknown key 'rooms'"),
        (
            {"calibration": "[calibration]\nprogram = 'wq'\ntarget = 8.6\ntolerance = 0.3\nrepetitions = 5\n"},
            "only hand-coded",
        ),
        (
            {
                "calibration": "[calibration]\ntarget = 8.6\ntolerance = 0.3\nrepetitions = 5\n"
                "[[calibration.knobs]]\nfield = 'p_grow'\nlow = 0.5\nhigh = 0.2\n"
            },
            "must satisfy 0 <= low < high <= 1",
        ),
        (
            {
                "calibration": "[calibration]\ntarget = 8.6\ntolerance = 0.3\nrepetitions = 5\n"
                "[[calibration.knobs]]\nfield = 'gravity'\nlow = 0.0\nhigh = 0.2\n"
            },
            "knob field 'gravity' is not allowed",
        ),
        ({"runs": "[runs]\nfixed = ['hand-coded']\nsearched = ['magic']\n"}, "unknown method 'magic'"),
        ({"runs": "[runs]\nfixed = ['hand-coded', 'wq']\n"}, "wq is searched"),
        ({"runs": "[runs]\nfixed = ['random']\n"}, "fixed must include hand-coded"),
    ],
)
def test_a_bad_grid_is_one_line_and_exit_2(tmp_path, over, message):
    path = grid_file(tmp_path, **over)
    with pytest.raises(WlError, match="grid file"):
        M.load_grid(path)
    result = runner.invoke(app, ["map", "--grid", str(path), "--out", str(tmp_path / "m"), "--steps", "calibrate"])
    assert result.exit_code == 2 and message in result.output and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) <= 3  # one message, folded by the terminal width at most
    assert not (tmp_path / "m").exists()


def test_bad_steps_cells_and_methods_exit_2(tmp_path):
    path = grid_file(tmp_path)
    for args, message in (
        (["--steps", "calibrate,dance"], "--steps"),
        (["--cells", "noise9-x"], "is not a cell"),
        (["--methods", "negotiated"], "is not a method run by"),
    ):
        result = runner.invoke(app, ["map", "--grid", str(path), "--out", str(tmp_path / "m"), *args])
        assert result.exit_code == 2 and message in result.output


def test_the_shipped_grid_is_the_issues_grid():
    grid = M.load_grid("recipes/map/grid.toml")
    assert len(grid.cells()) == 36 and grid.repetitions >= 100 and grid.tolerance == 0.3
    assert [k.field for k in grid.knobs] == ["p_grow", "p_ignite"] and grid.knobs[0].high == 0.6
    assert "hand-coded" in grid.methods and "q" in grid.methods and "hierarchical" in grid.methods


def test_a_search_job_cut_short_resumes_to_the_uninterrupted_result(tmp_path):
    from wlcli.experiment import evolve as core
    from wlcli.experiment import pipeline

    job = Job(str(tmp_path / "whole"), "wq", "default", seed=3, repeats=2, scale="quick")
    cut = Job(str(tmp_path / "cut"), "wq", "default", seed=3, repeats=2, scale="quick")
    run_job(job)
    plan = cut.plan()
    state = pipeline.start_search(cut.folder, plan, pipeline.search_config(plan))

    def stop(st, fitness, seconds):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        core.run(Path(cut.folder), state, core.Executor(), stop)
    assert pending([job, cut]) == [cut]
    run_job(cut)
    assert pending([job, cut]) == []
    a, b = (json.loads((Path(j.folder) / "result.json").read_text())["summary"] for j in (job, cut))
    assert a["scores"] == b["scores"] and a["weights"] == b["weights"]


def test_the_map_end_to_end_at_quick_scale(tmp_path):
    path = grid_file(
        tmp_path,
        calibration=(
            "[calibration]\ntarget = 8.612\ntolerance = 100.0\nrepetitions = 2\n"
            "[[calibration.knobs]]\nfield = 'p_grow'\nlow = 0.0\nhigh = 0.6\n"
        ),
    )
    out, tables = tmp_path / "map", tmp_path / "tables"
    args = ["map", "--grid", str(path), "--out", str(out), "--tables", str(tables), "--figures", str(tmp_path / "f")]
    result = runner.invoke(app, [*args, "--cells", "noise0.30-noslide-walls1"])
    assert result.exit_code == 0, result.output
    tidy = (tables / "map.csv").read_text()
    assert "noise0.30-noslide-walls1" in tidy and ",wq," in tidy and ",random," in tidy
    assert (tmp_path / "f/map.png").is_file()
    rec = json.loads((out / "cells/noise0.30-noslide-walls1/runs/wq/result.json").read_text())
    assert rec["config"]["world_name"] == str(out / "cells/noise0.30-noslide-walls1/world.toml")
    claims = (tables / "map_claims.csv").read_text()
    assert "every W-method > hand-coded" in claims and "not run" in claims  # negotiated is not in this grid
    again = runner.invoke(app, [*args[:5], "--cells", "noise0.30-noslide-walls1", "--steps", "run"])  # no tables
    assert again.exit_code == 0 and "0 to run" in again.output


def test_jobs_as_ray_tasks_give_the_records_jobs_in_process_give(tmp_path):
    pytest.importorskip("ray")
    import ray

    from wlcli.experiment.jobs import run_jobs

    def jobs(root):
        return [
            Job(str(root / "wq"), "wq", "default", seed=4, repeats=2, scale="quick"),
            Job(str(root / "hand-coded"), "hand-coded", "default", seed=4, repeats=2, scale="quick"),
        ]

    run_jobs(jobs(tmp_path / "local"))
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        done = []
        run_jobs(jobs(tmp_path / "ray"), executor="ray", workers=1, on_done=done.append)
    finally:
        ray.shutdown()
    assert sorted(j.method for j in done) == ["hand-coded", "wq"]
    for name in ("wq", "hand-coded"):
        a, b = (json.loads((tmp_path / k / name / "result.json").read_text())["summary"] for k in ("local", "ray"))
        assert a["scores"] == b["scores"] and a["weights"] == b["weights"]
