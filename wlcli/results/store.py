"""Run folders: the learnt tables beside the exact config that made them, written atomically.

    DIR/config.json   method, strengths, world / learn / evaluate configs, seed, scale, recipe,
                      code commit, package versions, machine, wall time
    DIR/tables.npz    q [C, 1440], w [C, W], strengths [C, 8], counts [C, 4], and for the
                      full-space methods extra_net_W1 ... (net weights) or extra_table

A folder is written under a temporary name and renamed into place, so an interrupted write
leaves no half-written run. Every record is checked whole before anything is written: a record
holding NaN or inf is refused (`wlcli.paths.json_text`), a missing value is null.

Resumes: `refuse_other_settings(file, made, asked)` is the one check that what a resume picks up
was made by the settings asked for now (a search's checkpoint, a map cell's calibration, a job's
record, a tune's study). `crash_point(name)` marks where a record has just been written: with
WL_KILL_AT=name (or name#N: the N-th time) in the environment the process kills itself there
with SIGKILL, so the tests can cut a run at each such point (tests/test_kill_resume.py).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import signal
import subprocess
import tempfile
from datetime import UTC
from importlib import metadata
from pathlib import Path

import numpy as np

from wlcli import __version__, paths
from wlcli.errors import WlError
from wlcli.learning import Learnt
from wlcli.timing import timed

FORMAT = 2
"""2: worlds with action_noise and wall_slide (runs of format 1 moved deterministically)."""


def provenance() -> dict:
    """Where a result came from: code version and commit, packages, machine."""
    try:
        commit = (
            subprocess.run(
                ["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent, timeout=5
            ).stdout.strip()
            or None
        )
    except (OSError, subprocess.SubprocessError):
        commit = None
    packages = {}
    for name in ("numpy", "numba", "torch", "gymnasium", "pandas"):
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            packages[name] = None
    return {
        "wl_version": __version__,
        "format": FORMAT,
        "git_commit": commit,
        "packages": packages,
        "python": platform.python_version(),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
    }


KILL_AT = os.environ.get("WL_KILL_AT", "")
"""The crash point a test asked this process to die at ("" in every ordinary run)."""
_PASSES: dict[str, int] = {}


def crash_point(name: str) -> None:
    """A record has just been written: die here by SIGKILL if WL_KILL_AT is `name` or `name#N` and this
    is the N-th pass (default the first). A test hook; one string comparison otherwise."""
    if not KILL_AT or not KILL_AT.startswith(name):
        return
    point, _, nth = KILL_AT.partition("#")
    if point != name:
        return
    _PASSES[name] = _PASSES.get(name, 0) + 1
    if _PASSES[name] == int(nth or 1):
        os.kill(os.getpid(), signal.SIGKILL)


def first_difference(made, asked, where: str = ""):
    """The first key (dotted, `ga.population`) where two settings differ, with both values; None if equal.

    A key present on one side only differs (its value on the other side is None)."""
    if isinstance(made, dict) and isinstance(asked, dict):
        for key in list(made) + [k for k in asked if k not in made]:
            found = first_difference(made.get(key), asked.get(key), f"{where}.{key}" if where else str(key))
            if found is not None:
                return found
        return None
    if isinstance(made, (list, tuple)) and isinstance(asked, (list, tuple)) and len(made) == len(asked):
        for i, (a, b) in enumerate(zip(made, asked)):
            found = first_difference(a, b, f"{where}[{i}]")
            if found is not None:
                return found
        return None
    same = made == asked and type(made) is type(asked) or (_number(made) and _number(asked) and made == asked)
    return None if same else (where, made, asked)


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def refuse_other_settings(
    path: str | Path,
    made: dict,
    asked: dict,
    against: str = "this run asks",
    advice: str = "give another --out, or the settings it was made with to resume it",
) -> None:
    """One WlError, naming `path` and the first setting that differs (what it was made with, what is
    asked), unless the settings `made` that `path` was written by are those `asked` now."""
    found = first_difference(made, asked)
    if found is not None:
        key, was, now = found
        raise WlError(f"{path}: made with {key} = {_shown(was)}, but {against} {_shown(now)}; {advice}")


def _shown(value) -> str:
    """A setting's value in at most 80 characters; a longer one keeps its start and its end (a path's
    file name is at its end)."""
    text = json.dumps(value, default=str)
    return text if len(text) <= 80 else text[:37] + "..." + text[-40:]


@timed("I/O")
def write_text_atomic(path: str | Path, text: str) -> None:
    """Write `text` to a temporary file beside `path`, then rename it over `path` (wlcli.paths)."""
    paths.write_text_atomic(path, text)


@timed("I/O")
def write_json_atomic(path: str | Path, record, indent: int | None = 2) -> None:
    """`record` as JSON (NaN and inf refused before anything is written), atomically (wlcli.paths)."""
    paths.write_json_atomic(path, record, indent)


@timed("I/O")
def save_run(folder: str | Path, learnt: Learnt, config: dict) -> Path:
    """Write a run folder atomically; refuses to overwrite an existing folder."""
    folder = Path(folder)
    if folder.exists():
        raise WlError(f"run folder {folder} already exists; choose another --out")
    text = paths.json_text({**config, "provenance": provenance()}) + "\n"  # refused before anything is written
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        (tmp / "config.json").write_text(text)
        extra = {f"extra_{k}": v for k, v in learnt.extra.items()}
        np.savez(tmp / "tables.npz", q=learnt.q, w=learnt.w, strengths=learnt.strengths, counts=learnt.counts, **extra)
        os.replace(tmp, folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    crash_point("run")
    return folder


def load_run(folder: str | Path) -> tuple[Learnt, dict]:
    """Read a run folder written by save_run."""
    folder = Path(folder)
    if not folder.is_dir():
        raise WlError(f"run folder {folder}: no such folder")
    try:
        config = json.loads((folder / "config.json").read_text())
        with np.load(folder / "tables.npz") as data:
            extra = {k.removeprefix("extra_"): data[k] for k in data.files if k.startswith("extra_")}
            learnt = Learnt(config["method"], data["strengths"], data["q"], data["w"], data["counts"], extra)
    except (OSError, ValueError, KeyError) as err:
        raise WlError(f"run folder {folder} is not a wl run or is damaged: {err}") from None
    fmt = config.get("provenance", {}).get("format")
    if fmt != FORMAT:
        raise WlError(f"run folder {folder} was written by another version of wl (format {fmt}, this is {FORMAT})")
    return learnt, config


@timed("I/O")
def save_result(
    folder: str | Path,
    kind: str,
    summary: dict,
    config: dict,
    *,
    search_best: float | None = None,
    search_best_ci: list | None = None,
) -> Path:
    """Write `folder/result.json` (the record `wl compare` reads), via a temporary file and a rename."""
    from datetime import datetime

    from wlcli.results.records import RESULT_FILE, RESULT_FORMAT

    folder = Path(folder)
    record = {
        "kind": kind,
        "format": RESULT_FORMAT,
        "method": summary["method"],
        "summary": summary,
        "search_best": search_best,
        "search_best_ci": search_best_ci,
        "config": config,
        "provenance": provenance(),
        "created": datetime.now(UTC).isoformat(),
    }
    text = paths.json_text(record) + "\n"  # refused (NaN, inf) before anything is written
    folder.mkdir(parents=True, exist_ok=True)
    paths.write_text_atomic(folder / RESULT_FILE, text)
    crash_point("result")
    return folder / RESULT_FILE
