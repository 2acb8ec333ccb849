"""Options shared by the commands that learn or score."""

from __future__ import annotations

from pathlib import Path

import typer

from wlcli.errors import WlError

MAX_SEEDS = 1000
"""The most learning seeds one command takes (each is a whole learning: 1000 is days of work)."""


def check_seed(value: int | None) -> int | None:
    """A root seed must be a non-negative integer (numpy's SeedSequence takes no other)."""
    if value is not None and value < 0:
        raise WlError(f"--seed {value} is out of range: allowed is 0 or more")
    return value


def in_range(flag: str, low: float, high: float, low_open: bool = False):
    """A callback for a number option: finite and within [low, high] ((low, high] when `low_open`)."""
    import math

    def check(value):
        if value is None:
            return value
        ok = math.isfinite(value) and (value > low if low_open else value >= low) and value <= high
        if not ok:
            bound = f"{'(' if low_open else '['}{low:g}, {high:g}]"
            raise WlError(f"{flag} {value} is out of range: allowed is a number in {bound}")
        return value

    return check


def path_option(default, *names: str, **kwargs):
    """typer.Option for a path (an empty value is refused for every option in `wlcli.cli.app`)."""
    return typer.Option(default, *names, metavar="PATH", **kwargs)


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """'1,2,3' or '1-5' -> [1, 2, 3] / [1, ..., 5]: learning seeds, each once, at most MAX_SEEDS;
    one WlError naming what is wrong otherwise."""
    out: list[int] = []
    for part in filter(None, (p.strip() for p in str(text).split(","))):
        lo, dash, hi = part.partition("-")
        try:
            low, high = (int(lo), int(hi)) if dash else (int(lo), int(lo))
        except ValueError:
            raise WlError(f"{option} {text!r}: {part!r} is not a seed or a range a-b of seeds") from None
        if low < 0 or high < low:
            raise WlError(f"{option} {text!r}: {part!r}: allowed are seeds 0 or more, a range as low-high")
        if high - low + 1 + len(out) > MAX_SEEDS:
            raise WlError(f"{option} {text!r}: allowed are at most {MAX_SEEDS:,} seeds (each is a whole learning)")
        out += range(low, high + 1)
    if not out:
        raise WlError(f"{option} {text!r}: no seed given; allowed are seeds 0 or more, as 1,2,3 or 1-5")
    if len(set(out)) < len(out):
        twice = sorted({s for s in out if out.count(s) > 1})
        raise WlError(f"{option} {text!r}: seed {twice[0]} is given twice; give each once")
    return out


def parse_methods(text: str | None, allowed, option: str = "--methods", what: str = "method") -> list[str] | None:
    """'wq,negotiated' -> ['wq', 'negotiated'] (None stays None: the command's default). Refuses an
    empty list, a name not in `allowed` and a name given twice, in one WlError."""
    if text is None:
        return None
    names = [m.strip() for m in str(text).split(",")]
    allowed = list(allowed)
    if not any(names):
        raise WlError(f"{option} is empty: give {what} names, comma-separated; allowed: {', '.join(allowed)}")
    if "" in names:
        raise WlError(f"{option} {text!r}: an empty name between commas; give names, comma-separated")
    unknown = [m for m in names if m not in allowed]
    if unknown:
        raise WlError(f"{option} {text!r}: {unknown[0]!r} is not a {what}; allowed: {', '.join(allowed)}")
    twice = [m for m in names if names.count(m) > 1]
    if twice:
        raise WlError(f"{option} {text!r}: {twice[0]} is given twice; give each {what} once")
    return names


LOCAL_WORKERS_PER_CORE = 4
"""A search's worker processes on this machine (`wl evolve --workers N`, local): at most this many a core;
more would only queue for the cores (and each holds a learning's tables)."""


def check_executor(executor: str, workers: int, ray_address: str | None = None, local_workers: bool = False) -> None:
    """--executor, --workers and --ray-address together: local runs one job at a time (--workers and
    --ray-address belong to ray, unless `local_workers`: a search's worker processes, at most
    LOCAL_WORKERS_PER_CORE a core), ray takes any. One WlError for a combination that would be ignored."""
    import os

    from wlcli.experiment.jobs import EXECUTORS

    if executor not in EXECUTORS:
        raise WlError(f"--executor {executor!r}: allowed are {', '.join(EXECUTORS)}")
    if executor == "local" and workers and not local_workers:
        raise WlError(f"--workers {workers}: the local executor runs one job at a time; give --executor ray")
    most = LOCAL_WORKERS_PER_CORE * (os.cpu_count() or 1)
    if executor == "local" and local_workers and workers > most:
        raise WlError(
            f"--workers {workers:,}: allowed are up to {most} worker processes on this machine "
            f"({LOCAL_WORKERS_PER_CORE} a core, {os.cpu_count() or 1} cores); for more, give --executor ray"
        )
    if executor == "local" and ray_address:
        raise WlError(f"--ray-address {ray_address}: an address of a Ray cluster; give --executor ray")


def side_default(given: Path | None, committed: Path, scale: str) -> Path:
    """Where a command writes when no folder is given: the committed results folder (`results/...`)
    at the paper's scale, else the same name under runs/SCALE/, so a quick pass never overwrites
    what `make reproduce` committed."""
    if given is not None:
        return given
    if scale == "paper":
        return committed
    return Path("runs") / scale / Path(*committed.parts[1:])


def beside(given: Path | None, out: Path, committed_out: Path, committed: Path, sub: str) -> Path:
    """A command's second output folder (tables, figures): `committed` when its runs go to the
    committed folder `committed_out`, else OUT/sub, unless one is given."""
    if given is not None:
        return given
    return committed if Path(out).resolve() == Path(committed_out).resolve() else Path(out) / sub


def given(ctx: typer.Context) -> dict[str, str]:
    """The options given on the command line (not left at their defaults): {parameter name: flag}."""
    from typer.core import _click

    sources = (_click.core.ParameterSource.COMMANDLINE, _click.core.ParameterSource.ENVIRONMENT)
    return {
        p.name: p.opts[0]
        for p in ctx.command.params
        if p.name in ctx.params and ctx.get_parameter_source(p.name) in sources
    }


def only(ctx: typer.Context, mode: str, allowed: set[str] | tuple[str, ...]) -> None:
    """Refuse, in one WlError, an option given on the command line that `mode` does not use (it would
    be ignored without a word otherwise)."""
    extra = [flag for name, flag in given(ctx).items() if name not in allowed]
    if extra:
        raise WlError(f"{', '.join(extra)}: not used {mode}; leave {'it' if len(extra) == 1 else 'them'} out")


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
SCALE = typer.Option(
    "paper",
    "--scale",
    help="paper: the paper's sizes; quick: the same pipeline in seconds.",
)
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
    None,
    "--device",
    help="torch device for the full-space methods' nets (cpu, cuda, ...); default cpu.",
)
DEFAULTS = typer.Option(
    False,
    "--defaults",
    help="LearnConfig's untuned defaults and strengths all 1, instead of the method as this project knows it "
    "best (its recipe's tuned settings, the collection its committed search found).",
)
