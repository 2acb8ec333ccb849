"""README's headline table (wlcli/results/headline.py, issue 37): the paper's table beside several worlds' across-runs
tables, each ratio over its own world's plain program, and each claim's verdict in each world."""

from __future__ import annotations

import pandas as pd
import pytest

from wlcli.errors import WlError
from wlcli.results.headline import claims, markdown, scores, write


def _tables(folder, world, means, runs, verdict):
    folder.mkdir(parents=True, exist_ok=True)
    rows = [
        {"world": world, "method": m, "runs": runs, "mean": v, "mean_lo": v - 1, "mean_hi": v + 1}
        for m, v in means.items()
    ]
    pd.DataFrame(rows).to_csv(folder / "across_runs.csv", index=False)
    claim = {"world": world, "claim": "negotiated > wq", "weakest": "negotiated > wq", "p_improve": 0.8, "p_lo": 0.6,
             "p_hi": 0.9, "verdict": verdict}  # fmt: skip
    pd.DataFrame([claim]).to_csv(folder / "claims.csv", index=False)


def test_each_world_is_read_over_its_own_program(tmp_path):
    _tables(
        tmp_path / "a", "default", {"hand-coded": 8.0, "wq": 12.0, "negotiated": 16.0, "random": -30.0}, 10, "holds"
    )
    _tables(tmp_path / "b", "cell", {"hand-coded": 10.0, "wq": 5.0, "negotiated": 20.0}, 3, "too few runs")
    worlds = {"default": (tmp_path / "a", "default"), "cell": (tmp_path / "b", "cell")}
    t = scores(worlds).set_index("method")
    assert list(t.index) == ["hand-coded", "wq", "negotiated", "random"]  # the paper's rows first
    assert t.loc["wq", "default_ratio"] == 1.5 and t.loc["negotiated", "cell_ratio"] == 2.0
    assert t.loc["wq", "paper_ratio"] == pytest.approx(15.313 / 8.612)
    assert pd.isna(t.loc["random", "cell_mean"])  # not run there
    md = markdown(scores(worlds), claims(worlds), {"default": "default world", "cell": "the cell"})
    assert "| W=Q | 15.313 | 1.78 | 12.00 [11.00, 13.00] (10 runs) | 1.50 | 5.00 [4.00, 6.00] (3 runs) | 0.50 |" in md
    assert "| negotiated > wq | holds, 0.80 [0.60, 0.90] | too few runs, 0.80 [0.60, 0.90] |" in md
    paths = write(
        {k: (str(f), w) for k, (f, w) in worlds.items()}, {"default": "d", "cell": "c"}, str(tmp_path / "out")
    )
    assert all(p.is_file() for p in paths)


def test_a_missing_table_or_world_is_one_clear_error(tmp_path):
    _tables(tmp_path / "a", "default", {"hand-coded": 8.0}, 10, "holds")
    with pytest.raises(WlError, match="no such table"):
        scores({"x": (tmp_path / "none", "default")})
    t = scores({"a": (tmp_path / "a", "default"), "x": (tmp_path / "a", "elsewhere")})  # no run there yet
    assert t.x_mean.isna().all() and t.a_mean.tolist() == [8.0]
    assert "| negotiated > wq | holds, 0.80 [0.60, 0.90] | - |" in markdown(
        t, claims({"a": (tmp_path / "a", "default"), "x": (tmp_path / "a", "elsewhere")}), {"a": "a", "x": "x"}
    )
    with pytest.raises(WlError, match="one title a world"):
        write({"x": (str(tmp_path / "a"), "default")}, {}, str(tmp_path / "out"))
