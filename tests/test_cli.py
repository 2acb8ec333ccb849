"""Every command has help; `wl bench --json` has the shape the issues promise."""

import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from wlcli.cli import app

runner = CliRunner()


COMMANDS = [
    "bench",
    "evaluate",
    "train",
    "methods",
    "evolve",
    "compare",
    "watch",
    "tune",
    "map",
    "curve",
    "runs",
    "peer",
    "problem",
]


def test_the_list_of_commands_is_complete():
    assert sorted(c.name or c.callback.__name__ for c in app.registered_commands) == sorted(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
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
    assert all(row["steps_per_s"] > 0 and row["loop_steps_per_s"] > 0 for row in out["world"])
    assert out["methods"] == [] and out["replay"] == []
    assert out["houses"]["houses_per_s"] > 0 and out["houses"]["batch"] == 1800


def test_bench_threads_sets_the_threads_of_every_world_row():
    args = ["bench", "--json", "--batches", "8,600", "--repeats", "1", "--budget", "1000", "--no-methods"]
    default = json.loads(runner.invoke(app, args).stdout)
    assert [row["threads"] for row in default["world"]] == [1, min(2, os.cpu_count() or 1)]
    result = runner.invoke(app, [*args, "--threads", "3"])
    assert result.exit_code == 0, result.output
    assert [row["threads"] for row in json.loads(result.stdout)["world"]] == [3, 3]
    bad = runner.invoke(app, [*args, "--threads", "0"])
    assert bad.exit_code == 2 and "--threads" in bad.output


def test_bench_replay_rows_count_real_updates():
    from wlcli.experiment.bench import bench_replay

    small = (("q", "compiled (cpu)", 10, "relu", 2, 100), ("w", "compiled (cpu)", 20, "tanh", 2, 100))
    rows = bench_replay(repeats=1, cases=small + (("q", "torch reference", 10, "relu", 1, 20),))
    assert [(r.chain, r.impl, r.hidden) for r in rows] == [
        ("q", "compiled (cpu)", 10),
        ("w", "compiled (cpu)", 20),
        ("q", "torch reference", 10),
    ]
    assert all(r.updates_per_s > 0 for r in rows)


def test_bench_generation_times_a_real_generation_by_stage():
    from wlcli.experiment.bench import bench_generation

    row = bench_generation("recipes/found/wq.toml", population=3)
    assert row.method == "wq" and row.population == 3 and row.seconds > 0
    assert row.stages["scoring"] > 0 and row.stages["learning: tabular Q and W phases"] > 0
    assert sum(row.stages.values()) <= row.seconds * 1.01  # exclusive stages cannot add up to more


def test_bench_generation_names_the_allowed_recipes():
    result = runner.invoke(app, ["bench", "--generation", "no-such-method"])
    assert result.exit_code == 2
    assert "no such recipe" in result.output and "w-learning-full" in result.output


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


RECIPES = sorted(  # worlds: test_worlds; map grids: test_map; issue 24's: below; found strengths: test_method_lookup
    str(p) for p in Path("recipes").rglob("*.toml") if p.parent.name not in ("worlds", "map", "further", "strengths")
)


def test_the_further_work_world_and_its_grid_load():
    from wlcli.experiment.worldmap import load_grid
    from wlcli.recipe import load_world

    world = load_world("recipes/further/opportunity-base.toml").config
    assert world.p_dirt == 0.9 and world.p_enter == 0.08
    grid = load_grid("recipes/further/opportunity.toml")
    assert len(grid.cells()) == 1 and grid.methods == ("hand-coded", "wq", "w-learning", "negotiated")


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
            "--repeats",
            "2",
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["steps"] == 300 and len(out["scores"]) == 2


def _recipe(tmp_path, body: str) -> str:
    path = tmp_path / "r.toml"
    path.write_text('method = "wq"\n' + body)
    return str(path)


@pytest.mark.parametrize(
    "body, message",
    [
        ("[search]\npopulation = 1\n", "[search]: --population 1 is out of range"),
        ("[search]\nshare_q = 1\n", "[search]: share_q = 1 has the wrong type: expected true or false"),
        ("[search]\ncolour = 3\n", "[search]: unknown key 'colour'"),
        ("[learn]\nactivation = 3\n", "[learn]: activation = 3 has the wrong type: expected a string"),
    ],
)
def test_bad_recipe_search_and_learn_values_name_file_and_key(tmp_path, body, message):
    result = runner.invoke(app, ["evaluate", "--recipe", _recipe(tmp_path, body), "--scale", "quick"])
    assert result.exit_code == 2 and message in result.output and "r.toml" in result.output


def test_evolve_takes_its_search_settings_from_the_recipe(tmp_path):
    recipe = _recipe(tmp_path, "[search]\npopulation = 3\ngenerations = 1\nshare_q = true\nfitness_repeats = 2\n")
    tiny = ["--set", "learn.q_steps=500", "--set", "evaluate.steps=100", "--set", "evaluate.houses=2"]
    out = tmp_path / "run"
    result = runner.invoke(app, ["evolve", "--recipe", recipe, "--scale", "paper", "--out", str(out), *tiny])
    assert result.exit_code == 0, result.output
    ga = json.loads((out / "checkpoint.json").read_text())["ga"]
    assert (ga["population"], ga["generations"], ga["share_q"], ga["fitness_repeats"]) == (3, 1, True, 2)
    saved = json.loads((out / "config.json").read_text())
    assert saved["learn"]["q_steps"] == 500 and saved["evaluate"]["houses"] == 2  # --set, saved resolved
    # an option beats the recipe; --scale quick keeps its tiny search whatever the recipe says
    out2 = tmp_path / "run2"
    args = ["evolve", "--recipe", recipe, "--scale", "quick", "--out", str(out2), "--no-share-q", "--generations", "1"]
    assert runner.invoke(app, args).exit_code == 0
    ga = json.loads((out2 / "checkpoint.json").read_text())["ga"]
    assert (ga["population"], ga["share_q"]) == (10, False)


@pytest.mark.parametrize(
    "command",
    [["evaluate", "-m", "wq"], ["train", "-m", "wq"], ["evolve", "-m", "wq"], ["watch", "-m", "wq"], ["compare"]],
)
def test_a_negative_seed_is_one_line_and_exit_2(command, tmp_path):
    result = runner.invoke(app, [*command, "--seed", "-1", "--scale", "quick"])
    assert result.exit_code == 2
    assert result.output.strip() == "error: --seed -1 is out of range: allowed is 0 or more"


def test_the_command_line_loads_no_numba_torch_pandas_or_gymnasium_until_a_command_needs_them():
    """`wl --help` and `wl methods` stay fast: the engine, the nets, the tables and Gymnasium load lazily."""
    import subprocess
    import sys

    code = (
        "import sys; from wlcli.cli import app; from typer.testing import CliRunner; "
        "r = CliRunner().invoke(app, ['methods']); assert r.exit_code == 0, r.output; "
        "print(sorted(m for m in ('numba', 'torch', 'pandas', 'matplotlib', 'gymnasium') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("order", ["wlcli first", "gymnasium first"])
def test_the_env_is_registered_whichever_of_wlcli_and_gymnasium_is_imported_first(order):
    import subprocess
    import sys

    first, second = ("import wlcli", "import gymnasium as gym")[:: 1 if order == "wlcli first" else -1]
    imports = f"{first}; {second}"
    code = f"{imports}; env = gym.make('wl/HouseRobot-v0'); print(env.reset(seed=1)[0].shape)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(8,)"
