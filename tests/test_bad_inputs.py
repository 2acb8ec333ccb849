"""Every command's options given bad values: one line `error: ...`, exit 2, no traceback, nothing written.

The walk is generated from the commands themselves (every option of type number, text or path of
every command, so a new option is walked without a line here): a number gets nan, inf, -1 and a
word; a text gets the empty string; a path the empty string and a folder that cannot be made. The
huge sizes and the unwritable outputs are listed by hand below, since what is too big depends on
the option. Each case runs in-process from a scratch folder, which must stay empty.
"""

from __future__ import annotations

import contextlib
import os
import signal
import typing
from pathlib import Path

import pytest
import typer.main

from wlcli.cli import app, main

REPO = Path(__file__).resolve().parent.parent
GRID = str(REPO / "recipes" / "map" / "grid.toml")

# A valid start for each command: the bad option is added to it, so the refusal is the option's.
BASE: dict[str, list[str]] = {
    "bench": [],
    "compare": ["--runs", "{runs}"],
    "curve": ["--method", "q", "--scale", "quick"],
    "evaluate": ["--method", "wq", "--scale", "quick"],
    "evolve": ["--method", "wq", "--scale", "quick"],
    "methods": [],
    "peer": [],
    "problem": [str(REPO / "wlcli" / "problems" / "ant.py")],  # a file that defines PROBLEM
    "runs": ["--scale", "quick", "--steps", "status"],
    "train": ["--method", "wq", "--scale", "quick"],
    "tune": ["--method", "wq", "--scale", "quick"],
    "watch": ["--method", "wq", "--scale", "quick"],
    "map": ["--grid", GRID, "--steps", "tables"],
    "probe agents": ["--scale", "quick"],
    "probe capacity": ["--scale", "quick"],
    "probe switch": ["--scale", "quick"],
    "probe q-phase": ["--scale", "quick"],
    "probe opportunism": ["--method", "wq", "--scale", "quick"],
    "probe ecosystem": ["--method", "wq", "--scale", "quick"],
    "probe crowd": ["--method", "negotiated"],
}
NUMBER_VALUES = ("nan", "inf", "-1", "abc")
# Options whose value may be negative or a word by design, with the reason (none today).
NOT_WALKED: dict[tuple[str, str], str] = {}


def _commands() -> dict[str, dict[str, tuple[str, type]]]:
    """{command path: {parameter name: (its first flag, its annotated type)}} for every command."""
    root = typer.main.get_command(app)
    infos = [("", c) for c in app.registered_commands]
    for group in app.registered_groups:
        infos += [(group.name + " ", c) for c in group.typer_instance.registered_commands]
    found = {}
    for prefix, info in infos:
        name = prefix + (info.name or info.callback.__name__.rstrip("_").replace("_", "-"))
        command = root
        for part in name.split():
            command = command.commands[part]
        hints = typing.get_type_hints(info.callback)
        found[name] = {
            p.name: (p.opts[0], hints.get(p.name)) for p in command.params if p.opts and p.opts[0].startswith("--")
        }
    return found


COMMANDS = _commands()


def _kind(annotation) -> str | None:
    args = typing.get_args(annotation)
    base = args[0] if typing.get_origin(annotation) is list and args else annotation
    if base is bool:
        return None
    if base in (int, float):
        return "number"
    if base is Path:
        return "path"
    if base is str:
        return "text"
    return None


def _walk_cases():
    for name, params in COMMANDS.items():
        for _, (flag, annotation) in params.items():
            if (name, flag) in NOT_WALKED:
                continue
            kind = _kind(annotation)
            values = {"number": NUMBER_VALUES, "text": ("",), "path": ("", "/proc/wl-no/such")}.get(kind, ())
            for value in values:
                yield pytest.param(name, [flag, value], id=f"{name} {flag} {value!r}")


def test_every_command_is_walked():
    """A command without a valid start here would not be walked at all."""
    assert set(COMMANDS) == set(BASE)


