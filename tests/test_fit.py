"""The fit of a map's cells to the paper's table (wlcli/results/fit.py) on tables small enough to
check by hand, and its tables as the map writes them (maptables)."""

from __future__ import annotations

import io
import math

import numpy as np
import pandas as pd
import pytest

from wlcli.experiment import worldmap as M
from wlcli.results import fit as F
from wlcli.results import maptables as T

PAPER = F.paper_ratios({"hand-coded": 10.0, "a": 10.0, "b": 20.0, "c": 30.0, "d": 40.0})


def flat(score: float, k: int = 4) -> list:
    """One run whose k repetitions all score `score` (its interval is the point)."""
    return [np.full(k, score)]


def test_the_papers_ratios_are_over_its_plain_program_in_the_order_given():
    assert F.paper_ratios({"q": 6.0, "hand-coded": 8.0, "wq": 16.0}) == {"q": 0.75, "wq": 2.0}
    with pytest.raises(ValueError):
        F.paper_ratios({"q": 6.0})


def test_the_distance_is_the_rms_of_the_ratios_differences_and_ranks_the_cells():
    paper = {"a": 0.5, "b": 2.0}
    scores = {
        "far": {"hand-coded": flat(10.0), "a": flat(8.0), "b": flat(24.0)},  # ratios 0.8, 2.4: off 0.3, 0.4
        "exact": {"hand-coded": flat(10.0), "a": flat(5.0), "b": flat(20.0)},
    }
    fits = F.fit_table(scores, paper, resamples=200)
    assert list(fits.cell) == ["exact", "far"] and list(fits["rank"]) == [1, 2]
    far = fits.set_index("cell").loc["far"]
    assert far.distance == pytest.approx(math.sqrt((0.3**2 + 0.4**2) / 2))
    assert far.a_ratio == pytest.approx(0.8) and far.b_ratio == pytest.approx(2.4)
    # repetitions that all agree leave nothing to redraw: every interval is its point
    assert far.distance_lo == pytest.approx(far.distance) and far.distance_hi == pytest.approx(far.distance)
    assert far.resampled == "repetitions" and far.runs == 1
    assert list(fits.within_best) == [True, False]


def test_one_run_is_redrawn_over_its_repetitions_and_several_over_their_runs():
    paper = {"a": 0.5}
    one = {"hand-coded": flat(10.0), "a": [np.array([4.0, 6.0])]}  # one run: means of redrawn reps 4, 5, 6
    two_same = {"hand-coded": flat(10.0) * 2, "a": [np.array([4.0, 6.0])] * 2}  # two runs, both mean 5
    two_apart = {"hand-coded": flat(10.0) * 2, "a": [np.full(2, 4.0), np.full(2, 6.0)]}  # runs 4 and 6
    fits = F.fit_table({"one": one, "same": two_same, "apart": two_apart}, paper).set_index("cell")
    assert fits.loc["one", "resampled"] == "repetitions" and fits.loc["same", "resampled"] == "runs"
    for cell in ("one", "apart"):  # mean 4, 5 or 6 with chances 1/4, 1/2, 1/4
        assert fits.loc[cell, "a_ratio"] == pytest.approx(0.5)
        assert (fits.loc[cell, "a_lo"], fits.loc[cell, "a_hi"]) == pytest.approx((0.4, 0.6))
        assert fits.loc[cell, "distance_lo"] == 0.0 and fits.loc[cell, "distance_hi"] == pytest.approx(0.1)
    # across runs the repetitions' spread inside a run is not redrawn
    assert (fits.loc["same", "a_lo"], fits.loc["same", "a_hi"]) == pytest.approx((0.5, 0.5))


def test_a_cell_without_a_method_or_a_positive_plain_score_is_kept_but_not_fitted():
    paper = {"a": 1.0, "b": 2.0}
    scores = {
        "full": {"hand-coded": flat(10.0), "a": flat(10.0), "b": flat(10.0)},
        "no-b": {"hand-coded": flat(10.0), "a": flat(10.0)},
        "negative": {"hand-coded": flat(-1.0), "a": flat(10.0), "b": flat(10.0)},
    }
    fits = F.fit_table(scores, paper, resamples=100).set_index("cell")
    assert fits.loc["full", "fitted"] and fits.loc["full", "rank"] == 1
    assert not fits.loc["no-b", "fitted"] and fits.loc["no-b", "note"] == "no b" and pd.isna(fits.loc["no-b", "rank"])
    assert not fits.loc["negative", "fitted"] and "-1.00" in fits.loc["negative", "note"]


