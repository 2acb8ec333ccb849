"""`make test`'s first step, the kernels compiled in two processes (wlcli/_warm.py): a part that
fails stops it with that part's message, and the parts are commands that run."""

from __future__ import annotations

from wlcli import _warm
from wlcli.cli import app


def test_a_failing_part_stops_with_its_message_and_code(monkeypatch, capsys):
    monkeypatch.setattr(_warm, "PARTS", ((("methods",),), (("methods",), ("evaluate", "--method", "nope"))))
    assert _warm.main() == 2
    err = capsys.readouterr().err
    assert "unknown method 'nope'" in err and "compiling failed" in err


def test_parts_that_run_return_0(monkeypatch, capsys):
    monkeypatch.setattr(_warm, "PARTS", ((("methods",),), (("methods", "--problem", "ant"),)))
    assert _warm.main() == 0
    assert "compiled in" in capsys.readouterr().out


def test_every_part_names_a_command_and_options_it_takes():
    import typer.main

    group = typer.main.get_command(app)
    for part in _warm.PARTS:
        for args in part:
            command = group.commands[args[0]]
            ctx = command.make_context(args[0], list(args[1:]))  # an option it does not take raises
            assert ctx.command is command
