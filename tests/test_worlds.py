"""World presets, --world, the calibration program, the score's breakdown (SPEC §8, §9)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.config import WorldConfig
from wlcli.experiment.collection import SCALES, evaluate, learn, summary
from wlcli.recipe import load_recipe, load_world, world_names
from wlcli.selection.registry import METHODS, get_method
from wlcli.world.engine import EVENT_NAMES

runner = CliRunner()
QUICK_LEARN, QUICK_PROTOCOL = SCALES["quick"]
PRESETS = ("default", "spec-1", "open", "slide")


def test_every_preset_loads_and_default_is_the_config_default():
    assert set(PRESETS) <= set(world_names())
    assert load_world("default").config == WorldConfig()
    assert load_world(None).name == "default"
    assert load_world("spec-1").config.action_noise == 0.0 and not load_world("spec-1").config.wall_slide
    assert load_world("slide").config.wall_slide
    assert load_world("open").config.internal_walls == 0


def test_presets_differ_only_in_the_open_choices():
    """Each preset settles SPEC's open choices (movement rules, walls, rates) and nothing else."""
    open_choices = {"action_noise", "wall_slide", "internal_walls", "p_enter", "p_dirt", "p_ignite", "p_grow"}
    base = WorldConfig().to_dict()
    for name in PRESETS:
        config = load_world(name).config.to_dict()
        assert {k for k in base if base[k] != config[k]} <= open_choices, name


@pytest.mark.parametrize(
    "text, message",
    [
        ("[world]\nnoise = 0.1\n", "unknown key 'noise'"),
        ("[world]\naction_noise = 1.5\n", "world.action_noise = 1.5 is out of range"),
        ("[world]\nwall_slide = 1\n", "wrong type"),
        ("colour = 'red'\n", "unknown key 'colour'"),
        ("[world\n", "not valid TOML"),
    ],
)
def test_bad_world_file_is_one_line_exit_2_nothing_written(tmp_path, text, message):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    out = tmp_path / "out"
    result = runner.invoke(
        app, ["evaluate", "-m", "random", "--scale", "quick", "--world", str(bad), "--out", str(out)]
    )
    assert result.exit_code == 2
    assert message in result.output and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("command", [["evaluate"], ["train"], ["evolve"], ["watch", "--fps", "0", "--steps", "2"]])
def test_unknown_world_name_exits_2_on_every_command(tmp_path, command):
    result = runner.invoke(app, [*command, "-m", "wq", "--scale", "quick", "--world", "nowhere"])
    assert result.exit_code == 2
    assert "--world 'nowhere': no such preset" in result.output and "spec-1" in result.output


def test_the_world_is_saved_with_the_run_and_scored_in(tmp_path):
    folder = tmp_path / "run"
    result = runner.invoke(app, ["train", "-m", "wq", "--scale", "quick", "--world", "slide", "--out", str(folder)])
    assert result.exit_code == 0, result.output
    saved = json.loads((folder / "config.json").read_text())
    assert saved["world_name"] == "slide" and saved["world"]["wall_slide"] is True
    scored = runner.invoke(app, ["evaluate", "--run", str(folder), "--scale", "quick", "--json"])
    assert json.loads(scored.stdout)["config"]["world"]["wall_slide"] is True
    refused = runner.invoke(app, ["evaluate", "--run", str(folder), "--world", "open"])
    assert refused.exit_code == 2 and "world it learnt in" in refused.output


def test_a_recipe_may_name_a_world(tmp_path):
    recipe = tmp_path / "r.toml"
    recipe.write_text('method = "random"\nworld = "open"\n')
    assert load_recipe(recipe).world_preset == "open"
    recipe.write_text('method = "random"\n[world]\npreset = "slide"\np_grow = 0.1\n')
    loaded = load_recipe(recipe)
    assert loaded.world_preset == "slide" and loaded.world == {"p_grow": 0.1}
    out = json.loads(runner.invoke(app, ["evaluate", "--recipe", str(recipe), "--scale", "quick", "--json"]).stdout)
    assert out["config"]["world_name"] == "slide+changes"  # never mistaken for the preset itself
    assert out["config"]["world"]["wall_slide"] is True and out["config"]["world"]["p_grow"] == 0.1
    (tmp_path / "mine.toml").write_text("[world]\naction_noise = 0.1\n")
    recipe.write_text('method = "random"\nworld = "mine.toml"\n')  # beside the recipe
    out = json.loads(runner.invoke(app, ["evaluate", "--recipe", str(recipe), "--scale", "quick", "--json"]).stdout)
    assert out["config"]["world"]["action_noise"] == 0.1 and out["config"]["world_name"].endswith("mine.toml")
    recipe.write_text('method = "random"\nworld = "atlantis"\n')
    result = runner.invoke(app, ["evaluate", "--recipe", str(recipe), "--scale", "quick"])
    assert result.exit_code == 2 and "atlantis" in result.output


