"""The `wl` command line. Only this package imports typer and rich.

Each command lives in its own module and registers itself on `app`; domain errors
(`WlError`) become one clear line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import sys

from wlcli.cli import (  # noqa: F401  (each registers its command)
    bench,
    compare,
    curve,
    evaluate,
    evolve,
    methods,
    peer,
    probe,
    problem,
    runs,
    train,
    tune,
    watch,
    worldmap,
)
from wlcli.cli.app import app, print_error
from wlcli.errors import WlError

__all__ = ["app", "main"]


def main(argv: list[str] | None = None) -> None:
    """Entry point of the `wl` script."""
    try:
        app(args=argv, standalone_mode=True)
    except WlError as err:
        print_error(str(err))
        sys.exit(2)
