"""Run folders: the learnt tables beside the exact config that made them, written atomically.

    DIR/config.json   method, strengths, world / learn / evaluate configs, seed, scale, recipe,
                      code commit, package versions, machine, wall time
    DIR/tables.npz    q [C, 1440], w [C, W], strengths [C, 8], counts [C, 4], and for the
                      full-space methods extra_net_W1 ... (net weights) or extra_table

A folder is written under a temporary name and renamed into place, so an interrupted write
leaves no half-written run.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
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


@timed("I/O")
def write_text_atomic(path: str | Path, text: str) -> None:
    """Write `text` to a temporary file beside `path`, then rename it over `path` (wlcli.paths)."""
    paths.write_text_atomic(path, text)


@timed("I/O")
def save_run(folder: str | Path, learnt: Learnt, config: dict) -> Path:
    """Write a run folder atomically; refuses to overwrite an existing folder."""
    folder = Path(folder)
    if folder.exists():
        raise WlError(f"run folder {folder} already exists; choose another --out")
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        (tmp / "config.json").write_text(json.dumps({**config, "provenance": provenance()}, indent=2))
        extra = {f"extra_{k}": v for k, v in learnt.extra.items()}
        np.savez(tmp / "tables.npz", q=learnt.q, w=learnt.w, strengths=learnt.strengths, counts=learnt.counts, **extra)
        os.replace(tmp, folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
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
    search_best: float | None = None,
    search_best_ci: list | None = None,
) -> Path:
    """Write `folder/result.json` (the record `wl compare` reads), via a temporary file and a rename."""
    from datetime import datetime

    from wlcli.results.compare import RESULT_FILE, RESULT_FORMAT

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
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
    fd, tmp = tempfile.mkstemp(prefix=".result.", dir=folder)
    with os.fdopen(fd, "w") as f:
        json.dump(record, f, indent=2)
    os.replace(tmp, folder / RESULT_FILE)
    return folder / RESULT_FILE
