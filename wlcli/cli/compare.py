"""`wl compare`: the paper's tables from the result records under a folder."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console, err_console
from wlcli.errors import WlError
from wlcli.paths import check_out_dir, check_out_file

COMMITTED_RUNS = Path("results/runs")
COMMITTED_TABLES = Path("results/tables")
COMMITTED_FIGURES = Path("results/figures")
"""Where `make reproduce` keeps the paper's comparison: only a compare of those runs writes here by default."""


def _same(a: Path, b: Path) -> bool:
    return Path(a).resolve() == Path(b).resolve()


@app.command()
def compare(
    runs: list[Path] = options.path_option(
        None,
        "--runs",
        help="Folder holding run folders with result.json; repeatable. Default: results/runs, and "
        "results/sensitivity when it exists (the other worlds' runs, for the sensitivity table).",
    ),
    world: str = typer.Option(
        "default", "--world", help="The world whose records the paper's tables show (a preset name or file)."
    ),
    out: Path = options.path_option(
        None,
        "--out",
        help="Where the .md and .csv tables go. Default: results/tables for the committed runs (results/runs), "
        "else RUNS/tables, so a side run never overwrites the committed tables.",
    ),
    figures: Path = options.path_option(
        None,
        "--figures",
        help="Where the PNG figures go (the paper's Figures 1 and 3, ours). Default: results/figures for the "
        "default --out, else OUT/figures, so a side run never redraws the committed figures.",
    ),
    no_figures: bool = typer.Option(False, "--no-figures", help="Tables only."),
    document: Path = options.path_option(
        None,
        "--document",
        help="Also write every table under --out into one Markdown document here (`make reproduce`: docs/results.md).",
    ),
    found: Path = options.path_option(
        None,
        "--found",
        help="Also write the strengths every search among the records found, one WORLD.toml a world, into "
        "this folder (`make reproduce`: recipes/found/strengths, what --method M uses).",
    ),
    rerun: bool = typer.Option(
        False,
        "--rerun",
        help="First run every method that has no record under --runs (default runs/SCALE at a scale other than paper).",
    ),
    scale: str = typer.Option("paper", "--scale", help="Sizes for --rerun: paper, or quick (a pass in minutes)."),
    seed: int = typer.Option(1, "--seed", callback=options.check_seed, help="Root seed of the runs --rerun makes."),
    workers: int = typer.Option(
        0, "--workers", min=0, help="--rerun's searches (or --problem's jobs): worker processes or Ray tasks."
    ),
    executor: str = typer.Option("local", "--executor", help="--rerun's searches (or --problem's jobs): local or ray."),
    ray_address: str = typer.Option(None, "--ray-address", help="Ray cluster address (default: RAY_ADDRESS)."),
    problem: str = options.PROBLEM,
) -> None:
    """Build the paper's comparison tables (memory, updates, scores beside the paper's) with pandas.

    Each table is written twice: Markdown for reading (display names, combined cells) and a tidy
    CSV for programs (method ids, one number per cell). With records from several worlds it also
    writes the sensitivity table: every method's score per world and which of the paper's
    orderings hold there.
    """
    if problem not in (None, "house"):  # every method learnt and scored here: OUT/<problem>_world.{md,csv}
        from wlcli.cli.problem import compare_problem, refuse_house_options
        from wlcli.problems.registry import resolve

        found = resolve(problem)
        refuse_house_options(
            problem, runs=runs, figures=figures, no_figures=no_figures, rerun=rerun,
            world=None if world == "default" else world,
            scale=None if scale == "paper" else scale, seed=None if seed == 1 else seed,
        )  # fmt: skip
        from wlcli.paths import safe_name

        options.check_executor(executor, workers, ray_address)
        out = check_out_dir(out if out is not None else Path("runs") / f"compare-{safe_name(problem)}", "--out")
        compare_problem(found, out, problem, executor=executor, workers=workers, ray_address=ray_address)
        return
    from wlcli.recipe import load_world
    from wlcli.results import compare as core

    if scale != "paper" and not rerun:
        raise WlError(
            f"--scale {scale}: sizes for --rerun's runs; without --rerun the tables show the records as they are"
        )
    options.check_executor(executor, workers, ray_address)
    if (executor != "local" or workers or ray_address) and not rerun:
        raise WlError("--executor, --workers and --ray-address spread --rerun's runs: give them with --rerun")
    given = bool(runs)
    if given:
        runs = list(runs)
    elif rerun and scale != "paper":  # a quick pass never lands among the committed runs
        runs = [Path("runs") / scale]
    else:
        runs = [COMMITTED_RUNS] + ([Path("results/sensitivity")] if Path("results/sensitivity").is_dir() else [])
    committed = _same(runs[0], COMMITTED_RUNS) and scale == "paper"
    if out is None:
        out = COMMITTED_TABLES if committed else runs[0] / "tables"
    if figures is None:
        figures = COMMITTED_FIGURES if _same(out, COMMITTED_TABLES) else out / "figures"
    check_out_dir(out, "--out")
    check_out_dir(found, "--found")
    check_out_file(document, "--document")
    if not no_figures:
        check_out_dir(figures, "--figures")
    if rerun:
        check_out_dir(runs[0], "--runs")
        _rerun(runs[0], scale, seed, workers, executor, ray_address, world)
    for folder in runs:
        if not folder.is_dir():
            raise WlError(f"--runs {folder}: no such folder")
    by_world = core.load_by_world(runs)
    world_key = load_world(world).name
    loaded = core.load_records(runs, world_key)
    for folder, why in loaded.skipped:
        err_console.print(f"[yellow]skipped[/] {folder}: {why}", soft_wrap=True, highlight=False)
    if not loaded.records:
        raise WlError(
            f"--runs {', '.join(map(str, runs))}: no result records of world {world_key} there "
            f"({len(loaded.skipped)} folders skipped); nothing to tabulate"
        )
    # name: (table for reading, tidy table for programs)
    tables = {
        "general": (core.general_table(), core.general_table()),
        "house_robot": (core.house_robot_table(loaded), core.house_robot_tidy(loaded, world_key)),
        "breakdown": (core.breakdown_table(loaded), core.breakdown_tidy(loaded, world_key)),
        "winners": (core.winners_table(loaded), core.winners_table(loaded)),
    }
    competition = core.competition_table(loaded)
    if competition is not None:
        tables["competition_length"] = (competition, competition)
    out.mkdir(parents=True, exist_ok=True)
    for name, (readable, tidy) in tables.items():
        _atomic(out / f"{name}.csv", tidy.to_csv(index=False))
        notes = "".join(f"\n{line}\n" for line in core.house_robot_notes()) if name == "house_robot" else ""
        _atomic(out / f"{name}.md", core.to_markdown(readable) + notes)
        _show(name, readable)
    if found is not None:
        for path in write_found(by_world, found):
            console.print(f"[dim]strengths found: {path}[/]")
    worlds = sorted(w for w in by_world if w and by_world[w].records)
    if len(worlds) > 1:
        sens = core.sensitivity_tidy(by_world)
        orders = core.orderings_tidy(by_world)
        _atomic(out / "sensitivity.csv", sens.to_csv(index=False))
        _atomic(out / "orderings.csv", orders.to_csv(index=False))
        _atomic(out / "sensitivity.md", core.sensitivity_markdown(by_world))
        console.print(f"[dim]sensitivity over {len(worlds)} worlds: {', '.join(worlds)}[/]")
    if not no_figures:
        from wlcli.results.figures import write_figures

        with console.status("drawing figures"):
            written, notes = write_figures(loaded, figures)
        for note in notes:
            err_console.print(f"[yellow]{note}[/]")
        console.print(f"[dim]{len(written)} figures in {figures}[/]")
    console.print(
        f"[dim]{len(loaded.records)} records of world {world_key} from {', '.join(map(str, runs))}; tables in {out}[/]"
    )
    if document is not None:
        from wlcli.paths import write_text_atomic
        from wlcli.results.document import results_document

        write_text_atomic(document, results_document(out))
        console.print(f"[dim]every table in {document}[/]")


