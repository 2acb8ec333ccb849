"""Recipes: one TOML file per experiment, validated when loaded.

    method = "negotiated"            # a name of wlcli.selection.registry.METHODS
    [weights]                        # the strengths r_i in (0, 1], all eight (searched methods)
    d = 0.87 ...
    world = "open"                   # a world preset (recipes/worlds/NAME.toml) or file; or, as a table,
    [world]    ...                   # WorldConfig fields to override (`preset = "open"` names the base)
    [learn]    ...                   # LearnConfig fields to override
    [evaluate] ...                   # Protocol fields to override
    [search]   ...                   # GAConfig fields for `wl evolve` (population, generations, share_q, ...);
                                     # used at --scale paper, while --scale quick always searches 10 x 3
    [tune]     ...                   # `wl tune`'s budget (trials, repeats, held_out), settings and the
                                     # source of the [learn] values it chose (docs/tune.md)
    [paper]                          # the paper's figures for this row (reported, never used)
    memory = 1440 ...

An unknown key, a value of the wrong type or out of range is reported with the file and key.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from wlcli.config import WorldConfig
from wlcli.errors import ConfigError, WlError
from wlcli.learning import LearnConfig, Protocol, strengths_from_mapping
from wlcli.paths import recipes_dir
from wlcli.selection.registry import get_method
from wlcli.settings import TUNE_KEYS, GAConfig, TuneConfig

TOP_KEYS = ("method", "description", "weights", "world", "learn", "evaluate", "search", "tune", "paper")
WORLD_FILE_KEYS = ("description", "world", "calibration")
DEFAULT_WORLD = "default"


def world_names() -> list[str]:
    """The names of the world presets, recipes/worlds/NAME.toml."""
    return sorted(p.stem for p in (recipes_dir() / "worlds").glob("*.toml"))


@dataclass(frozen=True)
class World:
    """A resolved world: its name (a preset's, or the file's path) and its config."""

    name: str
    config: WorldConfig
    description: str = ""
    calibration: dict = field(default_factory=dict)


def load_world(name_or_path: str | None) -> World:
    """A world preset by NAME (recipes/worlds/NAME.toml) or a world FILE; None is the default preset.

    A world file holds `description`, a `[world]` table of WorldConfig fields (over the
    defaults) and a `[calibration]` table that is reported, never read. Unknown keys and values
    out of range are one WlError naming the file and the key.
    """
    if name_or_path is not None and not str(name_or_path).strip():
        raise WlError(f"--world is empty: give a preset ({', '.join(world_names())}) or a world file")
    spec = name_or_path or DEFAULT_WORLD
    path = Path(spec)
    if spec.endswith(".toml") or path.is_file() or "/" in spec:
        name = str(path)
    else:
        name = spec
        path = recipes_dir() / "worlds" / f"{spec}.toml"
        if not path.is_file():
            raise WlError(f"--world {spec!r}: no such preset or file; presets: {', '.join(world_names()) or 'none'}")
    data = read_toml(path, "world file", WORLD_FILE_KEYS)
    table = data.get("world", {})
    if not isinstance(table, dict) or not isinstance(data.get("calibration", {}), dict):
        raise WlError(f"world file {path}: [world] and [calibration] must be tables")
    try:
        config = WorldConfig.from_dict(table, f"world file {path} [world]")
    except ConfigError as err:
        raise WlError(str(err)) from None
    return World(name, config, str(data.get("description", "")), dict(data.get("calibration", {})))


PAPER_KEYS = ("memory", "updates_learning", "updates_exploiting", "score", "section", "note")


@dataclass
class Recipe:
    """A loaded, validated recipe."""

    path: str | None
    method: str
    weights: np.ndarray | None
    world: dict = field(default_factory=dict)
    learn: dict = field(default_factory=dict)
    evaluate: dict = field(default_factory=dict)
    search: dict = field(default_factory=dict)
    tune: dict = field(default_factory=dict)
    paper: dict = field(default_factory=dict)
    description: str = ""
    world_preset: str | None = None
    """The world it names (`world = "NAME"`, or `preset` in its [world] table); None: the default."""


def read_toml(path: Path, kind: str, allowed: tuple[str, ...]) -> dict:
    """A TOML file's top-level table; a missing file, bad TOML or an unknown key is one WlError naming it."""
    if not path.is_file():
        raise WlError(f"{kind} {path}: no such file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise WlError(f"{kind} {path}: not valid TOML: {err}") from None
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise WlError(f"{kind} {path}: unknown key {unknown[0]!r}; allowed: {', '.join(allowed)}")
    return data


RECIPE_SETS = ("found", "paper")
"""The shipped recipe sets, in the order a bare name is looked up."""


def find_recipe(spec: str | Path) -> Path:
    """A recipe by path, else in the package's recipe folder, whatever the working directory.

    The shipped recipes are two sets (recipes/README.md): `recipes/found/` (ours: the tuned
    settings, the noise-controlled search) and `recipes/paper/` (the paper's configuration: its
    collection, its sizes). `recipes/found/wq.toml`, `found/wq` and the bare name `wq` find our
    recipe; `recipes/paper/wq.toml`, `paper/wq.toml` or `paper/wq` the paper's. A path that exists is taken
    as it is.
    """
    path = Path(spec)
    shipped = recipes_dir()
    bare = (
        []
        if path.suffix == ".toml"
        else [shipped / f"{spec}.toml", *(shipped / s / f"{spec}.toml" for s in RECIPE_SETS)]
    )
    for candidate in (path, shipped.parent / path, shipped / path, *bare):
        if candidate.is_file():
            return candidate
    return path


def load_recipe(path: str | Path) -> Recipe:
    """Read and validate a recipe file (found as `find_recipe` says)."""
    path = find_recipe(path)
    data = read_toml(path, "recipe", TOP_KEYS)
    where = str(path)
    if "method" not in data or not isinstance(data["method"], str):
        raise WlError(f"recipe {where}: 'method' must name a method")
    world_table = data.get("world", {})
    preset = None
    if isinstance(world_table, str):
        preset, world_table = world_table, {}
    elif isinstance(world_table, dict) and "preset" in world_table:
        world_table = dict(world_table)
        preset = world_table.pop("preset")
        if not isinstance(preset, str):
            raise WlError(f"recipe {where} [world]: preset = {preset!r} must name a world preset or file")
    data = {**data, "world": world_table}
    if preset is not None and (path.parent / preset).is_file() and not Path(preset).is_absolute():
        preset = str(path.parent / preset)  # a world file named by a recipe is beside the recipe
    if preset is not None:
        load_world(preset)  # refuse an unknown preset now, naming the recipe
    try:
        get_method(data["method"])
        weights = None
        if "weights" in data:
            weights = strengths_from_mapping(dict(data["weights"]), f"recipe {where} [weights]")
        sections = (("world", WorldConfig), ("learn", LearnConfig), ("evaluate", Protocol), ("search", GAConfig))
        for section, cls in sections:
            _check_section(data.get(section, {}), cls, f"recipe {where} [{section}]")
        _check_tune(data.get("tune", {}), f"recipe {where} [tune]")
        paper = data.get("paper", {})
        bad = [k for k in paper if k not in PAPER_KEYS]
        if bad:
            raise WlError(f"recipe {where} [paper]: unknown key {bad[0]!r}; allowed: {', '.join(PAPER_KEYS)}")
    except ConfigError as err:
        raise WlError(f"recipe {where}: {err}") from None
    return Recipe(
        path=where,
        method=data["method"],
        weights=weights,
        world=data.get("world", {}),
        learn=data.get("learn", {}),
        evaluate=data.get("evaluate", {}),
        search=data.get("search", {}),
        tune=data.get("tune", {}),
        paper=paper,
        description=data.get("description", ""),
        world_preset=preset,
    )


def _check_tune(values: Any, where: str) -> None:
    if not isinstance(values, dict):
        raise WlError(f"{where} must be a table")
    unknown = [k for k in values if k not in TUNE_KEYS]
    if unknown:
        raise WlError(f"{where}: unknown key {unknown[0]!r}; allowed: {', '.join(TUNE_KEYS)}")
    settings = values.get("settings", [])
    if not isinstance(settings, list) or not all(isinstance(x, str) for x in settings):
        raise WlError(f"{where}: settings must be a list of LearnConfig field names")
    budget = {k: values[k] for k in ("trials", "repeats", "held_out", "startup") if k in values}
    try:
        TuneConfig(**budget)
    except WlError as err:
        raise WlError(f"{where}: {err}") from None


def _check_section(values: Any, cls: type, where: str) -> None:
    if not isinstance(values, dict):
        raise WlError(f"{where} must be a table")
    build(cls, cls(), values, where)


def build(cls: type, base: Any, overrides: dict, where: str) -> Any:
    """`base` with `overrides` applied, checking names and types; the dataclass checks ranges."""
    if cls is WorldConfig:
        return WorldConfig.from_dict({**_plain(base), **overrides}, where)
    known = {f.name: f for f in fields(cls)}
    changes = {}
    for key, value in overrides.items():
        if key not in known:
            raise WlError(f"{where}: unknown key {key!r}; allowed: {', '.join(known)}")
        default = getattr(base, key)
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise WlError(f"{where}: {key} = {value!r} has the wrong type: expected true or false")
            changes[key] = value
            continue
        if isinstance(default, str):
            if not isinstance(value, str):
                raise WlError(f"{where}: {key} = {value!r} has the wrong type: expected a string")
            changes[key] = value
            continue
        if isinstance(default, bool) or not isinstance(value, (int, float)) or isinstance(value, bool):
            raise WlError(f"{where}: {key} = {value!r} has the wrong type: expected a number")
        if isinstance(default, int) and not isinstance(value, int):
            raise WlError(f"{where}: {key} = {value!r} has the wrong type: expected an integer")
        changes[key] = type(default)(value)
    try:
        return replace(base, **changes)
    except (ConfigError, WlError) as err:
        raise WlError(f"{where}: {err}") from None


def _plain(config: WorldConfig) -> dict:
    out = config.to_dict()
    return out
