"""The switch probe's table across worlds (wlcli/results/probetables.py, issue 37): read from the probes'
and the runs' records, each world's switches per seed, their means and the world's plain program."""

from __future__ import annotations

import json

import pytest

from wlcli.errors import WlError
from wlcli.results.probetables import SWITCHES, switch_markdown, switch_table, write


def _probe(folder, seed, scores):
    (folder / f"seed-{seed}").mkdir(parents=True)
    rows = [{"switch": name, "score": s} for name, s in zip(SWITCHES, scores, strict=True)]
    (folder / f"seed-{seed}" / "switch.json").write_text(json.dumps({"seed": seed, "rows": rows}))


def _program(runs, k, score):
    (runs / f"run-{k:02d}" / "hand-coded").mkdir(parents=True)
    (runs / f"run-{k:02d}" / "hand-coded" / "result.json").write_text(json.dumps({"summary": {"score_per_100": score}}))


def test_the_table_gives_each_worlds_switches_and_its_program(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    _probe(a, 1, [1.0, 4.0, 4.0, 3.0])
    _probe(a, 2, [2.0, 6.0, 5.0, 1.0])
    _probe(b, 1, [7.0, 9.5, 9.0, 8.0])
    _program(tmp_path / "runs-a", 1, 8.0)
    _program(tmp_path / "runs-a", 2, 9.0)
    t = switch_table({"a": a, "b": b}, {"a": tmp_path / "runs-a", "b": tmp_path / "none"})
    assert len(t) == 12
    fixed = t[(t.world == "a") & (t.switch == "the fixed switch")]
    assert fixed.score.tolist() == [4.0, 6.0] and fixed.program.iloc[0] == 8.5 and fixed.program_runs.iloc[0] == 2
    assert t[t.world == "b"].program_runs.iloc[0] == 0
    md = switch_markdown(t)
    assert "| the fixed switch | 4.00 | 6.00 | 5.00 |" in md  # seed 1, seed 2, their mean
    assert "8.50 (mean of 2 runs)" in md and "no runs yet" in md
    paths = write({"a": str(a)}, {"a": str(tmp_path / "runs-a")}, str(tmp_path / "tables"))
    assert [p.name for p in paths] == ["probe_switch.csv", "probe_switch.md"] and all(p.is_file() for p in paths)


def test_no_records_is_one_clear_error(tmp_path):
    with pytest.raises(WlError, match="no switch probe records"):
        switch_table({"a": tmp_path / "empty"}, {})
