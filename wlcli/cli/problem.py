"""`wl problem FILE.py`: the paper's methods on a problem of your own (issue 25, docs/own_problem.md)."""

from __future__ import annotations

from pathlib import Path

import typer

from wlcli.cli.app import app
from wlcli.cli.console import console


@app.command()
def problem(
    file: Path = typer.Argument(..., help="A Python file that defines PROBLEM, a wlcli.problems.Problem."),
    method: list[str] = typer.Option(None, "--method", help="A method to run (repeat it); default: every one."),
    seeds: str = typer.Option("1-2", "--seeds", help="Learning seeds, as 1-3 or 1,4."),
    episodes: int = typer.Option(50, "--episodes", help="Held-out episodes per learning."),
    max_steps: int = typer.Option(
        200, "--max-steps", help="Steps at most in a held-out episode (Ant World's are 500)."
    ),
    out: Path = typer.Option(None, "--out", help="Also write the tidy CSV here."),
) -> None:
    """Learn and score the paper's arbiters (W=Q, W-learning, negotiated, collective happiness), a
    lookup-table Q-learner, the problem's own program and random actions on a problem you define."""
    from wlcli.cli.curve import parse_seeds
    from wlcli.problems import METHODS, ProblemError
    from wlcli.problems.compare import compare, markdown
    from wlcli.problems.registry import load_file

    if out is not None and out.is_dir():
        raise ProblemError(f"--out {out}: is a folder; give a file name for the CSV")
    found = load_file(file)
    methods = tuple(method) if method else METHODS
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ProblemError(f"--method {unknown[0]}: allowed are {', '.join(METHODS)}")
    if episodes < 1 or max_steps < 1:
        raise ProblemError(f"--episodes {episodes} / --max-steps {max_steps}: allowed are 1 or more")
    with console.status(f"{found.name}: {len(methods)} methods"):
        tidy = compare(found, methods, parse_seeds(seeds), episodes=episodes, max_steps=max_steps)
    console.print(markdown(tidy), markup=False, highlight=False, soft_wrap=True)
    if out is not None:
        from wlcli.results.store import write_text_atomic

        out.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out, tidy.to_csv(index=False))
        console.print(f"[dim]{out}[/]")
