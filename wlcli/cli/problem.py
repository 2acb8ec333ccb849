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
    import importlib.util
    import sys

    from wlcli.cli.curve import parse_seeds
    from wlcli.problems import METHODS, Problem, ProblemError
    from wlcli.problems.compare import compare, markdown

    if not file.is_file():
        raise ProblemError(f"{file}: no such file; give a Python file that defines PROBLEM")
    if out is not None and out.is_dir():
        raise ProblemError(f"--out {out}: is a folder; give a file name for the CSV")
    name = f"wl_problem_{file.stem}"
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # as an import does (dataclasses in the file look themselves up here)
    sys.path.insert(0, str(file.resolve().parent))  # and a helper module beside it can be imported
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as err:  # the user's file: say where it failed, in one line
        sys.modules.pop(name, None)
        raise ProblemError(f"{file}: importing it failed: {type(err).__name__}: {err}") from None
    finally:
        sys.path.remove(str(file.resolve().parent))
    found = getattr(module, "PROBLEM", None)
    if not isinstance(found, Problem):
        raise ProblemError(f"{file}: defines no PROBLEM (a wlcli.problems.Problem); found {type(found).__name__}")
    methods = tuple(method) if method else METHODS
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ProblemError(f"--method {unknown[0]}: allowed are {', '.join(METHODS)}")
    if episodes < 1 or max_steps < 1:
        raise ProblemError(f"--episodes {episodes} / --max-steps {max_steps}: allowed are 1 or more")
    found.check()
    with console.status(f"{found.name}: {len(methods)} methods"):
        tidy = compare(found, methods, parse_seeds(seeds), episodes=episodes, max_steps=max_steps)
    console.print(markdown(tidy), markup=False, highlight=False, soft_wrap=True)
    if out is not None:
        from wlcli.results.store import write_text_atomic

        out.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out, tidy.to_csv(index=False))
        console.print(f"[dim]{out}[/]")
