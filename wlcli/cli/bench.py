"""`wl bench`: throughput of the world engine (and, as they land, of the methods)."""

from __future__ import annotations

import json

import typer
from rich.table import Table

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.errors import WlError

MAX_BUDGET = 100_000_000
MAX_BATCH = 65_536
MAX_POPULATION = 10_000


@app.command()
def bench(
    ctx: typer.Context,
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object instead of a table."),
    batches: str = typer.Option("1,64,1024", help="Comma-separated batch sizes."),
    repeats: int = typer.Option(5, min=1, help="Repeats per measurement; the median is reported."),
    budget: int = typer.Option(200_000, min=1000, help="World-steps per repeat."),
    threads: int = typer.Option(
        None, min=1, help="Threads stepping each batch (default: one per 256 worlds, at most the cores)."
    ),
    with_methods: bool = typer.Option(True, "--methods/--no-methods", help="Also time the methods' learning loops."),
    profile: str = typer.Option(
        None,
        "--profile",
        help="Instead, show where a run's time went by stage: the file that WL_PROFILE=FILE made "
        "(e.g. `make profile`: one paper-scale reproduction).",
    ),
    generation: str = typer.Option(
        None,
        "--generation",
        help="Instead, time one paper-scale search generation of this method (its recipes/found recipe) "
        "or recipe file, by stage.",
    ),
    population: int = typer.Option(60, min=2, help="With --generation: collections in the generation (paper: 60)."),
    problem: str = typer.Option(
        None,
        "--problem",
        help="Instead, time the problem interface's loops on this problem (ant, house, or a problem "
        "file): its env's step, the Q phase and held-out greedy steps, in Python and, where the problem gives "
        "kernels, compiled (wlcli/problems/bench.py).",
    ),
) -> None:
    """World-steps per second with random actions, full sensing and rewards, at several batch sizes."""
    from wlcli.experiment import bench as core

    modes = [flag for flag, v in (("--problem", problem), ("--profile", profile), ("--generation", generation)) if v]
    if len(modes) > 1:
        raise WlError(f"{' and '.join(modes)}: each is a bench of its own; give one")
    if problem is not None:
        options.only(ctx, "with --problem", {"problem", "repeats", "json_out"})
    elif profile is not None:
        options.only(ctx, "with --profile", {"profile", "json_out"})
    elif generation is not None:
        options.only(ctx, "with --generation", {"generation", "population", "json_out"})
    else:
        options.only(ctx, "by the world bench", {"json_out", "batches", "repeats", "budget", "threads", "with_methods"})
        if budget > MAX_BUDGET:
            raise WlError(f"--budget {budget:,}: at most {MAX_BUDGET:,} world-steps a repeat (minutes at ~1 M steps/s)")
    if population > MAX_POPULATION:
        raise WlError(f"--population {population:,}: at most {MAX_POPULATION:,} collections in one timed generation")
    if problem is not None:
        _problem(core, problem, repeats, json_out)
        return

    if profile is not None:
        summary = core.read_profile(profile)
        if json_out:
            typer.echo(json.dumps({**summary, "machine": core.machine()}))
            return
        title = f"Where the time went: {summary['commands']} commands, {summary['wall_s']:,.0f} s wall"
        _stage_table(title, [(r["stage"], r["seconds"], r["share"]) for r in summary["stages"]])
        return

    if generation is not None:
        _generation(core, generation, population, json_out)
        return

    try:
        sizes = tuple(int(b) for b in batches.split(","))
        if any(b < 1 for b in sizes):
            raise ValueError
    except ValueError:
        raise WlError(f"--batches {batches!r}: expected positive integers separated by commas") from None
    if max(sizes) > MAX_BATCH:
        raise WlError(f"--batches {batches!r}: at most {MAX_BATCH:,} worlds a batch (each holds a house's tables)")
    rows = core.bench_world(batches=sizes, repeats=repeats, budget=budget, threads=threads)
    houses = core.bench_houses()
    method_rows = core.bench_methods() if with_methods else []
    replay_rows = core.bench_replay() if with_methods else []
    if json_out:
        out = {
            "world": [
                {
                    "batch": r.batch,
                    "threads": r.threads,
                    "steps_per_s": round(r.steps_per_s),
                    "loop_steps_per_s": round(r.loop_steps_per_s),
                }
                for r in rows
            ],
            "houses": {"batch": houses.batch, "houses_per_s": round(houses.houses_per_s), "threads": houses.threads},
            "methods": [
                {"method": r.method, "batch": r.batch, "steps_per_s": round(r.steps_per_s)} for r in method_rows
            ],
            "replay": [
                {
                    "chain": r.chain,
                    "impl": r.impl,
                    "hidden": r.hidden,
                    "activation": r.activation,
                    "updates_per_s": round(r.updates_per_s),
                }
                for r in replay_rows
            ],
            "machine": core.machine(),
        }
        typer.echo(json.dumps(out))
        return
    table = Table(title="World engine: steps per second (median)")
    table.add_column("batch", justify="right")
    table.add_column("threads", justify="right")
    table.add_column("world-steps/s, a step call each", justify="right")
    table.add_column("in one compiled loop", justify="right")
    for r in rows:
        table.add_row(str(r.batch), str(r.threads), f"{r.steps_per_s:,.0f}", f"{r.loop_steps_per_s:,.0f}")
    console.print(table)
    rate = f"{houses.houses_per_s:,.0f}/s on {houses.threads} threads"
    console.print(f"Houses drawn and checked, sight tables included: {rate}")
    if method_rows:
        mt = Table(title="Learning loops: world-steps per second (median), one collection per world")
        for col in ("method", "batch", "world-steps/s"):
            mt.add_column(col, justify="right")
        for r in method_rows:
            mt.add_row(r.method, str(r.batch), f"{r.steps_per_s:,.0f}")
        console.print(mt)
    if replay_rows:
        rt = Table(title="Backward replay: single-sample updates per second (median)")
        for col in ("chain", "implementation", "hidden units", "updates/s"):
            rt.add_column(col, justify="right")
        for r in replay_rows:
            chain = "q: 9 action nets" if r.chain == "q" else "w-learning-full: 8 W nets"
            rt.add_row(chain, r.impl, f"{r.hidden} {r.activation}", f"{r.updates_per_s:,.0f}")
        console.print(rt)
        q = [r.updates_per_s for r in replay_rows if r.chain == "q"]
        if len(q) == 2:
            console.print(f"[dim]q chain, compiled / torch: {q[0] / q[1]:.0f}x[/]")
    m = core.machine()
    console.print(f"[dim]{m['cpus']} CPUs, {m['processor']}, Python {m['python']}, numpy {m['numpy']}[/]")