def test_same_seed_same_intervals_and_a_cells_draws_do_not_move_when_cells_are_added():
    rng = np.random.default_rng(5)
    cell = {m: [rng.normal(10.0 * (i + 1), 2.0, 20)] for i, m in enumerate(("hand-coded", "a", "b"))}
    other = {m: [rng.normal(10.0, 2.0, 20)] for m in ("hand-coded", "a", "b")}
    paper = {"a": 2.0, "b": 3.0}
    alone = F.fit_table({"x": cell}, paper, seed=3, resamples=500).set_index("cell")
    again = F.fit_table({"y": other, "x": cell}, paper, seed=3, resamples=500).set_index("cell")
    cols = ["distance", "distance_lo", "distance_hi", "a_lo", "a_hi", "b_lo", "b_hi"]
    assert alone.loc["x", cols].tolist() == again.loc["x", cols].tolist()
    assert alone.loc["x", "distance_lo"] < alone.loc["x", "distance_hi"]
    moved = F.fit_table({"x": cell}, paper, seed=4, resamples=500).set_index("cell")
    assert moved.loc["x", "distance_lo"] != alone.loc["x", "distance_lo"]


def test_leaving_one_method_out_predicts_it_from_the_cell_the_others_choose_and_flags_the_unexplained():
    # paper ratios a 1, b 2, c 3, d 4; cell A: 1, 2, 5, 0; cell B: 2, 3, 3, 0 (intervals are points)
    scores = {
        "A": {"hand-coded": flat(10.0), "a": flat(10.0), "b": flat(20.0), "c": flat(50.0), "d": flat(0.0)},
        "B": {"hand-coded": flat(10.0), "a": flat(20.0), "b": flat(30.0), "c": flat(30.0), "d": flat(0.0)},
    }
    loo = F.leave_one_out(F.fit_table(scores, PAPER, resamples=100), PAPER).set_index("method")
    # without c: A is (0, 0, -4) off, B (1, 1, -4): A is chosen and predicts c at 5 against 3
    c = loo.loc["c"]
    assert c.chosen_cell == "A" and c.chosen_distance == pytest.approx(math.sqrt(16 / 3))
    assert c.predicted_ratio == pytest.approx(5.0) and c.difference == pytest.approx(2.0) and not c.inside_chosen
    assert c.cells_explaining == 1 and c.explaining_cells == "B" and c.closest_cell == "B" and c.explained
    # without a: A is (0, 2, -4) off, B (1, 0, -4): B predicts a at 2 against 1; A explains a
    assert loo.loc["a", "chosen_cell"] == "B" and loo.loc["a", "predicted_ratio"] == pytest.approx(2.0)
    assert loo.loc["a", "explaining_cells"] == "A"
    # d is 0 everywhere against the paper's 4: no cell explains it
    d = loo.loc["d"]
    assert d.chosen_cell == "B" and d.cells_explaining == 0 and not d.explained and d.explaining_cells == ""


def small_grid(tmp_path):
    text = (
        "[grid]\naction_noise = [0.1, 0.3]\nwall_slide = [false]\ninternal_walls = [1]\n"
        "[calibration]\ntarget = 8.612\ntolerance = 0.3\nrepetitions = 2\n"
        "[[calibration.knobs]]\nfield = 'p_grow'\nlow = 0.0\nhigh = 0.6\n"
        "[runs]\nrepeats = 2\nscale = 'quick'\nfixed = ['hand-coded', 'random']\nsearched = ['wq', 'negotiated']\n"
    )
    path = tmp_path / "grid.toml"
    path.write_text(text)
    return M.load_grid(path)


def record(scores: list) -> dict:
    return {"kind": "evaluate", "summary": {"scores": scores, "score_per_100": float(np.mean(scores))}}


