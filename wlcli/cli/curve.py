"""`wl curve`: learning curves of the nets (issue 21), a tidy CSV and a figure."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.cli.options import parse_seeds
from wlcli.errors import WlError
from wlcli.paths import check_out_dir, check_out_file


@app.command()
def curve(
    method: str = options.METHOD,
    recipe: str = options.RECIPE,
    weights: str = options.WEIGHTS,
    strengths_from: Path = options.path_option(
        None, "--strengths-from", help="Learn with the strengths of a saved search (a folder of `wl evolve`)."
    ),
    seeds: str = typer.Option("1,2,3", "--seeds", help="Learning seeds, e.g. 1,2,3 or 1-5: one curve each."),
    every: int = typer.Option(10, "--every", help="Score every this many trials (q, hierarchical) or replay sweeps."),
    repeats: int = typer.Option(20, "--repeats", help="Protocol repetitions behind each point."),
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    defaults: bool = options.DEFAULTS,
    out: Path = options.path_option(
        None, "--out", help="Folder of the curves' CSVs, METHOD.csv (default results/curves, or runs/SCALE/curves)."
    ),
    figure: Path = options.path_option(
        None, "--figure", help="Draw every curve under --out into this PNG (e.g. results/figures/learning_curves.png)."
    ),
) -> None:
    """Held-out score against experience, one curve per learning seed: does more experience help?"""
    import pandas as pd

    from wlcli.experiment.curves import COLUMNS, learning_curve
    from wlcli.experiment.plan import resolve
    from wlcli.results.store import write_text_atomic

    seed_list = parse_seeds(seeds)
    out = check_out_dir(options.side_default(out, Path("results/curves"), scale), "--out")
    check_out_file(figure, "--figure")
    if every < 1:
        raise WlError(f"--every {every} is out of range: allowed is 1 or more")
    if repeats < 2:
        raise WlError(f"--repeats {repeats} is out of range: allowed is at least 2 (an interval needs two)")
    plan = resolve(
        method,
        weights=weights,
        recipe=recipe,
        seed=seed_list[0],
        scale=scale,
        repeats=repeats,
        sets=sets,
        world=world,
        defaults=defaults,
    )
    if strengths_from is not None:
        from wlcli.experiment.tune import strengths_from as saved
        from wlcli.recipe import recipes_dir

        plan.weights, source = saved(str(strengths_from), plan.method.name, (recipes_dir().parent,))
        console.print(f"[dim]strengths from {source}[/]")
    table = Table(title=f"{plan.method.name}: held-out score per 100 steps, {repeats} repetitions a point")
    for col in ("seed", "checkpoint", "interactions", "score [95% CI]"):
        table.add_column(col, justify="right")

    def show(p):
        table.add_row(
            str(p.seed),
            f"{p.checkpoint} {p.unit}",
            f"{p.interactions:,}",
            f"{p.score:.2f} [{p.ci_low:.2f}, {p.ci_high:.2f}]",
        )
        console.print(f"seed {p.seed}, {p.checkpoint} {p.unit}: {p.score:.2f}", highlight=False)

    points = learning_curve(plan, seed_list, every, on_point=show)
    frame = pd.DataFrame([p.__dict__ for p in points], columns=COLUMNS)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{plan.method.name}.csv"
    write_text_atomic(path, frame.to_csv(index=False))
    console.print(table)
    console.print(f"[dim]{path}[/]")
    if figure is not None:
        from wlcli.results.figures import learning_curves

        drawn = learning_curves(out, figure, references(plan.world_name))
        console.print(f"[dim]{drawn}[/]" if drawn else "[yellow]no curves to draw[/]")


def references(world: str) -> dict:
    """The fixed programs' held-out scores in `world` from results/runs and results/sensitivity, if there."""
    from wlcli.results.compare import load_records

    roots = [p for p in (Path("results/runs"), Path("results/sensitivity")) if p.is_dir()]
    if not roots:
        return {}
    records = load_records(roots, world).records
    return {n: records[n]["summary"]["score_per_100"] for n in ("hand-coded", "random") if n in records}
