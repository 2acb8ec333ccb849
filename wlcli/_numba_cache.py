"""Point numba's on-disk cache at a folder named by a hash of the compiled part of the source.

numba's `cache=True` checks only the file of the function it caches, not the functions it
inlines from other modules: edit `selection/hand_coded.py` and the cached learning loop would
keep running the old program. Keying the cache folder on every source file the compiled code
is made of (`COMPILED`: the world, the agents, the selection programs, the learning loops, the
full-space kernels, and the world's settings) makes any edit there start a clean cache, while an
edit to the command line, the experiments or the tables keeps it (a cold start compiles for
about a minute, docs/engine.md). Must run before numba is imported; a NUMBA_CACHE_DIR set by
the user wins.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

COMPILED = (
    "agents",
    "families",
    "selection",
    "world",
    "config.py",
    "errors.py",
    "timing.py",
    "experiment/crowd.py",
    "experiment/ecosystem.py",
    "problems/kernels.py",
)
"""The package's folders and files that numba compiles, or that the compiled modules import (the
two experiments of issue 24 that carry loops of their own included)."""


def source_digest(package: Path) -> str:
    """A hash of every source file under `COMPILED` in `package`, names included."""
    digest = hashlib.sha256()
    for part in COMPILED:
        root = package / part
        for path in sorted(root.rglob("*.py")) if root.is_dir() else [root]:
            digest.update(path.relative_to(package).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def configure() -> None:
    """Set NUMBA_CACHE_DIR to <user cache>/wlcli/numba-<source hash> unless already set."""
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    package = Path(__file__).resolve().parent
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wlcli"
    os.environ["NUMBA_CACHE_DIR"] = str(base / f"numba-{source_digest(package)}")
