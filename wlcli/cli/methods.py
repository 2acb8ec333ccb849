"""`wl methods`: the registry, with the paper's figures."""

from __future__ import annotations

import typer
from rich.table import Table

from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.selection.registry import METHODS


@app.command()
def methods(
    world: str = typer.Option("default", "--world", help="The world whose committed searches give the strengths."),
) -> None:
    """List the action-selection methods, the paper's figures for each, and what `--method M` resolves to."""
    from rich.markup import escape

    from wlcli.experiment import known

    table = Table(title=f"Action-selection methods; `--method M` in world {world}", show_lines=True)
    table.add_column("name", no_wrap=True)
    for col in ("paper §", "memory (symbols)", "paper memory", "paper updates L / E", "paper score"):
        table.add_column(col)
    table.add_column("strengths (--method M)", overflow="fold")
    table.add_column("learning settings", overflow="fold")
    for m in METHODS.values():
        score = "-" if m.paper_score is None else f"{m.paper_score:.3f}"
        learns = m.uses_q or m.full_space
        table.add_row(
            m.name,
            m.section,
            m.symbol,
            str(m.paper_memory or "-"),
            f"{m.paper_updates_learning} / {m.paper_updates_exploiting}",
            score,
            escape(known.weights_source(m.name, m.searched, world)),
            escape(known.settings_source(m.name)) if learns else "n/applicable",
        )
    console.print(table)
    console.print("[dim]--weights paper: the paper's collection; --defaults: untuned settings, strengths all 1[/]")
