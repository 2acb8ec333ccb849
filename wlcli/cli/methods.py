"""`wl methods`: the registry, with the paper's figures."""

from __future__ import annotations

from rich.table import Table

from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.selection.registry import METHODS


@app.command()
def methods() -> None:
    """List the action-selection methods and the paper's figures for each."""
    table = Table(title="Action-selection methods")
    for col in ("name", "paper §", "memory (symbols)", "paper memory", "paper updates L / E", "paper score"):
        table.add_column(col)
    for m in METHODS.values():
        score = "-" if m.paper_score is None else f"{m.paper_score:.3f}"
        table.add_row(
            m.name,
            m.section,
            m.symbol,
            str(m.paper_memory or "-"),
            f"{m.paper_updates_learning} / {m.paper_updates_exploiting}",
            score,
        )
    console.print(table)