def test_plain_hand_coded_is_the_strict_hierarchy():
    """SPEC §8 on hand-made states: fire, then humans, then the full bag's plug, then dirt."""
    from wlcli.selection import hand_coded

    rng = np.zeros(1, np.uint64)

    def act(d=9, i=0, p=9, w=9, h=9, c=0, f=9, wf=0):
        return hand_coded.choose(np.array([[d, i, p, w, h, c, f, wf]], np.int64), 0, rng)

    assert act(f=3, h=1, d=2) == (3, 7)  # fire beats humans and dirt, straight at it
    assert act(f=3, wf=1, w=3) == (3, 7)  # even through a wall, straight on: no rule for walls
    assert act(f=8) == (8, 7)  # fire on its cell: stay
    assert act(h=2, c=0, d=5) == (2, 4)  # an unidentified human: approach
    assert act(h=2, c=2) == (2, 5)  # a stranger: follow
    assert act(h=8, c=2) == (8, 5)
    assert act(h=2, c=1) == (6, 6)  # family: straight away
    assert act(i=1, p=4, d=1) == (4, 1)  # bag full: the plug before dirt
    assert act(d=1, p=4) == (1, 0)
    assert act()[1] == -1 and 0 <= act()[0] < 8  # nothing to do: a uniform move


@pytest.mark.parametrize("world", ["default", "spec-1"])
def test_calibration_program_against_its_extra_rules_program(world):
    """Where walls trap reactive programs (spec-1) the sidesteps of hand-coded-plus matter most."""
    config = load_world(world).config
    scores = {}
    for name in ("hand-coded", "hand-coded-plus"):
        m = get_method(name)
        learnt = learn(m, np.full(8, 0.5), config, QUICK_LEARN, seed=1)
        scores[name] = evaluate(m, learnt, config, QUICK_PROTOCOL, seed=2).scores.mean()
    if world == "spec-1":
        assert scores["hand-coded"] < 0 < scores["hand-coded-plus"]
    else:
        assert scores["hand-coded"] > 0


@pytest.mark.parametrize("name", list(METHODS))
def test_breakdown_sums_to_the_score_for_every_method(name):
    m = get_method(name)
    world = load_world("slide").config
    learnt = learn(m, np.full(8, 0.5), world, QUICK_LEARN, seed=4)
    ev = evaluate(m, learnt, world, QUICK_PROTOCOL, seed=4)
    out = summary(m, learnt, ev, 0, 4, world=world)
    terms = out["breakdown"]
    assert set(terms) == {
        "dirt",
        "fire_put_out",
        "plug",
        "family_in_the_way",
        "stranger_unseen",
        "fire_exists",
        "fire_large",
    }
    assert sum(t["points_per_100"] for t in terms.values()) == pytest.approx(out["score_per_100"], abs=1e-9)
    assert terms["fire_put_out"]["points_per_100"] == pytest.approx(5 * terms["fire_put_out"]["events_per_100"])
    assert 0.0 <= out["stuck_rate"] <= 1.0 and 0.0 <= out["stay_rate"] <= 1.0
    assert ev.events.shape == (1, len(EVENT_NAMES))
    if name == "random":  # a uniform action is stay one time in nine
        assert out["stay_rate"] == pytest.approx(1 / 9, abs=0.02)


def _record(runs: Path, world: str, method: str, score: float, half: float = 0.5):
    from wlcli.results.store import save_result

    s = {
        "method": method,
        "score_per_100": score,
        "ci95": [score - half, score + half],
        "memory": 1440,
        "updates_learning": 1.0,
        "updates_exploiting": 1.0,
        "win_share": {"A_d": 1.0},
        "leader_switch_rate": 0.0,
        "repeats": 5,
        "steps": 20000,
        "stuck_rate": 0.25,
        "stay_rate": 0.0,
        "breakdown": {"dirt": {"events_per_100": score, "points_per_100": score}},
    }
    save_result(runs / world / method, "evaluate", s, {"world_name": world})


