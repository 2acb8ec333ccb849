"""What the project knows best of a method (issue 20), found without loading the engine: the
collection its committed search found in a world, and which recipe's settings it learns with.

    weights, where = found_collection("wq", "default")    # or None
    where = settings_source("wq")                         # "recipes/found/wq.toml [learn]"

`wlcli.experiment.plan.resolve` uses both for `--method M`; `wl methods` prints them. Only json,
tomllib and paths here, so `wl methods` stays as light as `wl --help`.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from wlcli.paths import CHECKOUT as ROOT
from wlcli.paths import recipes_dir

AGENT_ORDER = ("d", "p", "c", "w", "u", "s", "m", "f")
"""The agents' keys in the order of a strengths vector (wlcli.agents.collection.AGENT_KEYS, not
imported here so that this module stays light)."""
FOUND = "found/strengths"
"""Under the recipes: WORLD.toml, the strengths each committed search found in world WORLD."""
UNTUNED = "LearnConfig's defaults (untuned)"


def short(path) -> str:
    """A path inside the checkout, relative to it (as the README and the tables name files)."""
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def method_recipe_file(name: str) -> Path | None:
    """recipes/found/NAME.toml (the method as we run it), where the checkout ships one."""
    path = recipes_dir() / "found" / f"{name}.toml"
    return path if path.is_file() else None


def paper_recipe_file(name: str) -> Path | None:
    """recipes/paper/NAME.toml (the paper's configuration of the method), where the checkout ships one."""
    path = recipes_dir() / "paper" / f"{name}.toml"
    return path if path.is_file() else None


def settings_source(name: str) -> str:
    """Where `--method NAME` takes its learning settings from: its recipe's [learn], or the defaults."""
    path = method_recipe_file(name)
    if path is not None and "learn" in tomllib.loads(path.read_text()):
        return f"{short(path)} [learn]"
    return UNTUNED


def found_file(world_name: str) -> Path | None:
    """recipes/found/strengths/WORLD.toml for a world preset's name; None for a world file or a
    world changed by --set (no committed search is of those)."""
    if not world_name or "/" in world_name or world_name.endswith(".toml") or "+" in world_name:
        return None
    return recipes_dir() / FOUND / f"{world_name}.toml"


def found_collection(method: str, world_name: str) -> tuple[list[float], str] | None:
    """The strengths [8] (agents' order d p c w u s m f) the committed search of `method` found in
    world `world_name`, and where: recipes/found/strengths/WORLD.toml [METHOD], which `wl compare
    --found` writes from the searches' records. None where that file has no such table. Read from
    the shipped recipes only, never from results/ nor the working folder."""
    path = found_file(world_name)
    if path is None or not path.is_file():
        return None
    table = tomllib.loads(path.read_text()).get(method)
    if not isinstance(table, dict):
        return None
    weights = [float(table[k]) for k in AGENT_ORDER]
    where = f"the collection the committed search found ({short(path)} [{method}], from {table.get('source', '?')})"
    return weights, where


def found_text(world_name: str, searches: dict[str, tuple[dict, str]]) -> str:
    """The text of recipes/found/strengths/WORLD.toml: {method: ({agent key: strength}, source)}."""
    lines = [
        f"# The strengths each committed search found in world {world_name}: what `--method M` uses there",
        "# when no strengths are given. Written by `wl compare --found` from the searches' records (the",
        "# source of each); edit by re-running the search, not by hand.",
    ]
    for method in sorted(searches):
        weights, source = searches[method]
        lines += ["", f"[{method}]"]
        lines += [f"{k} = {float(weights[k])!r}" for k in AGENT_ORDER]
        lines.append(f"source = {source!r}".replace("'", '"'))
    return "\n".join(lines) + "\n"


def weights_source(method: str, searched: bool, world_name: str) -> str:
    """Where `--method NAME` takes its strengths from in `world_name` (without --weights)."""
    if not searched:
        return "n/applicable"
    found = found_collection(method, world_name)
    if found is not None:
        return found[1]
    path = paper_recipe_file(method)
    why = f"no search of {method} in world {world_name} is committed"
    if path is not None and "weights" in tomllib.loads(path.read_text()):
        return f"the paper's collection ({short(path)} [weights]): {why}"
    return f"all 1: {why}"
