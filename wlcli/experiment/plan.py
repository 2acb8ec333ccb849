"""Resolve what a command should run from its options, a recipe and the scale."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace

import numpy as np

from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.learning import SCALES, SIZE_KEYS, LearnConfig, Protocol, configs_dict, parse_weights
from wlcli.recipe import Recipe, build, load_recipe, load_world
from wlcli.selection.registry import Method, get_method

DEFAULT_WEIGHTS = np.full(8, 1.0)


@dataclass
class Plan:
    """Everything a train / evaluate run needs, resolved."""

    method: Method
    weights: np.ndarray
    world: WorldConfig
    learn: LearnConfig
    protocol: Protocol
    seed: int
    scale: str
    recipe: Recipe | None
    sets: list | None = None
    world_name: str = "default"
    """The world preset's name, or the world file's path."""
    tune: dict | None = None
    """The [tune] table of the recipe whose [learn] settings apply: the tuning budget behind them."""

    def to_dict(self) -> dict:
        return {
            "method": self.method.name,
            "weights": [float(x) for x in self.weights],
            "seed": self.seed,
            "scale": self.scale,
            "recipe": self.recipe.path if self.recipe else None,
            "sets": list(self.sets or []),
            "world_name": self.world_name,
            "tune": dict(self.tune or {}),
            **configs_dict(self.world, self.learn, self.protocol),
        }


def resolve(
    method: str | None,
    weights: str | None,
    recipe_path: str | None,
    seed: int,
    scale: str,
    steps: int | None = None,
    houses: int | None = None,
    repeats: int | None = None,
    sets: list[str] | None = None,
    device: str | None = None,
    world: str | None = None,
) -> Plan:
    """Options beat the recipe, the recipe beats the scale's sizes, which beat the defaults.

    `sets` are `--set SECTION.KEY=VALUE` overrides, applied over the recipe's sections. The world
    is `world` (a preset name or a world file), else the recipe's preset, else `default`; the
    recipe's [world] values and then `--set world.KEY=...` apply over it.
    """
    if scale not in SCALES:
        raise WlError(f"--scale {scale!r}: allowed are {', '.join(SCALES)}")
    recipe = load_recipe(recipe_path) if recipe_path else None
    name = method or (recipe.method if recipe else None)
    if name is None:
        raise WlError("no method: give --method or a --recipe that names one")
    if recipe and method and method != recipe.method:
        raise WlError(f"--method {method} contradicts the recipe's method {recipe.method}")
    m = get_method(name)
    if weights:
        r = parse_weights(weights)
    elif recipe is not None and recipe.weights is not None:
        r = recipe.weights
    else:
        r = DEFAULT_WEIGHTS
    learn0, protocol0 = SCALES[scale]
    where = recipe.path if recipe else "recipe"
    base = load_world(world or (recipe.world_preset if recipe else None))
    world = build(WorldConfig, base.config, recipe.world if recipe else {}, f"{where} [world]")
    # The learning settings: the recipe's [learn], else those of the method's own paper recipe
    # (the tuned ones, docs/tune.md), so `--method M` learns as `--recipe M` does.
    learn_from = recipe if recipe is not None else method_recipe(m.name)
    learn_where = learn_from.path if learn_from else where
    learn = build(LearnConfig, learn0, learn_from.learn if learn_from else {}, f"{learn_where} [learn]")
    if scale != "paper":  # a recipe describes a paper-scale run: the scale's amounts of experience win
        learn = replace(learn, **{k: getattr(learn0, k) for k in SIZE_KEYS})
    protocol = build(Protocol, protocol0, recipe.evaluate if recipe else {}, f"{where} [evaluate]")
    over = parse_sets(sets or [])
    if device is not None:
        over["learn"]["device"] = device
    world = build(WorldConfig, world, over["world"], "--set world")
    learn = build(LearnConfig, learn, over["learn"], "--set learn")
    protocol = build(Protocol, protocol, over["evaluate"], "--set evaluate")
    if learn.device != "cpu":
        from wlcli.fullspace.nets import device_of

        device_of(learn.device)
    cli = {k: v for k, v in (("steps", steps), ("houses", houses), ("repeats", repeats)) if v is not None}
    protocol = build(Protocol, protocol, cli, "options")
    world_name = base.name if world == base.config else f"{base.name}+changes"
    weights = np.asarray(r, dtype=np.float64)
    tune = dict(learn_from.tune) if learn_from is not None and learn_from.learn else None
    return Plan(m, weights, world, learn, protocol, seed, scale, recipe, list(sets or []), world_name, tune)


def method_recipe(name: str) -> Recipe | None:
    """The method's own recipe, recipes/paper/NAME.toml, if it ships one."""
    from wlcli.recipe import recipes_dir

    path = recipes_dir() / "paper" / f"{name}.toml"
    return load_recipe(path) if path.is_file() else None


SET_SECTIONS = ("world", "learn", "evaluate")


def parse_sets(sets: list[str]) -> dict[str, dict]:
    """['learn.net_lr=0.001', 'world.p_dirt=0.1'] -> {'learn': {'net_lr': 0.001}, 'world': {...}, ...}.

    VALUE is read as a TOML value (numbers, true/false, "strings"); a bare word is a string.
    """
    out: dict[str, dict] = {s: {} for s in SET_SECTIONS}
    for item in sets:
        key, sep, raw = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if not sep or not dot or section not in SET_SECTIONS or not name:
            raise WlError(f"--set {item!r}: expected SECTION.KEY=VALUE with SECTION one of {', '.join(SET_SECTIONS)}")
        try:
            value = tomllib.loads(f"v = {raw.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw.strip()
        out[section][name] = value
    return out


def describe(plan: Plan) -> str:
    """What a plan's learning will do, in a few words (for progress lines)."""
    L, m = plan.learn, plan.method
    if m.name == "q-table":
        return f"{L.table_steps:,} steps"
    if m.name in ("q", "hierarchical"):
        return f"{L.trials} trials x {L.trial_steps} steps, {L.sweeps} replays"
    if m.name == "w-learning-full":
        return f"{L.q_steps:,} + {L.wfull_steps:,} steps, {L.wfull_sweeps} replays"
    return f"{L.q_steps:,} + {L.w_steps:,} steps"