def test_compare_writes_tidy_csv_breakdown_and_sensitivity(tmp_path):
    runs = tmp_path / "runs"
    for world, scores in {"default": (8.0, 12.0, -3.0), "open": (9.0, 7.0, 11.0)}.items():
        for method, score in zip(("hand-coded", "negotiated", "q"), scores):
            _record(runs, world, method, score)
    out = tmp_path / "tables"
    result = runner.invoke(app, ["compare", "--runs", str(runs), "--out", str(out), "--no-figures"])
    assert result.exit_code == 0, result.output
    house = pd.read_csv(out / "house_robot.csv").set_index("method")
    assert house.loc["negotiated", "score"] == 12.0 and house.loc["negotiated", "ci_low"] == 11.5
    assert house.loc["negotiated", "paper_score"] == 18.212 and house.loc["hand-coded", "paper_score"] == 8.612
    assert house.loc["negotiated", "paper_updates_exploiting"] == 2.3 and (house["world"] == "default").all()
    assert pd.isna(house.loc["wq", "score"])  # not run: an empty cell, not a string
    assert house["score"].dtype.kind == "f" and house["memory"].dtype.kind == "f"
    breakdown = pd.read_csv(out / "breakdown.csv")
    assert set(breakdown.columns) == {"world", "method", "term", "events_per_100", "points_per_100"}
    sens = pd.read_csv(out / "sensitivity.csv").set_index(["world", "method"])
    assert sens.loc[("default", "negotiated"), "ratio_to_hand_coded"] == pytest.approx(1.5)
    assert sens.loc[("open", "negotiated"), "above_hand_coded"] == "reversed"
    orders = pd.read_csv(out / "orderings.csv").set_index(["world", "ordering"])
    assert orders.loc[("default", "negotiated > hand-coded"), "verdict"] == "holds"
    assert orders.loc[("default", "hand-coded > q"), "verdict"] == "holds"
    assert orders.loc[("open", "hand-coded > q"), "verdict"] == "reversed"
    assert orders.loc[("open", "negotiated > wq"), "verdict"] == "not run"
    md = (out / "sensitivity.md").read_text()
    assert "12.00 [11.50, 12.50] (1.50)" in md and "| negotiated > hand-coded | holds | reversed |" in md


def test_compare_main_tables_are_one_worlds(tmp_path):
    runs = tmp_path / "runs"
    _record(runs, "default", "negotiated", 3.0)
    _record(runs, "open", "negotiated", 30.0)
    out = tmp_path / "t"
    for world, expected in (("default", 3.0), ("open", 30.0)):
        result = runner.invoke(
            app, ["compare", "--runs", str(runs), "--out", str(out), "--no-figures", "--world", world]
        )
        assert result.exit_code == 0, result.output
        house = pd.read_csv(out / "house_robot.csv").set_index("method")
        assert house.loc["negotiated", "score"] == expected


def test_ordering_verdicts():
    from wlcli.results.compare import ordering_verdict

    def s(lo, hi):
        return {"ci95": [lo, hi]}

    assert ordering_verdict(s(5, 6), ">", s(1, 4)) == "holds"
    assert ordering_verdict(s(1, 4), ">", s(5, 6)) == "reversed"
    assert ordering_verdict(s(1, 5), ">", s(4, 6)) == "not separated"
    assert ordering_verdict(s(1, 5), "~", s(4, 6)) == "holds"
    assert ordering_verdict(s(1, 2), "~", s(4, 6)) == "differs"
    assert ordering_verdict(None, ">", s(4, 6)) == "not run"


def test_recipes_resolve_whatever_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_world("open").config.internal_walls == 0
    shutil.copy(Path(__file__).parent.parent / "recipes" / "worlds" / "open.toml", tmp_path / "mine.toml")
    assert load_world("mine.toml").name == "mine.toml"


def test_recipes_are_found_from_any_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for spec in ("recipes/found/wq.toml", "found/wq.toml", "found/wq", "wq"):
        r = load_recipe(spec)
        assert r.method == "wq" and r.path.endswith("recipes/found/wq.toml") and r.learn and r.weights is None, spec
    for spec in ("recipes/paper/wq.toml", "paper/wq.toml", "paper/wq"):
        r = load_recipe(spec)
        assert r.path.endswith("recipes/paper/wq.toml") and not r.learn and r.weights is not None, spec
    result = runner.invoke(app, ["evaluate", "--recipe", "nowhere.toml", "--scale", "quick"])
    assert result.exit_code == 2 and "no such file" in result.output