def _stage_table(title: str, rows) -> None:
    """Print (stage, seconds, share) rows as a table."""
    table = Table(title=title)
    for col in ("stage", "seconds", "share"):
        table.add_column(col, justify="right" if col != "stage" else "left")
    for stage, seconds, share in rows:
        table.add_row(stage, f"{seconds:,.1f}", f"{share:.1%}")
    console.print(table)


def _generation(core, name: str, population: int, json_out: bool) -> None:
    from wlcli.errors import WlError
    from wlcli.recipe import find_recipe, recipes_dir

    recipe = find_recipe(name)
    if not recipe.is_file():
        shipped = sorted(p.stem for p in (recipes_dir() / "paper").glob("*.toml"))
        raise WlError(f"--generation {name}: no such recipe; allowed: a recipe file or one of {', '.join(shipped)}")
    row = core.bench_generation(str(recipe), population)
    if json_out:
        out = {"method": row.method, "population": row.population, "seconds": round(row.seconds, 3)}
        typer.echo(json.dumps({"generation": {**out, "stages": row.stages}, "machine": core.machine()}))
        return
    stages = {**row.stages, "other": max(0.0, row.seconds - sum(row.stages.values()))}
    title = f"One paper-scale generation of {row.method}: {row.population} collections, {row.seconds:.1f} s"
    _stage_table(title, [(k, v, v / row.seconds) for k, v in sorted(stages.items(), key=lambda kv: -kv[1])])


def _problem(core, name: str, repeats: int, json_out: bool) -> None:
    from wlcli.experiment.house_problem import house_problem
    from wlcli.problems.bench import bench_problem
    from wlcli.problems.registry import resolve

    found = house_problem() if name == "house" else resolve(name)  # house: its Python problem
    with console.status(f"timing {found.name}'s loops ({repeats} repeats)"):
        out = bench_problem(found, repeats=repeats)
    if name == "house":
        from wlcli.experiment.house_problem import bench_engine

        with console.status(f"timing the house's engine against its Python driver ({repeats} repeats)"):
            out["engine"] = bench_engine(found, repeats=repeats)
    out["machine"] = core.machine()
    if json_out:
        typer.echo(json.dumps(out))
        return
    table = Table(title=f"{found.name}: the problem interface's Python loops, steps per second (median of {repeats})")
    for col in ("env's own step", "Q phase", "held-out greedy", "Q phase / env", "held out / env"):
        table.add_column(col, justify="right")
    table.add_row(f"{out['env_steps_per_s']:,.0f}", f"{out['q_phase_steps_per_s']:,.0f}",
                  f"{out['held_out_steps_per_s']:,.0f}", f"{out['q_phase_over_env']:.2f}",
                  f"{out['held_out_over_env']:.2f}")  # fmt: skip
    console.print(table)
    if out["compiled_steps"] is not None:
        title = f"{found.name}: the compiled driver over its kernels, steps per second"
        fast = Table(title=f"{title} (median of {repeats}, {out['compiled_steps']:,} steps each)")
        for col in ("Q phase", "held-out greedy", "Q phase / Python's", "held out / Python's"):
            fast.add_column(col, justify="right")
        keys = ("q_phase_steps_per_s", "held_out_steps_per_s", "q_phase_over_python", "held_out_over_python")
        fast.add_row(*(f"{out['compiled_' + k]:,.0f}" for k in keys))
        console.print(fast)
    if name == "house":  # the same learning by its compiled engine, the same tables to the bit
        e = out["engine"]
        table = Table(title=f"house: W=Q's Q phase by both drivers, the same tables (median of {repeats})")
        for col in ("Python driver", f"engine ({e['engine_steps']:,} steps)", "engine / Python"):
            table.add_column(col, justify="right")
        table.add_row(f"{e['python_steps_per_s']:,.0f}", f"{e['engine_steps_per_s']:,.0f}",
                      f"{e['engine_over_python']:.0f}x")  # fmt: skip
        console.print(table)
    console.print(f"[dim]{out['machine']}[/]")
