"""`--method M` is M as this project knows it best (issue 20): its recipe's tuned settings and the
collection the committed search found; the paper's collection and the untuned defaults one flag away."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.experiment.plan import resolve
from wlcli.learning import LearnConfig
from wlcli.recipe import load_recipe
from wlcli.selection.registry import METHODS

runner = CliRunner()
RUNS = Path("results/runs")
SEARCHED = [m for m in METHODS if METHODS[m].searched]
TRAINED = ["q", "hierarchical", "q-table", "agent-hierarchy"]


def _record(folder: str) -> dict:
    return json.loads((RUNS / folder / "result.json").read_text())


def _same_learning(plan, saved: dict) -> bool:
    """The plan learns as the record did: every setting it saved, and any added since at its default."""
    mine, bare = asdict(plan.learn), asdict(LearnConfig())
    return all(mine[k] == saved.get(k, bare[k]) for k in mine) and set(saved) <= set(mine)


@pytest.mark.parametrize("name", SEARCHED)
def test_a_searched_method_resolves_to_its_row_of_make_reproduce(name):
    rec = _record(f"evolve-{name}")
    plan = resolve(name, seed=1, scale="paper")
    weights = np.array(list(rec["summary"]["weights"].values()))
    assert np.array_equal(plan.weights, weights), name
    assert _same_learning(plan, rec["config"]["learn"])
    assert f"results/runs/evolve-{name}" in plan.weights_from and "[learn]" in plan.learn_from


@pytest.mark.parametrize("name", TRAINED)
def test_a_trained_method_resolves_to_the_settings_of_its_row(name):
    rec = _record(name)
    assert _same_learning(resolve(name, seed=1, scale="paper"), rec["config"]["learn"])


def test_the_papers_collection_and_the_defaults_are_one_flag_away():
    paper = resolve("wq", weights="paper", seed=1, scale="paper")
    assert np.array_equal(paper.weights, load_recipe("paper/wq").weights) and "paper's collection" in paper.weights_from
    assert "recipes/paper/wq.toml [weights]" in paper.weights_from
    # the paper's numbers, written here rather than read from the file under test (its §6 table)
    assert np.allclose(paper.weights, [0.93, 0.41, 0.41, 0.80, 0.80, 0.14, 0.08, 1.00])
    bare = resolve("wq", seed=1, scale="paper", defaults=True)
    assert np.array_equal(bare.weights, np.ones(8)) and bare.learn == LearnConfig()
    assert "untuned" in bare.learn_from
    result = runner.invoke(app, ["evaluate", "-m", "q", "--weights", "paper", "--scale", "quick"])
    assert result.exit_code == 2 and "no collection of the paper's" in result.output


def test_a_world_without_a_committed_search_falls_back_to_the_papers_collection():
    plan = resolve("negotiated", seed=1, scale="paper", sets=["world.p_dirt=0.5"])
    assert plan.world_name == "default+changes"
    assert np.array_equal(plan.weights, load_recipe("paper/negotiated").weights)
    assert "no search of negotiated in world default+changes" in plan.weights_from
    assert "recipes/paper/negotiated.toml [weights]" in plan.weights_from


@pytest.mark.parametrize("recipe_set", ["paper", "found"])
def test_a_recipe_of_either_set_loads_and_its_run_names_it(tmp_path, recipe_set):
    out = tmp_path / recipe_set
    args = ["evaluate", "--recipe", f"{recipe_set}/wq", "--scale", "quick", "--repeats", "2", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    config = json.loads((out / "result.json").read_text())["config"]
    # named relative to the checkout, so that a record reads the same from any clone
    assert config["recipe"] == f"recipes/{recipe_set}/wq.toml"
    if recipe_set == "paper":  # the paper's collection and LearnConfig's (the paper's) sizes, nothing tuned
        assert config["weights_from"].startswith("recipes/paper/wq.toml [weights]")
        assert config["learn"]["alpha"] == LearnConfig().alpha
    else:  # the tuned settings and the committed search's collection
        assert config["learn"]["alpha"] == load_recipe("wq").learn["alpha"]
        assert "results/runs/evolve-wq" in config["weights_from"]


def test_evolve_by_name_searches_with_the_recipes_settings(tmp_path):
    out = tmp_path / "run"
    args = ["evolve", "-m", "negotiated", "--scale", "quick", "--population", "3", "--generations", "1"]
    result = runner.invoke(app, [*args, "--finalists", "0", "--out", str(out)])
    assert result.exit_code == 0, result.output
    config = json.loads((out / "config.json").read_text())
    own = load_recipe("negotiated")
    assert config["learn"]["alpha"] == own.learn["alpha"] and config["learn"]["q_init"] == own.learn["q_init"]
    assert config["ga"]["share_q"] == own.search["share_q"] and config["recipe"].endswith("negotiated.toml")
    assert "[learn]" in config["learn_from"]
    saved = json.loads((out / "result.json").read_text())
    assert saved["method"] == "negotiated"


def test_a_run_names_where_its_strengths_and_settings_came_from(tmp_path):
    result = runner.invoke(app, ["evaluate", "-m", "wq", "--scale", "quick", "--repeats", "2", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "strengths: the collection the committed search found (recipes/found/strengths/default.toml [wq]" in (
        " ".join(result.output.split())
    )
    config = json.loads((tmp_path / "result.json").read_text())["config"]
    assert "results/runs/evolve-wq" in config["weights_from"] and config["learn_from"].endswith("[learn]")
