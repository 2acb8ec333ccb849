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

import wlcli

ROOT = Path(wlcli.__file__).resolve().parent.parent
"""The source checkout (its recipes/ and results/)."""
UNTUNED = "LearnConfig's defaults (untuned)"


def short(path) -> str:
    """A path inside the checkout, relative to it (as the README and the tables name files)."""
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def method_recipe_file(name: str) -> Path | None:
    """recipes/found/NAME.toml (the method as we run it), where the checkout ships one."""
    path = ROOT / "recipes" / "found" / f"{name}.toml"
    return path if path.is_file() else None


def paper_recipe_file(name: str) -> Path | None:
    """recipes/paper/NAME.toml (the paper's configuration of the method), where the checkout ships one."""
    path = ROOT / "recipes" / "paper" / f"{name}.toml"
    return path if path.is_file() else None


def settings_source(name: str) -> str:
    """Where `--method NAME` takes its learning settings from: its recipe's [learn], or the defaults."""
    path = method_recipe_file(name)
    if path is not None and "learn" in tomllib.loads(path.read_text()):
        return f"{short(path)} [learn]"
    return UNTUNED


def found_collection(method: str, world_name: str) -> tuple[list[float], str] | None:
    """The strengths [8] the committed search of `method` found in world `world_name` and where:
    results/runs (the default world), results/sensitivity/NAME (a preset), or the runs beside a map
    cell's world file. None when no such search is there."""
    from wlcli.results.records import load_records

    results = ROOT / "results"
    candidates = [results / "runs", results / "sensitivity" / world_name]
    if world_name.endswith(".toml") or "/" in world_name:  # a world file (a map cell's): the runs beside it
        candidates.append(Path(world_name).resolve().parent / "runs")
    roots = [c for c in candidates if c.is_dir()]
    if not roots:
        return None
    rec = load_records(roots, world_name).records.get(method)
    if rec is None or rec.get("kind") != "evolve":
        return None
    weights = rec["summary"]["weights"]  # written in the agents' order, d p c w u s m f
    where = f"the collection the committed search found ({short(rec['_folder'])}, world {world_name})"
    return [float(v) for v in weights.values()], where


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
