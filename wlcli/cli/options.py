"""Options shared by the commands that learn or score."""

from __future__ import annotations

import typer

from wlcli.errors import WlError


def check_seed(value: int | None) -> int | None:
    """A root seed must be a non-negative integer (numpy's SeedSequence takes no other)."""
    if value is not None and value < 0:
        raise WlError(f"--seed {value} is out of range: allowed is 0 or more")
    return value


METHOD = typer.Option(None, "--method", "-m", help="Selection method (see `wl methods`).")
PROBLEM = typer.Option(
    None,
    "--problem",
    help="house (the house robot, the default), ant (Ant World, docs/antworld.md), or a .py file that defines "
    "PROBLEM (docs/own_problem.md).",
)
WEIGHTS = typer.Option(
    None,
    "--weights",
    help="Strengths, e.g. d=0.87,p=0.01,c=0.54,w=0.01,u=1,s=0.08,m=0.74,f=0.34, or 'paper' for the paper's "
    "collection. Default: the collection the committed search found in the world, else the paper's.",
)
RECIPE = typer.Option(
    None,
    "--recipe",
    help="A recipe: a TOML file, or a name: wq (recipes/found/wq.toml, as wl runs it) or paper/wq (the paper's).",
)
SEED = typer.Option(0, "--seed", callback=check_seed, help="Root seed (0 or more): same seed, same result.")
SCALE = typer.Option("paper", "--scale", help="paper: the paper's sizes; quick: the same pipeline in seconds.")
SET = typer.Option(
    None,
    "--set",
    help="Override a recipe value: SECTION.KEY=VALUE, SECTION world, learn or evaluate "
    "(e.g. --set learn.net_lr=0.001); repeatable.",
)
WORLD = typer.Option(
    None,
    "--world",
    help="World preset NAME (recipes/worlds/NAME.toml: default, spec-1, open, slide) or a world FILE. "
    "Default: the recipe's, else default.",
)
DEVICE = typer.Option(
    None, "--device", help="torch device for the full-space methods' nets (cpu, cuda, ...); default cpu."
)
DEFAULTS = typer.Option(
    False,
    "--defaults",
    help="LearnConfig's untuned defaults and strengths all 1, instead of the method as this project knows it "
    "best (its recipe's tuned settings, the collection its committed search found).",
)
