"""`wl compare` on a fixture of small result records: the tables, cell by cell."""

from __future__ import annotations

import json

import pandas as pd
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.results import compare as core
from wlcli.results.store import save_result

runner = CliRunner()


def summary(method, score, low, high, memory=1440, learn=1.0, exploit=1.0, **extra):
    return {
        "method": method,
        "score_per_100": score,
        "ci95": [low, high],
        "memory": memory,
        "updates_learning": learn,
        "updates_exploiting": exploit,
        "repeats": 5,
        "steps": 20000,
        "win_share": {"A_d": 0.5, "A_f": 0.25},
        "leader_switch_rate": 0.125,
        **extra,
    }


def fixture(tmp_path):
    runs = tmp_path / "runs"
    save_result(runs / "wq", "evolve", summary("wq", 12.5, 11.0, 14.0), {}, search_best=15.25)
    neg = summary("negotiated", 16.0, 15.0, 17.0, exploit=2.3, competition_length={"1": 1, "2": 6, "3": 3})
    save_result(runs / "neg-old", "evaluate", summary("negotiated", 1.0, 0.0, 2.0), {})
    save_result(runs / "neg", "evaluate", neg, {})
    save_result(runs / "hand", "evaluate", summary("hand-coded", 8.5, 8.0, 9.0, memory=0, learn=0, exploit=0), {})
    (runs / "damaged").mkdir()
    (runs / "damaged" / "result.json").write_text("{not json")
    (runs / "old").mkdir()
    (runs / "old" / "result.json").write_text(
        json.dumps({"kind": "evaluate", "format": 0, "method": "wq", "summary": {}, "created": "9999"})
    )
    return runs


def test_house_robot_table_cell_by_cell(tmp_path):
    loaded = core.load_records(fixture(tmp_path))
    table = core.house_robot_table(loaded).set_index("method")
    wq = table.loc["W=Q"]
    assert wq["memory"] == 1440
    assert wq["updates L / E"] == "1.00 / 1.00"
    assert wq["best found"] == "15.250"
    assert wq["score [95% CI]"] == "12.500 [11.00, 14.00]"
    assert wq["from"] == "evolve, 5 x 20000 steps"
    assert (wq["paper memory"], wq["paper updates L / E"], wq["paper score"]) == (1440, "1 / 1", 15.313)
    neg = table.loc["Negotiated W-learning"]
    assert neg["score [95% CI]"] == "16.000 [15.00, 17.00]"  # the newer of the two records
    assert neg["updates L / E"] == "1.00 / 2.30" and neg["best found"] is None
    hand = table.loc["Hand-coded program (strict hierarchical)"]
    assert hand["memory"] == "n/applicable" and hand["paper score"] == 8.612
    assert table.loc["Max Collective Happiness"]["from"] == "not run"
    assert table.loc["Max Collective Happiness"]["paper score"] == "untested"
    q = table.loc["Q-learning (monolithic, neural)"]
    assert q["from"] == "not run" and q["paper score"] == 6.285
    assert table.loc["Hierarchical Q-learning"]["paper memory"] == "9,601,440 (*)"  # counts 8 switch outputs
    assert "5 agents" in " ".join(core.house_robot_notes())


def test_damaged_and_old_records_are_named_and_skipped(tmp_path):
    loaded = core.load_records(fixture(tmp_path))
    reasons = dict((folder.rsplit("/", 1)[-1], why) for folder, why in loaded.skipped)
    assert set(reasons) == {"damaged", "old"}
    assert "another version" in reasons["old"]
    assert loaded.records["wq"]["summary"]["score_per_100"] == 12.5  # the old wq record did not win


def test_competition_lengths_beside_the_paper(tmp_path):
    table = core.competition_table(core.load_records(fixture(tmp_path))).set_index("length")
    assert list(table.index) == list(range(1, 10))
    assert table.loc[2, "ours"] == 6 and table.loc[2, "ours share"] == 0.6
    assert table.loc[2, "paper"] == 27164 and table.loc[2, "paper share"] == round(27164 / 39944, 4)


def test_cli_writes_markdown_and_csv(tmp_path):
    runs = fixture(tmp_path)
    out = tmp_path / "tables"
    result = runner.invoke(app, ["compare", "--runs", str(runs), "--out", str(out), "--figures", str(tmp_path / "f")])
    assert result.exit_code == 0, result.output
    assert "skipped" in result.output
    for name in ("general", "house_robot", "breakdown", "winners", "competition_length"):
        assert (out / f"{name}.md").is_file() and (out / f"{name}.csv").is_file()
    csv = pd.read_csv(out / "house_robot.csv").set_index("method")  # tidy: ids, one number per cell
    assert (csv.loc["wq", "score"], csv.loc["wq", "ci_low"], csv.loc["wq", "ci_high"]) == (12.5, 11.0, 14.0)
    assert csv.loc["wq", "best_found"] == 15.25 and csv.loc["wq", "title"] == "W=Q"
    assert csv.loc["hand-coded-plus", "beyond_paper"]
    md = (out / "house_robot.md").read_text().splitlines()
    assert md[0].startswith("| method | memory |")
    assert len([line for line in md if line.startswith("|")]) == 2 + len(core.ROW_ORDER)
    assert md[-1].startswith("(*) Hierarchical Q-learning")
    winners = pd.read_csv(out / "winners.csv").set_index("method")
    assert winners.loc["wq", "A_d"] == 0.5 and winners.loc["wq", "leader switch rate"] == 0.125


def test_missing_runs_folder_exits_2(tmp_path):
    result = runner.invoke(app, ["compare", "--runs", str(tmp_path / "none")])
    assert result.exit_code == 2 and "no such folder" in result.output


def test_figures_go_beside_a_side_runs_tables_not_over_the_committed_ones(tmp_path, monkeypatch):
    runs = fixture(tmp_path)
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["compare", "--runs", str(runs), "--out", "side"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "side" / "figures").is_dir()
    assert any((tmp_path / "side" / "figures").glob("*.png"))
    assert not (tmp_path / "results" / "figures").exists()


def test_the_tuning_budget_stands_beside_each_learned_row(tmp_path):
    runs = fixture(tmp_path)
    rec_path = next(p for p in runs.rglob("result.json") if '"method": "wq"' in p.read_text())
    import json

    rec = json.loads(rec_path.read_text())
    rec.setdefault("config", {})["tune"] = {"trials": 30, "repeats": 3, "held_out": 20}
    rec_path.write_text(json.dumps(rec))
    loaded = core.load_records(runs)
    table = core.house_robot_table(loaded).set_index("method")
    assert table.loc["W=Q", "tuning"] == "30 x 3"
    tidy = core.house_robot_tidy(loaded).set_index("method")
    assert tidy.loc["wq", "tune_trials"] == 30 and tidy.loc["wq", "tune_repeats"] == 3
    assert table.loc["Hand-coded program (strict hierarchical)", "tuning"] in ("n/applicable", None)


def test_a_search_records_budget_is_read_from_its_folders_config(tmp_path):
    import json

    runs = fixture(tmp_path)
    rec_path = next(p for p in runs.rglob("result.json") if '"method": "wq"' in p.read_text())
    rec = json.loads(rec_path.read_text())
    rec.get("config", {}).pop("tune", None)
    rec_path.write_text(json.dumps(rec))
    (rec_path.parent / "config.json").write_text(json.dumps({"tune": {"trials": 12, "repeats": 2}}))
    table = core.house_robot_table(core.load_records(runs)).set_index("method")
    assert table.loc["W=Q", "tuning"] == "12 x 2"