class _TooSlow(Exception):
    pass


def run_wl(argv: list[str], cwd: Path, capsys, seconds: int = 60) -> tuple[int, str, str]:
    """`wl ARGV` in-process from `cwd`: (exit code, stdout, stderr). A case that starts real work
    instead of refusing is stopped after `seconds`."""

    def stop(*_):
        raise _TooSlow(f"wl {' '.join(argv)} did not refuse within {seconds} s")

    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(seconds)
    code = 0
    try:
        with contextlib.chdir(cwd):
            main(argv)
    except SystemExit as exit_:
        code = exit_.code if isinstance(exit_.code, int) else 1
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _records(tmp_path: Path) -> str:
    """A folder of two committed records (a fixed program and a search), copied: `wl compare` may read
    it, and anything written there is seen."""
    runs = tmp_path / "runs"
    for name in ("hand-coded", "evolve-wq"):
        (runs / name).mkdir(parents=True, exist_ok=True)
        source = REPO / "results" / "runs" / name / "result.json"
        (runs / name / "result.json").write_text(source.read_text())
    return str(runs)


def assert_refused(argv: list[str], tmp_path: Path, capsys, expect: str | None = None) -> str:
    scratch = tmp_path / "cwd"
    scratch.mkdir(exist_ok=True)
    before = None
    if "{runs}" in argv:
        runs = _records(tmp_path)
        argv = [runs if a == "{runs}" else a for a in argv]
        before = sorted(Path(runs).rglob("*"))
    code, out, err = run_wl(argv, scratch, capsys)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, f"wl {' '.join(argv)}: exit {code}\n{out[-600:]}\n{err[-1500:]}"
    assert "Traceback" not in err + out, err
    assert len(lines) == 1 and lines[0].startswith("error: "), f"wl {' '.join(argv)}:\n{err}"
    assert not any(scratch.iterdir()), f"wl {' '.join(argv)} wrote {sorted(map(str, scratch.rglob('*')))}"
    if before is not None:
        assert sorted(Path(runs).rglob("*")) == before, f"wl {' '.join(argv)} wrote into --runs"
    if expect is not None:
        assert expect in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize(("command", "bad"), list(_walk_cases()))
def test_walk(command, bad, tmp_path, capsys):
    """The refusal names the option or the bad value (it is that option's, not the start's)."""
    line = assert_refused(command.split() + BASE[command] + bad, tmp_path, capsys)
    flag, value = bad
    assert flag in line or flag.lstrip("-").replace("-", "_") in line or (value and value in line), line


def _under_a_file(tmp_path: Path) -> str:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    return str(blocker / "sub")


