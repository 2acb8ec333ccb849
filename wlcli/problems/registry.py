"""Which problem a command runs (`--problem`): `house` (the house robot, on its own compiled engine,
`wlcli.world`), `ant` (Ant World, `wlcli.problems.ant`), or a Python file that defines PROBLEM.

    problem = resolve("ant")            # a wlcli.problems.Problem; None for "house"
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from wlcli.problems.core import Problem, ProblemError

NAMES = ("house", "ant")
"""The problems built in; `house` is the default of every command."""


def resolve(name: str | None) -> Problem | None:
    """The Problem `--problem NAME` names: None for the house robot (its commands' own path), Ant World's
    Problem for `ant`, the PROBLEM a .py file defines; anything else is one ProblemError."""
    if name is None or name == "house":
        return None
    if name == "ant":
        from wlcli.problems.ant import ANT

        return ANT
    if name.endswith(".py"):
        return load_file(Path(name))
    raise ProblemError(f"--problem {name}: allowed are {', '.join(NAMES)}, or a Python file that defines PROBLEM")


def load_file(file: Path) -> Problem:
    """Import a Python file and return the Problem it defines as PROBLEM (checked)."""
    if not file.is_file():
        raise ProblemError(f"{file}: no such file; give a Python file that defines PROBLEM")
    name = f"wl_problem_{file.stem}"
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # as an import does (dataclasses in the file look themselves up here)
    folder = str(file.resolve().parent)
    sys.path.insert(0, folder)  # and a helper module beside it can be imported
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as err:  # the user's file: say where it failed, in one line
        sys.modules.pop(name, None)
        raise ProblemError(f"{file}: importing it failed: {type(err).__name__}: {err}") from None
    finally:
        sys.path.remove(folder)
    found = getattr(module, "PROBLEM", None)
    if not isinstance(found, Problem):
        raise ProblemError(f"{file}: defines no PROBLEM (a wlcli.problems.Problem); found {type(found).__name__}")
    found.check()
    return found
