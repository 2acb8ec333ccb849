"""`wl runs`: N independent runs of every method in a world (resumable job by job), then the
across-runs tables, the claims with their probabilities and verdicts, and the figures."""

from __future__ import annotations

from pathlib import Path

import typer

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.cli.progress import run_jobs_with_progress
from wlcli.errors import WlError
from wlcli.paths import check_out_dir

STEPS = ("status", "run", "tables")


@app.command("runs")
def runs(
    world: str = typer.Option("default", "--world", help="World preset NAME or a world FILE."),
    n: str = typer.Option("10", "--n", "-n", help="How many independent runs (1 to 1000)."),
    first: str = typer.Option("1", "--first", help="The first run's number (run k is seeded k)."),
    out: Path = options.path_option(
        None,
        "--out",
        help="Runs go to OUT/WORLD/run-KK/METHOD (default results/independent, or runs/SCALE/independent).",
    ),
    methods: str = typer.Option(None, "--methods", help="Only these methods (comma-separated; default all)."),
    steps: str = typer.Option(
        "run,tables", "--steps", help="Which steps: status (what is done), run, tables (comma-separated)."
    ),
    tables: Path = options.path_option(
        None,
        "--tables",
        help="Where across_runs.* and claims.* go (default results/tables, else OUT/tables).",
    ),
    figures: Path = options.path_option(
        None, "--figures", help="Where the across-runs figures go (default results/figures, else OUT/figures)."
    ),
    executor: str = typer.Option("local", "--executor", help="local (one job after another) or ray (a task each)."),
    workers: int = typer.Option(0, "--workers", min=0, help="ray: CPUs per task (default 1)."),
    ray_address: str = typer.Option(None, "--ray-address", help="Ray cluster address (default: RAY_ADDRESS)."),
    scale: str = typer.Option("paper", "--scale", help="paper, or quick for a smoke run of the whole pipeline."),
) -> None:
    """Run every method N times, independently (run k at seed k), then tabulate across runs.

    Every job resumes: a finished method of a run is skipped, a search cut short continues from
    its checkpoint. The tables step reads every world under OUT.
    """
    from wlcli.experiment import runs as core
    from wlcli.learning import SCALES

    chosen = [s.strip() for s in steps.split(",") if s.strip()]
    bad = [s for s in chosen if s not in STEPS]
    if bad or not chosen:
        raise WlError(f"--steps {steps!r}: allowed are {', '.join(STEPS)} (comma-separated)")
    if scale not in SCALES:
        raise WlError(f"--scale {scale!r}: allowed are {', '.join(SCALES)}")
    from wlcli.selection.registry import METHODS

    names = options.parse_methods(methods, METHODS)
    options.check_executor(executor, workers, ray_address)
    if "run" not in chosen and (executor != "local" or workers or ray_address):
        raise WlError("--executor, --workers and --ray-address spread the runs: give them with --steps run")
    committed = Path("results/independent")
    out = options.side_default(out, committed, scale)
    given_tables, given_figures = tables, figures
    tables = options.beside(tables, out, committed, Path("results/tables"), "tables")
    figures = options.beside(figures, out, committed, Path("results/figures"), "figures")
    if "tables" not in chosen and (given_tables is not None or given_figures is not None):
        raise WlError("--tables and --figures: where the tables step writes; give them with --steps tables")
    check_out_dir(out, "--out")
    if "tables" in chosen:
        check_out_dir(tables, "--tables")
        check_out_dir(figures, "--figures")
    jobs = core.runs_jobs(world, core.check_n(n), out, names, first=core.check_n(first, "--first"), scale=scale)
    if "status" in chosen:
        _status(jobs, world, out)
    if "run" in chosen:
        from wlcli.experiment.jobs import pending

        todo = pending(jobs)
        console.print(f"{len(jobs)} jobs ({n} runs) in {world}, {len(todo)} to run ({executor})")
        run_jobs_with_progress(todo, "runs", out, executor, workers, ray_address)
    if "tables" in chosen:
        written = write_runs_tables(out, tables, figures)
        console.print("[dim]" + ", ".join(map(str, written)) + "[/]")


def write_runs_tables(out: str | Path, tables: str | Path, figures: str | Path | None) -> list[Path]:
    """across_runs.{md,csv}, claims.{md,csv}, claims_pairs.csv and the figures from every world under `out`
    (for more than `figures.MANY_WORLDS` worlds, a map's cells, one figure of every world's claims)."""
    from wlcli.experiment.runs import read_runs, worlds_in
    from wlcli.results.claims import across_runs_tidy, claims_tidy, runs_markdown
    from wlcli.results.store import write_text_atomic

    worlds = worlds_in(out)
    by_world = {w: read_runs(out, w) for w in worlds}
    by_world = {w: r for w, r in by_world.items() if r}
    if not by_world:
        raise WlError(f"--out {out}: no finished runs to tabulate (run `wl runs` first)")
    table = across_runs_tidy(by_world)
    pairs, claims = claims_tidy(by_world)
    runs_md, claims_md = runs_markdown(table, pairs, claims, f"`wl runs --out {out} --steps tables`")
    tables = Path(tables)
    tables.mkdir(parents=True, exist_ok=True)
    files = {
        "across_runs.md": runs_md,
        "across_runs.csv": table.to_csv(index=False),
        "claims.md": claims_md,
        "claims.csv": claims.to_csv(index=False),
        "claims_pairs.csv": pairs.to_csv(index=False),
    }
    written = []
    for name, text in files.items():
        write_text_atomic(tables / name, text)
        written.append(tables / name)
    if figures is not None:
        from wlcli.results.figures import MANY_WORLDS, claims_map, runs_figures

        if len(by_world) > MANY_WORLDS:  # a map's cells: one picture of every cell's claims
            made = claims_map(claims, Path(figures) / "runs_claims_map.png")
            written += [made] if made is not None else []
        else:
            written += runs_figures(by_world, table, pairs, Path(figures))
    return written


def _status(jobs, world: str, out: Path) -> None:
    """Per method: runs finished, searches cut short (a checkpoint, no result yet), runs not begun."""
    from rich.table import Table

    from wlcli.experiment.evolve import CHECKPOINT
    from wlcli.experiment.pipeline import finished

    rows: dict[str, list[int]] = {}
    for job in jobs:
        done = finished(job.folder)
        started = not done and (Path(job.folder) / CHECKPOINT).is_file()
        counts = rows.setdefault(job.method, [0, 0, 0])
        counts[0 if done else (1 if started else 2)] += 1
    table = Table(title=f"runs in {world} under {out}")
    for col in ("method", "finished", "cut short (resumes)", "not begun"):
        table.add_column(col, justify="left" if col == "method" else "right")
    for name, (done, cut, todo) in rows.items():
        table.add_row(name, str(done), str(cut), str(todo))
    console.print(table)
