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
    problem: str = typer.Option(
        None, "--problem", help="Instead, the methods a problem runs (ant, or a problem file): memory, agents, needs."
    ),
) -> None:
    """List the action-selection methods, the paper's figures for each, and what `--method M` resolves to."""
    from rich.markup import escape

    if problem not in (None, "house"):
        if world != "default":
            from wlcli.problems import ProblemError

            raise ProblemError(f"--world: a house robot option; with --problem {problem} it has no meaning")
        _problem_methods(problem)
        return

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


def _problem_methods(name: str) -> None:
    """`wl methods --problem P`: every method of wlcli.problems on P, what it stores and whether P has what it needs."""
    from rich.markup import escape

    from wlcli.experiment.problem_compare import NAMES, _n_actions
    from wlcli.experiment.problem_search import SEARCHED
    from wlcli.problems import METHODS as PROBLEM_METHODS
    from wlcli.problems.core import FULL_SPACE, memory
    from wlcli.problems.registry import resolve

    found = resolve(name)
    n_actions = _n_actions(found)
    table = Table(title=f"Methods on problem {found.name} (`--problem {name}`)")
    table.add_column("method", no_wrap=True)
    for col in ("name", "memory (values)", "learns from", "strengths searched", "runs here"):
        table.add_column(col)
    for m in PROBLEM_METHODS:
        missing = (m == "program" and found.program is None) or (m == "agent-hierarchy" and found.hierarchy is None)
        if m in ("random", "program"):
            source = "-"
        elif m in ("q", "q-table"):
            source = f"the env's reward, {found.full:,} steps"
        elif m == "hierarchical":
            source = f"the agents' rewards, then its switch the env's, {found.full:,} steps"
        else:
            source = "the agents' rewards" + (f", then {found.full:,} steps" if m in FULL_SPACE else "")
        table.add_row(
            m,
            NAMES[m],
            f"{memory(found, m, n_actions):,}",
            source,
            "yes (wl evolve --problem)" if m in SEARCHED else "-",
            "no: the problem gives no " + ("program" if m == "program" else "hierarchy") if missing else "yes",
        )
    console.print(table)
    agents = ", ".join(f"{a.name} (senses {a.senses}, r {a.strength:g})" for a in found.agents)
    console.print(f"[dim]agents: {escape(agents)}; components {tuple(found.components)}; gamma {found.gamma}[/]")
