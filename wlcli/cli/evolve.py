"""`wl evolve`: the genetic search over strengths, resumable after any interruption."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

import typer
from rich.table import Table

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console, run_with_progress
from wlcli.paths import check_out_dir

RESUME_OPTIONS = {"resume", "workers", "executor", "ray_address", "rescore"}
"""What `wl evolve --resume` takes: where it runs, and the held-out repetitions of the final score."""


@app.command()
def evolve(
    ctx: typer.Context,
    method: str = options.METHOD,
    population: int = typer.Option(None, "--population", help="Individuals per generation (paper: 60)."),
    generations: int = typer.Option(None, "--generations", help="Generations (paper: 30)."),
    seed: int = options.SEED,
    out: Path = options.path_option(None, "--out", help="Run folder (default runs/evolve-<method>-<time>)."),
    recipe: str = options.RECIPE,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    defaults: bool = options.DEFAULTS,
    resume: Path = options.path_option(None, "--resume", help="Continue the search in this run folder."),
    workers: int = typer.Option(0, "--workers", min=0, help="Worker processes (local) or tasks per generation (ray)."),
    executor: str = typer.Option("local", "--executor", help="local (in-process / --workers processes) or ray."),
    ray_address: str = typer.Option(None, "--ray-address", help="Ray cluster address (default: RAY_ADDRESS)."),
    share_q: bool = typer.Option(
        None,
        "--share-q/--no-share-q",
        help="Learn the Q phase once per generation and scale it by r (exact). Default: the recipe's, else off.",
    ),
    fitness_repeats: int = typer.Option(
        None, "--fitness-repeats", help="Protocol repetitions per fitness (default: the recipe's, else the paper's 1)."
    ),
    rescore: int = typer.Option(
        None,
        "--rescore",
        min=1,
        help="Held-out repetitions for the best (default: final_repeats after a final round, else K).",
    ),
    rank: str = typer.Option(
        None, "--rank", help="Rank by each genotype's mean over all its draws (mean) or by this generation's (draw)."
    ),
    finalists: int = typer.Option(
        None, "--finalists", help="Best-ranked genotypes re-scored at the end to pick one (0: the best single draw)."
    ),
    problem: str = options.PROBLEM,
) -> None:
    """Search the eight strengths r_i by a genetic algorithm; re-score the best on held-out houses.

    With --problem ant (or a problem file): the same search over the problem's agents' strengths
    (wlcli/experiment/problem_search.py; population 60, 30 generations where the problem's compiled
    driver runs the method, else 12 x 8, unless given), the pick held out on the problem's episodes."""
    if problem not in (None, "house") and resume is None:
        from wlcli.cli.problem import evolve_problem, refuse_house_options
        from wlcli.problems.registry import resolve

        options.check_executor(executor, workers, ray_address, local_workers=True)
        found = resolve(problem)
        refuse_house_options(
            problem, recipe=recipe, set=sets, world=world, defaults=defaults, share_q=share_q, rescore=rescore,
            scale=None if scale == "paper" else scale,
        )  # fmt: skip
        evolve_problem(found, problem, method, seed, out, population=population, generations=generations,
                       finalists=finalists, rank=rank, fitness_repeats=fitness_repeats, workers=workers,
                       executor=executor, ray_address=ray_address)  # fmt: skip
        return
    from wlcli.experiment import evolve as core
    from wlcli.experiment import pipeline
    from wlcli.experiment.plan import resolve

    options.check_executor(executor, workers, ray_address, local_workers=True)
    if resume is not None:  # the run's own settings: any other given would be ignored
        options.only(ctx, "with --resume (a search continues with its own settings)", RESUME_OPTIONS)
        folder = resume
        state = core.load_state(folder)
        from wlcli.experiment.problem_search import is_problem

        if is_problem(state):  # a problem's search: its own executor, the same loop
            from wlcli.cli.problem import resume_problem

            resume_problem(folder, state, workers=workers, executor=executor, ray_address=ray_address,
                           rescore=rescore)  # fmt: skip
            return
    else:
        plan = resolve(method, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world, defaults=defaults)
        from rich.markup import escape

        ga = pipeline.search_config(
            plan,
            population=population,
            generations=generations,
            fitness_repeats=fitness_repeats,
            share_q=share_q,
            finalists=finalists,
            rank=rank,
        )
        folder = out or Path("runs") / f"evolve-{plan.method.name}-{datetime.now():%Y%m%d-%H%M%S}"
        check_out_dir(folder, "--out")
        state = pipeline.start_search(folder, plan, ga)
        console.print(f"[dim]learning settings: {escape(plan.learn_from)}[/]", highlight=False)
    total = state.ga["generations"]
    pool = core.Executor(workers, executor, ray_address)
    try:
        state = run_with_progress(folder, state, pool, f"evolve {state.method}")
    finally:
        pool.close()
    repeats = rescore or (state.ga["final_repeats"] if state.final is not None else state.protocol["repeats"])
    with console.status(f"re-scoring the best on {repeats} held-out repetitions"):
        result = pipeline.finish_search(folder, state, repeats)
    best, held_out = result["best"], result["held_out"]
    table = Table(title=f"{state.method}: best of {total} generations x {state.ga['population']}")
    table.add_column("measure")
    table.add_column("value", justify="right")
    if "estimate" in best:
        lo, hi = best["estimate_ci95"]
        n = state.ga["final_repeats"]
        table.add_row(
            f"the pick's estimate, {n} confirmation repetitions", f"{best['estimate']:.3f} [{lo:.3f}, {hi:.3f}]"
        )
        table.add_row("its mean fitness in the search", f"{best['search_mean']:.3f} over {best['search_draws']} draws")
    else:
        table.add_row("search's best fitness (a max over noisy scores)", f"{best['fitness']:.3f}")
    low, high = held_out["ci95"]
    table.add_row(f"held-out score, {repeats} repetitions", f"{held_out['score_per_100']:.3f} [{low:.3f}, {high:.3f}]")
    table.add_row("strengths", ", ".join(f"{k}={v:.2f}" for k, v in best["weights"].items()))
    table.add_row("search wall time", f"{sum(state.seconds):.1f} s")
    console.print(table)
    console.print(f"[dim]{folder}: generations.csv, checkpoint.json, best/, search.json, result.json[/]")
