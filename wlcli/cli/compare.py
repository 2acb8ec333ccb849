"""`wl compare`: the paper's tables from the result records under a folder."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pandas as pd
import typer
from rich.table import Table

from wlcli.cli import app
from wlcli.cli.console import console, err_console
from wlcli.errors import WlError
from wlcli.results import compare as core


@app.command()
def compare(
    runs: Path = typer.Option(Path("results/runs"), "--runs", help="Folder holding run folders with result.json."),
    out: Path = typer.Option(Path("results/tables"), "--out", help="Where the .md and .csv tables go."),
    figures: Path = typer.Option(
        Path("results/figures"), "--figures", help="Where the PNG figures go (the paper's Figures 1 and 3, ours)."
    ),
    no_figures: bool = typer.Option(False, "--no-figures", help="Tables only."),
) -> None:
    """Build the paper's comparison tables (memory, updates, scores beside the paper's) with pandas."""
    if not runs.is_dir():
        raise WlError(f"--runs {runs}: no such folder")
    loaded = core.load_records(runs)
    for folder, why in loaded.skipped:
        err_console.print(f"[yellow]skipped[/] {folder}: {why}", soft_wrap=True, highlight=False)
    tables = {
        "general": core.general_table(),
        "house_robot": core.house_robot_table(loaded),
        "winners": core.winners_table(loaded),
    }
    competition = core.competition_table(loaded)
    if competition is not None:
        tables["competition_length"] = competition
    out.mkdir(parents=True, exist_ok=True)
    for name, df in tables.items():
        _atomic(out / f"{name}.csv", df.to_csv(index=False))
        notes = "".join(f"\n{line}\n" for line in core.house_robot_notes()) if name == "house_robot" else ""
        _atomic(out / f"{name}.md", core.to_markdown(df) + notes)
        _show(name, df)
    if not no_figures:
        from wlcli.results.figures import write_figures

        with console.status("drawing figures"):
            written, notes = write_figures(loaded, figures)
        for note in notes:
            err_console.print(f"[yellow]{note}[/]")
        console.print(f"[dim]{len(written)} figures in {figures}[/]")
    console.print(f"[dim]{len(loaded.records)} records from {runs}; tables in {out}[/]")


def _show(name: str, df: pd.DataFrame) -> None:
    table = Table(title=name.replace("_", " "))
    for col in df.columns:
        table.add_column(str(col), overflow="fold")
    for row in df.astype(object).itertuples(index=False):
        table.add_row(*["-" if v is None or (isinstance(v, float) and pd.isna(v)) else str(v) for v in row])
    console.print(table)


def _atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)
