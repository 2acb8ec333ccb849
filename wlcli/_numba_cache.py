"""Point numba's on-disk cache at a folder named by a hash of this package's source.

numba's `cache=True` checks only the file of the function it caches, not the functions it
inlines from other modules: edit `selection/hand_coded.py` and the cached learning loop would
keep running the old program. Keying the cache folder on every source file of the package
makes any edit start a clean cache. Must run before numba is imported; a NUMBA_CACHE_DIR set by
the user wins.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def configure() -> None:
    """Set NUMBA_CACHE_DIR to <user cache>/wlcli/numba-<source hash> unless already set."""
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    package = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wlcli"
    os.environ["NUMBA_CACHE_DIR"] = str(base / f"numba-{digest.hexdigest()[:16]}")