def write_found(by_world: dict, folder: Path) -> list[Path]:
    """FOLDER/WORLD.toml for every preset world among `by_world` ({world: loaded records}) with a
    search among its records: the strengths each found (`wlcli.experiment.known.found_text`)."""
    from wlcli.experiment import known
    from wlcli.paths import write_text_atomic

    written = []
    for world, loaded in sorted(by_world.items()):
        if not world or known.found_file(world) is None:
            continue
        searches = {
            name: (rec["summary"]["weights"], known.short(rec["_folder"]))
            for name, rec in loaded.records.items()
            if rec.get("kind") == "evolve"
        }
        if searches:
            folder.mkdir(parents=True, exist_ok=True)
            write_text_atomic(folder / f"{world}.toml", known.found_text(world, searches))
            written.append(folder / f"{world}.toml")
    return written


def _rerun(runs: Path, scale: str, seed: int, workers: int, executor: str, ray_address: str | None, world: str) -> None:
    """Run what `runs` lacks, as `make reproduce` runs it: a search for the searched methods, a train
    and score for the rest, each with its own recipe (`experiment.jobs`). Another world's runs go in
    `runs/<world>`; a search cut short is continued."""
    from wlcli.experiment.collection import SCALES
    from wlcli.experiment.jobs import EXECUTORS, Job, run_jobs
    from wlcli.recipe import load_world
    from wlcli.results import compare as core
    from wlcli.selection.registry import METHODS

    if scale not in SCALES:
        raise WlError(f"--scale {scale!r}: allowed are {', '.join(SCALES)}")
    if executor not in EXECUTORS:
        raise WlError(f"--executor {executor!r}: allowed are {', '.join(EXECUTORS)}")
    world_key = load_world(world).name
    if world_key != core.DEFAULT_WORLD:  # another world's runs go in a folder of their own, never over these
        runs = runs / Path(world_key).stem
    have = core.load_records(runs, world_key).records if runs.is_dir() else {}
    missing = [name for name in core.ROW_ORDER if name not in have]
    console.print(f"--rerun: {len(missing)} missing ({', '.join(missing) or 'none'}), scale {scale}")
    jobs = [
        Job(str(runs / (f"evolve-{name}" if METHODS[name].searched else name)), name, world, seed, None, scale)
        for name in missing
    ]
    run_jobs(jobs, executor, workers, ray_address, on_done=lambda j: console.print(f"[dim]{j.folder}[/]"))


def _show(name: str, df) -> None:
    import pandas as pd

    table = Table(title=name.replace("_", " "))
    for col in df.columns:
        table.add_column(str(col), overflow="fold")
    for row in df.astype(object).itertuples(index=False):
        table.add_row(*["-" if v is None or (isinstance(v, float) and pd.isna(v)) else str(v) for v in row])
    console.print(table)


def _atomic(path: Path, text: str) -> None:
    from wlcli.results.store import write_text_atomic

    write_text_atomic(path, text)