# Sizes too big to be meant, outputs that cannot be written, names given twice: (argv, part of the message).
HUGE = "1000000000000"
LISTED = [
    (["evaluate", "--method", "wq", "--steps", HUGE], "evaluate.steps"),
    (["evaluate", "--method", "wq", "--repeats", HUGE], "evaluate.repeats"),
    (["evaluate", "--method", "wq", "--seeds", "20"], "--repeats"),  # the old spelling, with its hint
    (["evaluate", "--method", "wq", "--houses", HUGE], "evaluate.houses"),
    (["evaluate", "--method", "wq", "--set", f"learn.q_steps={HUGE}"], "learn.q_steps"),
    (["train", "--method", "q", "--set", f"learn.trials={HUGE}"], "learn.trials"),
    (["evolve", "--method", "wq", "--population", HUGE], "--population"),
    (["evolve", "--method", "wq", "--generations", HUGE], "--generations"),
    (["evolve", "--method", "wq", "--fitness-repeats", HUGE], "world steps"),
    (["runs", "--n", HUGE, "--steps", "status"], "--n"),
    (["curve", "--method", "q", "--seeds", "1-1000000000"], "--seeds"),
    (["peer", "--seeds", "1-1000000000"], "--seeds"),
    (["probe", "q-phase", "--seeds", "0-5000"], "--seeds"),
    (["bench", "--budget", HUGE], "--budget"),
    (["bench", "--batches", "1,1000000000"], "--batches"),
    (["bench", "--generation", "wq", "--population", HUGE], "--population"),
    (["runs", "--methods", "wq,wq", "--steps", "status"], "twice"),
    (["runs", "--methods", "wq,,negotiated", "--steps", "status"], "empty name"),
    (["curve", "--method", "q", "--seeds", "2,1-3"], "twice"),
    (["map", "--grid", GRID, "--methods", "wq,wq", "--steps", "tables"], "twice"),
    (["bench", "--problem", "ant", "--batches", "8"], "--batches"),
    (["bench", "--problem", "ant", "--generation", "wq"], "--generation"),
    (["bench", "--generation", "wq", "--budget", "5000"], "--budget"),
    (["runs", "--workers", "2", "--steps", "status"], "--workers"),
    (["runs", "--workers", "2", "--steps", "run", "--executor", "local"], "--workers"),
    (["map", "--grid", GRID, "--steps", "tables", "--workers", "3"], "--workers"),
    (["compare", "--workers", "2"], "--workers"),
    (["evolve", "--method", "wq", "--workers", "100000"], "worker processes on this machine"),
    (["evolve", "--problem", "ant", "--method", "wq", "--workers", "100000"], "worker processes on this machine"),
    (["compare", "--scale", "quick"], "--scale"),
    (["evolve", "--method", "wq", "--ray-address", "127.0.0.1:1"], "--ray-address"),
    (["evolve", "--resume", "{runs}", "--seed", "3"], "--seed"),
    (["evolve", "--resume", "{runs}", "--fitness-repeats", "2"], "--fitness-repeats"),
]


@pytest.mark.parametrize(("argv", "expect"), LISTED, ids=[" ".join(a) for a, _ in LISTED])
def test_listed(argv, expect, tmp_path, capsys):
    if argv[0] in ("evaluate", "train", "evolve", "curve", "runs") and "--scale" not in argv and "--resume" not in argv:
        argv = argv + ["--scale", "quick"]
    if argv[0] == "compare" and "--runs" not in argv:
        argv = argv + ["--runs", "{runs}"]
    assert_refused(argv, tmp_path, capsys, expect)


OUTPUTS = [
    ["evaluate", "--method", "wq", "--scale", "quick", "--out"],
    ["train", "--method", "wq", "--scale", "quick", "--out"],
    ["evolve", "--method", "wq", "--scale", "quick", "--out"],
    ["curve", "--method", "q", "--scale", "quick", "--out"],
    ["curve", "--method", "q", "--scale", "quick", "--figure"],
    ["runs", "--scale", "quick", "--steps", "status", "--out"],
    ["runs", "--scale", "quick", "--steps", "tables", "--tables"],
    ["runs", "--scale", "quick", "--steps", "tables", "--figures"],
    ["map", "--grid", GRID, "--steps", "tables", "--out"],
    ["map", "--grid", GRID, "--steps", "tables", "--tables"],
    ["map", "--grid", GRID, "--steps", "tables", "--figures"],
    ["compare", "--runs", "{runs}", "--out"],
    ["compare", "--runs", "{runs}", "--figures"],
    ["tune", "--method", "wq", "--scale", "quick", "--out"],
    ["peer", "--out"],
    ["probe", "agents", "--scale", "quick", "--out"],
    ["probe", "crowd", "--method", "negotiated", "--out"],
]


@pytest.mark.parametrize("argv", OUTPUTS, ids=[" ".join(a[:1] + a[-1:]) for a in OUTPUTS])
def test_unwritable_outputs(argv, tmp_path, capsys):
    """A path under a file, and one under /proc, are refused before any work (the result is not lost)."""
    assert_refused(argv + [_under_a_file(tmp_path)], tmp_path, capsys, "is a file")
    if os.path.isdir("/proc/self"):
        assert_refused(argv + ["/proc/self/wl-out"], tmp_path, capsys)
