"""Point numba's on-disk cache at a folder named by a hash of the compiled part of the source.

numba's `cache=True` checks only the file of the function it caches, not the functions it
inlines from other modules nor the module constants it freezes into the code: edit
`selection/hand_coded.py` and the cached learning loop would keep running the old program.
Keying the cache folder on every source file the compiled code is made of (`COMPILED`) makes
any edit there start a clean cache, while an edit anywhere else (the command line, the
experiments, the configs, the errors, the timers, the Python side of the world) keeps it: a cold
start compiles for minutes (docs/engine.md). Folders of other keys that nobody has used for a
week are removed (`prune`). Must run before numba is imported; a NUMBA_CACHE_DIR set by the user
wins (and then nothing is pruned).
"""

from __future__ import annotations

import functools
import hashlib
import os
import time
from pathlib import Path

COMPILED = (
    "agents/collection.py",
    "agents/lanes.py",
    "agents/layout.py",
    "agents/nets.py",
    "agents/tables.py",
    "agents/tanh32.py",
    "experiment/ecosystem.py",
    "families/fullspace/kernels.py",
    "families/loops.py",
    "problems/ant_kernels.py",
    "problems/compiled.py",
    "problems/kernels.py",
    "selection/agent_hierarchy.py",
    "selection/arbiters.py",
    "selection/hand_coded.py",
    "selection/hand_coded_plus.py",
    "selection/random_policy.py",
    "selection/registry.py",
    "world/kernels.py",
)
"""The package's files that compiled code is made of: each defines a compiled function (or the
decorator that compiles one), or a module-level value that a compiled function reads and numba
freezes into the code (`selection/registry.py`'s method ids).
`tests/test_numba_cache.py` walks the compiled functions and checks that this is exactly that set.
Not here: `config.py` (a WorldConfig reaches the kernels as arguments, `world/engine.py` fills
them), `errors.py` and `timing.py` (only Python code raises and times), `world/engine.py`, and
`world/layout.py` (its tuples reach the kernels as arguments: a changed tuple is a new signature)."""

KEEP_DAYS = 7
"""A cache folder of another key is removed only when nothing has been written into it, nor a
process started with it, for this many days."""
KEEP_NEWEST = 3
"""Besides the current one, the folders of this many other keys, the most recently used, stay
whatever their age (back to a branch after a holiday without recompiling)."""


def source_digest(package: Path) -> str:
    """A hash of the files `COMPILED` of `package`, names included (a missing one counts as missing)."""
    digest = hashlib.sha256()
    for part in COMPILED:
        digest.update(part.encode())
        path = package / part
        digest.update(path.read_bytes() if path.is_file() else b"\0missing")
    return digest.hexdigest()[:16]


def _is_key(name: str) -> bool:
    """Whether `name` is a cache folder's name, numba-<16 hex digits>."""
    hexes = name[len("numba-") :]
    return name.startswith("numba-") and len(hexes) == 16 and all(c in "0123456789abcdef" for c in hexes)


def _last_used(folder: Path) -> float:
    """When `folder` was last written or started with: the newest mtime of it and its entries.

    numba writes its files one level down (<folder>/<source dir>_<hash>/), which moves that
    entry's mtime; `configure` touches the folder itself at every start."""
    newest = folder.stat().st_mtime
    with os.scandir(folder) as entries:
        for entry in entries:
            newest = max(newest, entry.stat(follow_symlinks=False).st_mtime)
    return newest


def prune(base: Path, current: Path, now: float | None = None) -> list[Path]:
    """Remove the numba-<hash> folders in `base` (not below, not `current`) that have been unused
    for `KEEP_DAYS`, except the `KEEP_NEWEST` most recently used; return those removed.

    A folder is first renamed (atomic), then deleted, so that a process that looks for it later
    finds it absent (numba makes it again) rather than half deleted; a folder another process
    renames first is left to it. Never raises: a cache that cannot be pruned is only bigger."""
    import shutil

    now = time.time() if now is None else now
    found = []
    try:
        with os.scandir(base) as entries:
            for entry in entries:
                if not entry.is_dir(follow_symlinks=False):
                    continue
                if entry.name.startswith(".numba-") and ".pruning-" in entry.name:
                    shutil.rmtree(entry.path, ignore_errors=True)  # left by a prune that was killed
                elif _is_key(entry.name) and entry.name != current.name:
                    try:
                        found.append((_last_used(Path(entry.path)), entry.name))
                    except OSError:
                        continue  # removed meanwhile
    except OSError:
        return []
    removed = []
    for used, name in sorted(found, reverse=True)[KEEP_NEWEST:]:
        if now - used < KEEP_DAYS * 86400:
            continue
        trash = base / f".{name}.pruning-{os.getpid()}"
        try:
            os.rename(base / name, trash)
        except OSError:
            continue  # another process pruned it first, or it cannot be moved
        shutil.rmtree(trash, ignore_errors=True)
        removed.append(base / name)
    return removed


