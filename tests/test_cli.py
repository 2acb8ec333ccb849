"""Every command has help; `wl bench --json` has the shape the issues promise."""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from wlcli.cli import app

runner = CliRunner()


@pytest.mark.parametrize("command", ["bench", "evaluate", "train", "methods"])
def test_every_command_has_help(command):
    result = runner.invoke(app, [command, "--help"])
    assert result.exit_code == 0
    assert "Usage" in result.output and len(result.output.splitlines()) > 4


def test_bench_json_shape():
    result = runner.invoke(
        app, ["bench", "--json", "--batches", "1,8", "--repeats", "1", "--budget", "1000", "--no-methods"]
    )
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert [row["batch"] for row in out["world"]] == [1, 8]
    assert all(row["steps_per_s"] > 0 for row in out["world"])
    assert out["methods"] == []


def test_bench_rejects_bad_batches():
    result = runner.invoke(app, ["bench", "--batches", "1,zero"])
    assert result.exit_code == 2
    assert "positive integers" in result.output


def test_methods_lists_the_registry():
    result = runner.invoke(app, ["methods"])
    assert result.exit_code == 0
    for name in ("negotiated", "wq", "w-learning", "hand-coded"):
        assert name in result.output


@pytest.mark.parametrize("command", ["evolve", "compare"])
def test_search_and_compare_have_help(command):
    result = runner.invoke(app, [command, "--help"])
    assert result.exit_code == 0 and "Usage" in result.output


RECIPES = sorted(str(p) for p in Path("recipes").rglob("*.toml"))


@pytest.mark.parametrize("recipe", RECIPES)
def test_every_recipe_loads_and_runs_at_a_tiny_scale(recipe):
    result = runner.invoke(
        app,
        [
            "evaluate",
            "--recipe",
            recipe,
            "--scale",
            "quick",
            "--steps",
            "300",
            "--houses",
            "3",
            "--seeds",
            "2",
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["steps"] == 300 and len(out["scores"]) == 2
