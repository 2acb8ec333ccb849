"""`--method M` means one thing wherever wl runs: its strengths come from the shipped recipes
(recipes/found/strengths/WORLD.toml), never from results/ or a ./runs of the working folder."""

from __future__ import annotations

import contextlib
import json
import tomllib
from pathlib import Path

from wlcli.cli import main
from wlcli.experiment import known

REPO = Path(__file__).resolve().parent.parent


def _evaluate(cwd: Path, capsys) -> dict:
    with contextlib.chdir(cwd):
        try:
            main(["evaluate", "--method", "wq", "--scale", "quick", "--json"])
        except SystemExit as exit_:
            assert exit_.code in (0, None), capsys.readouterr().err
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_same_strengths_and_score_from_any_folder(tmp_path, capsys):
    decoy = tmp_path / "with-runs"
    (decoy / "runs" / "evolve-wq").mkdir(parents=True)
    fake = json.loads((REPO / "results" / "runs" / "evolve-wq" / "result.json").read_text())
    fake["summary"]["weights"] = {k: 0.5 for k in fake["summary"]["weights"]}  # another collection
    (decoy / "runs" / "evolve-wq" / "result.json").write_text(json.dumps(fake))
    (tmp_path / "empty").mkdir()
    outs = [_evaluate(folder, capsys) for folder in (REPO, decoy, tmp_path / "empty")]
    shipped = tomllib.loads((REPO / "recipes" / "found" / "strengths" / "default.toml").read_text())["wq"]
    for out in outs:
        assert out["weights"] == {k: shipped[k] for k in known.AGENT_ORDER}
        assert out["score_per_100"] == outs[0]["score_per_100"]


def test_found_strengths_match_the_committed_searches():
    """recipes/found/strengths/default.toml is what `wl compare --found` makes of results/runs."""
    found = tomllib.loads((REPO / "recipes" / "found" / "strengths" / "default.toml").read_text())
    for method, table in found.items():
        record = json.loads((REPO / table["source"] / "result.json").read_text())
        assert record["method"] == method and record["kind"] == "evolve"
        assert [table[k] for k in known.AGENT_ORDER] == [record["summary"]["weights"][k] for k in known.AGENT_ORDER]


def test_found_text_round_trips_exactly():
    weights = {k: v for k, v in zip(known.AGENT_ORDER, (0.1, 0.2, 1 / 3, 1.0, 0.01, 0.99, 0.5, 0.07))}
    text = known.found_text("default", {"wq": (weights, "results/runs/evolve-wq")})
    table = tomllib.loads(text)["wq"]
    assert [table[k] for k in known.AGENT_ORDER] == list(weights.values())
    assert table["source"] == "results/runs/evolve-wq"
    assert known.found_file("results/map/cells/x/world.toml") is None
    assert known.found_file("default+changes") is None