def test_the_maps_fit_tables_from_its_records_with_a_cells_runs_in_place_of_its_one_record(tmp_path):
    grid = small_grid(tmp_path)
    ids = [M.cell_id(s) for s in grid.cells()]
    recs = {"hand-coded": record([8.612, 8.612]), "random": record([-5.0, -5.0])}
    cells = [
        M.MapCell(ids[0], grid.cells()[0], None, {**recs, "wq": record([15.313] * 2), "negotiated": record([9.0] * 2)}),
        M.MapCell(ids[1], grid.cells()[1], None, {}),  # not run: no row
    ]
    # the paper's scored methods the grid runs, in the tables' order; random has no paper score
    assert list(T.paper_fit_ratios(grid)) == ["wq", "negotiated"]
    files = T.fit_files(grid, cells)
    assert list(files) == list(T.FIT_FILES)
    fits = pd.read_csv(io.StringIO(files["map_fit.csv"]))
    assert list(fits.cell) == [ids[0]] and fits.action_noise.iloc[0] == 0.1
    assert fits.distance.iloc[0] == pytest.approx(abs(9.0 - 18.212) / 8.612 / math.sqrt(2))
    assert "| 1 | " + ids[0] in files["map_fit.md"] and "negotiated" in files["map_loo.md"]
    # three runs of negotiated replace the map's one record; the others keep theirs
    runs = {ids[0]: {"negotiated": {k: record([s, s]) for k, s in ((1, 9.0), (2, 18.212), (3, 27.424))}}}
    scores = T.fit_scores(cells, runs)
    assert len(scores[ids[0]]["negotiated"]) == 3 and len(scores[ids[0]]["wq"]) == 1
    fits, loo = T.fit_tidy(grid, cells, runs)
    assert fits.distance.iloc[0] == pytest.approx(0.0, abs=1e-12) and fits.resampled.iloc[0] == "mixed"
    written = T.write_fit_tables(grid, cells, tmp_path / "tables")
    assert sorted(p.name for p in written) == sorted(T.FIT_FILES)


def test_the_finer_grid_is_the_issues_40_cells_calibrated_and_run_as_the_maps():
    from dataclasses import fields

    fine, grid = M.load_grid("recipes/map/fine.toml"), M.load_grid("recipes/map/grid.toml")
    assert fine.axes == {
        "action_noise": [0.025, 0.05, 0.075, 0.1, 0.15],
        "wall_slide": [False, True],
        "internal_walls": [2, 3, 4, 5],
    }
    ids = [M.cell_id(c) for c in fine.cells()]
    assert len(ids) == 40 and len(set(ids)) == 40  # one folder a cell
    assert {"noise0.05-slide-walls3", "noise0.10-noslide-walls3", "noise0.15-slide-walls5"} <= set(ids)
    # every cell's world is valid (WorldConfig checks it), and the shape is the cell's own
    for shape in fine.cells():
        world = M.cell_world(fine, shape)
        assert {k: getattr(world, k) for k in M.SHAPE_FIELDS} == shape
    # the calibration and what runs are the map's, field for field
    same = [f.name for f in fields(M.Grid) if f.name not in ("path", "axes", "description")]
    assert {k: getattr(fine, k) for k in same} == {k: getattr(grid, k) for k in same}


def _fits(rows, grid="g"):
    cols = ["cell", "fitted", "runs", "distance", "distance_lo", "distance_hi"]
    return pd.DataFrame([dict(zip(cols, r, strict=True)) for r in rows]).assign(grid=grid)


def test_the_inferred_world_is_the_nearest_cell_with_its_runs_and_the_runner_up_inside_its_interval():
    fits = _fits([
        ("near-one-run", True, 1, 0.10, 0.05, 0.30),  # nearer, but one learning: not a candidate
        ("b", True, 3, 0.40, 0.30, 0.55),
        ("a", True, 3, 0.50, 0.42, 0.60),
        ("unfitted", False, 3, np.nan, np.nan, np.nan),
    ])  # fmt: skip
    chosen = F.inferred(fits)
    assert list(chosen.cell) == ["b", "a"] and list(chosen.role) == ["inferred", "runner-up"]
    # the runner-up only where its distance lies inside the winner's interval
    assert list(F.inferred(fits.assign(distance_hi=[0.3, 0.45, 0.6, np.nan])).cell) == ["b"]
    assert F.inferred(fits, min_runs=4).empty
    # two grids pooled: the finer grid's nearer cell wins over the map's
    both = pd.concat([fits, _fits([("fine", True, 3, 0.35, 0.2, 0.38)], grid="f")], ignore_index=True)
    assert list(F.inferred(both).cell) == ["fine"]


def test_the_inferred_worlds_files_are_read_from_each_grids_fit_table(tmp_path):
    _fits([("b", True, 3, 0.4, 0.3, 0.55), ("a", True, 3, 0.5, 0.4, 0.6)]).drop(columns="grid").to_csv(
        tmp_path / "map.csv", index=False
    )
    grids = {tmp_path / "map": tmp_path / "map.csv", tmp_path / "fine": tmp_path / "absent.csv"}
    assert T.inferred_worlds(grids) == [tmp_path / "map" / "cells" / c / "world.toml" for c in ("b", "a")]
    assert T.inferred_worlds({tmp_path / "fine": tmp_path / "absent.csv"}) == []
