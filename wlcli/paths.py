"""Where a command may write, checked before any work starts, and names made safe for paths.

    out = check_out_dir(out, "--out")            # refuses "", a path under a file, an unwritable folder
    write_json_atomic(out / "result.json", rec)  # refuses NaN and inf before anything is written
    folder = out / safe_name(problem.name)       # "../../x" -> "x"

A leaf module: nothing of wl's but the errors, so every layer may use it.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from pathlib import Path

from wlcli.errors import WlError

_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


PACKAGE = Path(__file__).resolve().parent
CHECKOUT = PACKAGE.parent
"""The source checkout holding the package (its recipes/ and results/), where there is one."""


def recipes_dir() -> Path:
    """The shipped recipes: the checkout's recipes/ (a source or editable install), else the copy a
    wheel carries inside the package (wlcli/recipes). Never the working folder's."""
    for folder in (CHECKOUT / "recipes", PACKAGE / "recipes"):
        if (folder / "worlds").is_dir():
            return folder
    raise WlError(f"no recipes shipped with wl: neither {CHECKOUT / 'recipes'} nor {PACKAGE / 'recipes'} exists")


def safe_name(name: str, fallback: str = "unnamed") -> str:
    """`name` as one path component: every run of characters other than letters, digits and
    `._+-` becomes `-`, leading dots and dashes go (no `..`, no hidden file), at most 100 characters.
    An empty result is `fallback`."""
    cleaned = _UNSAFE.sub("-", str(name)).lstrip(".-")[:100].rstrip(".-")
    return cleaned or fallback


def check_out_dir(path: str | Path | None, option: str = "--out") -> Path | None:
    """The folder a command will write into, checked now: not empty, not under a file, creatable and
    writable. Creates nothing; returns the path (None stays None). Raises WlError naming the option."""
    if path is None:
        return None
    text = str(path)
    if not text.strip():
        raise WlError(f"{option} is empty: give a folder to write into")
    folder = Path(text).expanduser()
    if folder.exists() and not folder.is_dir():
        raise WlError(f"{option} {text}: is a file, not a folder")
    existing = folder
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise WlError(f"{option} {text}: {existing} is a file, so no folder can be made under it")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise WlError(f"{option} {text}: {existing} is not writable")
    try:  # os.access says yes for root even where the kernel refuses (e.g. under /proc): try it
        fd, probe = tempfile.mkstemp(prefix=".wl-probe-", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise WlError(f"{option} {text}: cannot write in {existing} ({err.strerror or err})") from None
    return folder


def check_out_file(path: str | Path | None, option: str) -> Path | None:
    """A file a command will write (a figure, a table): its folder checked as `check_out_dir`, and
    the path itself not a folder. Returns the path (None stays None)."""
    if path is None:
        return None
    text = str(path)
    if not text.strip():
        raise WlError(f"{option} is empty: give a file to write")
    target = Path(text).expanduser()
    if target.is_dir():
        raise WlError(f"{option} {text}: is a folder, not a file")
    check_out_dir(target.parent, option)
    return target


def _finite(value, where: str = "") -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise WlError(f"{where or 'a value'} is {value}: a record holds finite numbers only")
    if isinstance(value, dict):
        for k, v in value.items():
            _finite(v, f"{where}.{k}" if where else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _finite(v, f"{where}[{i}]")


def json_text(record, indent: int | None = 2) -> str:
    """`record` as JSON, refusing NaN and inf (not JSON) with the key that holds one."""
    _finite(record)
    return json.dumps(record, indent=indent, allow_nan=False)


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write `text` to a temporary file beside `path`, then rename it over `path`: a reader sees the
    old file or the new one, never half of one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | Path, record, indent: int | None = 2) -> None:
    """`json_text(record)` written atomically: checked whole before the file is touched."""
    write_text_atomic(path, json_text(record, indent) + "\n")
