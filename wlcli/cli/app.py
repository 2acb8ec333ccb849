"""The `wl` application object: its commands register on `app` (each in its own module)."""

from __future__ import annotations

import typer
from rich.markup import escape
from typer.core import TyperGroup

from wlcli.errors import WlError


class _Group(TyperGroup):
    """Turns a WlError raised by any command into one line on stderr and exit code 2."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except WlError as err:
            from wlcli.cli.console import err_console

            err_console.print(f"[bold red]error:[/] {escape(str(err))}", soft_wrap=True, highlight=False)
            raise typer.Exit(2) from None


app = typer.Typer(
    cls=_Group,
    name="wl",
    help="Humphrys (1996), Action Selection methods using Reinforcement Learning: the house robot, runnable.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root() -> None:
    """Humphrys (1996) action selection, re-run: world, agents, methods, search, tables."""