class PackageLocator:
    """numba's cache locator for this package's own files: a function of `wlcli/<dir>/<file>.py` is
    cached under <NUMBA_CACHE_DIR>/wlcli/<dir>, whatever folder the package lies in.

    numba's own locator names the folder by a hash of the source's absolute path, so a fresh clone, a
    git worktree, or the wheel installed in site-packages compiles every kernel again (minutes), into
    the same numba-<hash> folder. That folder is already keyed on the content of every compiled
    file (`source_digest`), and numba checks each file's content hash (`get_source_stamp`) before it
    loads, so copies of the same sources may share what one of them compiled. `configure` lists it
    first in NUMBA_CACHE_LOCATOR_CLASSES, numba's own locators after it for every other file."""

    def __init__(self, py_file: str, lineno: int, path: str) -> None:
        self._py_file, self._lineno, self._path = py_file, lineno, path

    @classmethod
    def from_function(cls, py_func, py_file: str):
        from numba.core import config

        package = Path(__file__).resolve().parent
        try:
            relative = Path(py_file).resolve().relative_to(package)
        except (OSError, ValueError):
            return None  # not one of ours: numba's next locator
        if not config.CACHE_DIR:
            return None
        self = cls(
            py_file, py_func.__code__.co_firstlineno, os.path.join(config.CACHE_DIR, "wlcli", *relative.parts[:-1])
        )
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self

    def ensure_cache_path(self) -> None:
        import tempfile

        os.makedirs(self._path, exist_ok=True)
        tempfile.TemporaryFile(dir=self._path).close()  # writable, as numba's own locators check

    def get_cache_path(self) -> str:
        return self._path

    def get_source_stamp(self):
        st = os.stat(self._py_file)
        return _content_hash(self._py_file, st.st_mtime, st.st_size)

    def get_disambiguator(self) -> str:
        return str(self._lineno)


@functools.cache
def _content_hash(path: str, mtime: float, size: int) -> bytes:
    """A file's sha256 (memoised by its mtime and size, as numba's own stamp is)."""
    return hashlib.sha256(Path(path).read_bytes()).digest()


LOCATORS = (
    f"{__name__}.PackageLocator,UserProvidedCacheLocator,InTreeCacheLocator,UserWideCacheLocator,"
    "IPythonCacheLocator,ZipCacheLocator"
)
"""NUMBA_CACHE_LOCATOR_CLASSES as `configure` sets it: ours for the package's files, then numba's own
default list (numba 0.68's names) for every other file. Set only under numba 0.68, whose setting and
names these are (`_shares_cache`); under another numba each copy of the package compiles for itself."""


def _shares_cache() -> bool:
    """Whether the installed numba is 0.68.x (read from its metadata: numba is not imported yet)."""
    from importlib import metadata

    try:
        return metadata.version("numba").split(".")[:2] == ["0", "68"]
    except metadata.PackageNotFoundError:
        return False


def configure() -> None:
    """Set NUMBA_CACHE_DIR to <user cache>/wlcli/numba-<source hash> unless already set, with
    `PackageLocator` (every copy of these sources shares it), mark it used now, and prune the folders
    of other keys. A NUMBA_CACHE_DIR set by the user wins, with numba's own locators."""
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    package = Path(__file__).resolve().parent
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wlcli"
    current = base / f"numba-{source_digest(package)}"
    os.environ["NUMBA_CACHE_DIR"] = str(current)
    if _shares_cache():
        os.environ.setdefault("NUMBA_CACHE_LOCATOR_CLASSES", LOCATORS)
    try:
        os.utime(current)  # in use: no other process prunes it for KEEP_DAYS
    except OSError:
        pass  # not made yet (numba makes it when it first writes), or not ours to touch
    prune(base, current)
