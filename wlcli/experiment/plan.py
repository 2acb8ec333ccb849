"""Resolve what a command should run from its options, a recipe and the scale."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace

import numpy as np

from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.experiment import known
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
    weights_from: str = ""
    """Where the strengths come from: the search found them, the paper's collection, --weights, ..."""
    learn_from: str = ""
    """Where the learning settings come from: a recipe's [learn], or the untuned defaults."""

    def to_dict(self) -> dict:
        return {
            "method": self.method.name,
            "weights": [float(x) for x in self.weights],
            "seed": self.seed,
            "scale": self.scale,
            "recipe": known.short(self.recipe.path) if self.recipe else None,  # relative inside the checkout
            "sets": list(self.sets or []),
            "world_name": self.world_name,
            "tune": dict(self.tune or {}),
            "weights_from": self.weights_from,
            "learn_from": self.learn_from,
            **configs_dict(self.world, self.learn, self.protocol),
        }


def resolve(
    method: str | None = None,
    *,
    weights: str | None = None,
    recipe: str | None = None,
    seed: int = 0,
    scale: str = "paper",
    steps: int | None = None,
    houses: int | None = None,
    repeats: int | None = None,
    sets: list[str] | None = None,
    device: str | None = None,
    world: str | None = None,
    defaults: bool = False,
) -> Plan:
    """Options beat the recipe, the recipe beats the scale's sizes, which beat the defaults.

    `--method M` without a recipe means M as this project knows it best (issue 20): M's own
    recipe (recipes/found/M.toml: its tuned [learn], its [search]) and, for a searched method
    whose strengths are not given, the collection the committed search found in the chosen world
    (`found_collection`), else the paper's. `weights` "paper" is the paper's collection (the
    given recipe's [weights], else recipes/paper/M.toml's); `defaults` is LearnConfig's untuned
    defaults and strengths all 1.

    `sets` are `--set SECTION.KEY=VALUE` overrides, applied over the recipe's sections. The world
    is `world` (a preset name or a world file), else the recipe's preset, else `default`; the
    recipe's [world] values and then `--set world.KEY=...` apply over it.
    """
    if scale not in SCALES:
        raise WlError(f"--scale {scale!r}: allowed are {', '.join(SCALES)}")
    recipe = load_recipe(recipe) if recipe else None
    name = method or (recipe.method if recipe else None)
    if name is None:
        raise WlError("no method: give --method or a --recipe that names one")
    if recipe and method and method != recipe.method:
        raise WlError(f"--method {method} contradicts the recipe's method {recipe.method}")
    if recipe and defaults:
        raise WlError("--defaults and --recipe: give one (--defaults means no recipe's settings)")
    m = get_method(name)
    # The recipe whose sections apply: the one given, else the method's own (none with --defaults).
    source = recipe if recipe is not None else (None if defaults else method_recipe(m.name))
    learn0, protocol0 = SCALES[scale]
    where = source.path if source else "recipe"
    base = load_world(world or (source.world_preset if source else None))
    world_cfg = build(WorldConfig, base.config, source.world if source else {}, f"{where} [world]")
    learn = build(LearnConfig, learn0, source.learn if source else {}, f"{where} [learn]")
    if scale != "paper":  # a recipe describes a paper-scale run: the scale's amounts of experience win
        learn = replace(learn, **{k: getattr(learn0, k) for k in SIZE_KEYS})
    protocol = build(Protocol, protocol0, source.evaluate if source else {}, f"{where} [evaluate]")
    over = parse_sets(sets or [])
    if device is not None:
        over["learn"]["device"] = device
    world_cfg = build(WorldConfig, world_cfg, over["world"], "--set world")
    learn = build(LearnConfig, learn, over["learn"], "--set learn")
    protocol = build(Protocol, protocol, over["evaluate"], "--set evaluate")
    if learn.device != "cpu":
        from wlcli.families.fullspace.nets import device_of

        device_of(learn.device)
    cli = {k: v for k, v in (("steps", steps), ("houses", houses), ("repeats", repeats)) if v is not None}
    protocol = build(Protocol, protocol, cli, "options")
    world_name = base.name if world_cfg == base.config else f"{base.name}+changes"
    r, weights_from = _strengths(m, weights, recipe, source, world_name=world_name, defaults=defaults)
    tune = dict(source.tune) if source is not None and source.learn else None
    learn_from = f"{known.short(source.path)} [learn]" if source is not None and source.learn else known.UNTUNED
    return Plan(
        m,
        np.asarray(r, dtype=np.float64),
        world_cfg,
        learn,
        protocol,
        seed,
        scale,
        source,
        list(sets or []),
        world_name,
        tune,
        weights_from,
        learn_from,
    )


PAPER = "paper"
"""`--weights paper`: the paper's collection of the method (recipes/paper/M.toml [weights])."""


def _strengths(m: Method, weights: str | None, recipe, source, *, world_name: str, defaults: bool):
    """(strengths [8], where they come from), by the rules of `resolve`."""
    if weights == PAPER:
        paper = recipe if recipe is not None and recipe.weights is not None else paper_recipe(m.name)
        if paper is None or paper.weights is None:
            raise WlError(f"--weights paper: {m.name} has no collection of the paper's (no [weights] in its recipe)")
        return paper.weights, f"the paper's collection ({known.short(paper.path)} [weights])"
    if weights:
        return parse_weights(weights), "--weights"
    if recipe is not None and recipe.weights is not None:
        return recipe.weights, f"{known.short(recipe.path)} [weights]"
    if not m.searched:
        return DEFAULT_WEIGHTS, "n/applicable"
    if defaults:
        return DEFAULT_WEIGHTS, "all 1 (--defaults)"
    found = known.found_collection(m.name, world_name)
    if found is not None:
        return np.array(found[0]), found[1]
    paper = paper_recipe(m.name)
    if paper is not None and paper.weights is not None:
        why = f"no search of {m.name} in world {world_name} is committed"
        return paper.weights, f"the paper's collection ({known.short(paper.path)} [weights]): {why}"
    return DEFAULT_WEIGHTS, f"all 1: no search of {m.name} in world {world_name} is committed"


def method_recipe(name: str) -> Recipe | None:
    """The method's own recipe, recipes/found/NAME.toml (as we run it), if it ships one."""
    path = known.method_recipe_file(name)
    return load_recipe(path) if path is not None else None


def paper_recipe(name: str) -> Recipe | None:
    """The paper's configuration of the method, recipes/paper/NAME.toml, if it ships one."""
    path = known.paper_recipe_file(name)
    return load_recipe(path) if path is not None else None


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
