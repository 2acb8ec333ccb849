"""`wl map`: the map of worlds (SPEC §9.1): calibrate every cell of a grid by the plain program,
run every method in the cells that land, and write the map's tables and figure."""

from __future__ import annotations

from pathlib import Path

import typer

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.cli.progress import job_progress, run_jobs_with_progress
from wlcli.errors import WlError
from wlcli.paths import check_out_dir

STEPS = ("calibrate", "run", "tables")


@app.command("map")
def map_(
    grid: Path = options.path_option(
        Path("recipes/map/grid.toml"), "--grid", help="The grid file (cells, knobs, methods)."
    ),
    out: Path = options.path_option(
        None,
        "--out",
        help="The map's folder, one folder per cell (default results/map; runs/SCALE/map at another scale).",
    ),
    steps: str = typer.Option(
        ",".join(STEPS), "--steps", help="Which steps, in order: calibrate, run, tables (comma-separated)."
    ),
    cells: str = typer.Option(None, "--cells", help="Only these cells (ids as in OUT/cells, comma-separated)."),
    methods: str = typer.Option(None, "--methods", help="Only these methods of those the grid runs (comma-separated)."),
    tables: Path = options.path_option(
        None,
        "--tables",
        help="Where map.md, map.csv and the rest go (default results/tables, else OUT/tables).",
    ),
    figures: Path = options.path_option(
        None, "--figures", help="Where map.png goes (default results/figures for results/map, else OUT/figures)."
    ),
    cell_runs: Path = options.path_option(
        None,
        "--cell-runs",
        help="The cells' independent runs (`wl runs` of each cell's world.toml), for the fit.",
    ),
    executor: str = typer.Option("local", "--executor", help="local (one job after another) or ray (a task each)."),
    workers: int = typer.Option(0, "--workers", min=0, help="ray: CPUs per task (default 1)."),
    ray_address: str = typer.Option(None, "--ray-address", help="Ray cluster address (default: RAY_ADDRESS)."),
) -> None:
    """Calibrate each cell by hand-coded alone, run every method in the cells that land, tabulate.

    Every step resumes: a calibrated cell is not measured again, a finished run is skipped and a
    search cut short continues from its checkpoint.
    """
    from wlcli.experiment import worldmap as core
    from wlcli.experiment.jobs import pending

    chosen = [s.strip() for s in steps.split(",") if s.strip()]
    bad = [s for s in chosen if s not in STEPS]
    if bad or not chosen:
        raise WlError(f"--steps {steps!r}: allowed are {', '.join(STEPS)} (comma-separated)")
    g = core.load_grid(grid)
    every = [core.cell_id(c) for c in g.cells()]
    only = options.parse_methods(cells, every, "--cells", "cell")
    names = options.parse_methods(methods, g.methods, what=f"method run by {grid}")
    options.check_executor(executor, workers, ray_address)
    if "run" not in chosen and (executor != "local" or workers or ray_address):
        raise WlError("--executor, --workers and --ray-address spread the runs: give them with --steps run")
    committed = Path("results/map")
    out = options.side_default(out, committed, g.scale)
    given_tables, given_figures = tables, figures
    tables = options.beside(tables, out, committed, Path("results/tables"), "tables")
    figures = options.beside(figures, out, committed, Path("results/figures"), "figures")
    if "tables" not in chosen and (given_tables is not None or given_figures is not None or cell_runs is not None):
        raise WlError("--tables, --figures and --cell-runs belong to the tables step; give them with --steps tables")
    if cell_runs is not None and not cell_runs.is_dir():
        raise WlError(f"--cell-runs {cell_runs}: no such folder")
    check_out_dir(out, "--out")
    if "tables" in chosen:
        check_out_dir(tables, "--tables")
        check_out_dir(figures, "--figures")
    shapes = [c for c in g.cells() if not only or core.cell_id(c) in only]
    if "calibrate" in chosen:
        with job_progress() as progress:
            task = progress.add_task("calibrate", total=len(shapes), info="")
            for shape in shapes:
                progress.update(task, info=core.cell_id(shape))
                rec = core.calibrate_cell(g, shape, out)
                note = f"{rec['knobs']} -> {rec['score']:.2f}" if rec["landed"] else f"did not land: {rec['reason']}"
                progress.console.print(f"{rec['cell']}: {note}", highlight=False)
                progress.advance(task)
    if "run" in chosen:
        jobs = core.map_jobs(g, out, names, only)
        todo = pending(jobs)
        console.print(f"{len(jobs)} jobs in the landed cells, {len(todo)} to run ({executor})")
        run_jobs_with_progress(todo, "run", out, executor, workers, ray_address)
    if "tables" in chosen:
        written = write_tables(g, out, tables, figures, cell_runs)
        console.print("[dim]" + ", ".join(map(str, written)) + "[/]")


def write_tables(grid, out: Path, tables: Path, figures: Path, cell_runs: Path | None = None) -> list[Path]:
    """map.md, map.csv, map_calibration.csv, map_claims.csv, the fit to the paper's table (map_fit,
    map_loo; docs/map.md) and figures/map.png from what `out` holds, and the cells' independent runs
    under `cell_runs` (`make map-runs`) where there are any."""
    from wlcli.experiment.worldmap import read_map
    from wlcli.results import maptables as T
    from wlcli.results.figures import map_figure
    from wlcli.results.store import write_text_atomic

    cells = read_map(grid, out)
    tables.mkdir(parents=True, exist_ok=True)
    tidy, cal, claims = T.map_tidy(cells), T.calibration_tidy(cells), T.claims_tidy(cells)
    files = {
        "map.md": T.map_markdown(grid, cells),
        "map.csv": tidy.to_csv(index=False),
        "map_calibration.csv": cal.to_csv(index=False),
        "map_claims.csv": claims.to_csv(index=False),
    }
    runs = T.read_cell_runs(grid, out, cell_runs) if cell_runs is not None and Path(cell_runs).is_dir() else None
    files.update(T.fit_files(grid, cells, runs))
    written = []
    for name, text in files.items():
        write_text_atomic(tables / name, text)
        written.append(tables / name)
    fig = map_figure(tidy, cal, grid, figures / "map.png")
    if fig is not None:
        written.append(fig)
    return written
