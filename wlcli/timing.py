"""Where the time goes: wall time per stage, exclusive of nested stages (`wl bench --profile`).

    with stage("scoring"):
        ...

Stages nest: a stage's time excludes the stages opened inside it, so the stages of a run add up
to the time spent in all of them. Timing is off unless `WL_PROFILE` names a file; then each
process appends one JSON line at exit: its command line, its wall time and its stages' seconds.
Timers read the clock only. They touch no generator, and no result depends on them.
"""

from __future__ import annotations

import atexit
import json
import os
import sys
import time
from contextlib import contextmanager

_TOTALS: dict[str, float] = {}
_STACK: list[list] = []  # [name, start, time of nested stages]
_START = time.perf_counter()
ENABLED = bool(os.environ.get("WL_PROFILE"))


@contextmanager
def stage(name: str):
    """Count the wall time inside the block toward `name`, less that of the stages nested in it."""
    if not ENABLED:
        yield
        return
    frame = [name, time.perf_counter(), 0.0]
    _STACK.append(frame)
    try:
        yield
    finally:
        _STACK.pop()
        spent = time.perf_counter() - frame[1]
        _TOTALS[name] = _TOTALS.get(name, 0.0) + spent - frame[2]
        if _STACK:
            _STACK[-1][2] += spent


def totals() -> dict[str, float]:
    """Seconds per stage so far in this process."""
    return dict(_TOTALS)


def _dump() -> None:
    path = os.environ.get("WL_PROFILE")
    if not path or not _TOTALS:
        return
    line = {"argv": sys.argv[1:], "wall_s": time.perf_counter() - _START, "stages": totals()}
    with open(path, "a") as fh:
        fh.write(json.dumps(line) + "\n")


if ENABLED:
    atexit.register(_dump)


def timed(name: str):
    """Decorator: the function's calls count toward stage `name`."""

    def wrap(fn):
        import functools

        @functools.wraps(fn)
        def inner(*args, **kwargs):
            with stage(name):
                return fn(*args, **kwargs)

        return inner

    return wrap
