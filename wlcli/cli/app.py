"""The `wl` application object: its commands register on `app` (each in its own module)."""

from __future__ import annotations

import sys

import typer

try:  # typer >= 0.22 carries its own copy of click
    from typer._click import exceptions as click_errors
except ImportError:  # pragma: no cover
    from click import exceptions as click_errors
from rich.markup import escape
from typer.core import TyperGroup

from wlcli.errors import WlError


def print_error(message: str) -> None:
    """One line on stderr: `error: MESSAGE` (newlines folded), the form every refusal of wl takes."""
    from wlcli.cli.console import err_console

    line = " ".join(str(message).split())
    err_console.print(f"[bold red]error:[/] {escape(line)}", soft_wrap=True, highlight=False)


_NO_ARGS = getattr(click_errors, "NoArgsIsHelpError", ())
"""click 8.2+ raises this for a group called with no arguments: its help is the answer."""


def _empty_value(args: list[str]) -> str | None:
    """The option (or "an argument") given an empty or blank value: no option of wl takes one, and
    typer would read it as a default (`--world ""` the default world, a path "" the current folder)."""
    for i, arg in enumerate(args):
        if arg.startswith("--") and "=" in arg and not arg.partition("=")[2].strip():
            return arg.partition("=")[0]
        if not arg.strip():
            before = args[i - 1] if i > 0 else ""
            return before if before.startswith("-") else "an argument"
    return None


class _Group(TyperGroup):
    """Turns a WlError raised by any command, and click's own usage errors (a bad integer, an unknown
    option), into one line on stderr and exit code 2."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except WlError as err:
            print_error(str(err))
            raise typer.Exit(2) from None

    def main(self, args=None, *rest, standalone_mode: bool = True, **kwargs):
        if not standalone_mode:
            return super().main(args, *rest, standalone_mode=False, **kwargs)
        empty = _empty_value(list(sys.argv[1:] if args is None else args))
        if empty is not None:
            print_error(f"{empty} is empty: give a value, or leave the option out (see --help)")
            sys.exit(2)
        try:
            code = super().main(args, *rest, standalone_mode=False, **kwargs)
        except _NO_ARGS as err:
            print(err.ctx.get_help())
            sys.exit(err.exit_code)
        except click_errors.UsageError as err:
            where = err.ctx.command_path if err.ctx is not None else "wl"
            print_error(f"{where}: {err.format_message()} (see {where} --help)")
            sys.exit(2)
        except click_errors.ClickException as err:
            print_error(err.format_message())
            sys.exit(err.exit_code)
        except WlError as err:  # raised while the options are parsed (a callback), before invoke
            print_error(str(err))
            sys.exit(2)
        except typer.Abort:
            print_error("aborted")
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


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
