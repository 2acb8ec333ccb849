"""Compile the kernels once before the suite, half in each of two processes (`make test`).

With a cold cache, both of pytest-xdist's workers reach the same kernels at about the same time and
compile them side by side, each for itself (the house's exploit loop alone is a minute of compiling).
Here each part of the engine is compiled by one process only, the two parts at once, about three
minutes each on this project's machine: the house robot's tabular loops, its world's step loops (the
bench's) and the problems' compiled driver in one; the full-space family's nets and table in the
other. numba's cache then serves both workers. Nothing is written but the cache (the commands score
and print, they save nothing).

    python -m wlcli._warm
"""

from __future__ import annotations

import subprocess
import sys
import time

PARTS = (
    (
        ("evaluate", "--method", "negotiated", "--scale", "quick", "--repeats", "1", "--json"),
        ("bench", "--json", "--no-methods", "--batches", "1", "--repeats", "1", "--budget", "1000"),
        ("evaluate", "--problem", "ant", "--method", "negotiated", "--episodes", "2"),
    ),
    (
        ("evaluate", "--method", "q", "--scale", "quick", "--repeats", "1", "--json"),
        ("evaluate", "--method", "w-learning-full", "--scale", "quick", "--repeats", "1", "--json"),
        ("evaluate", "--method", "q-table", "--scale", "quick", "--repeats", "1", "--json"),
    ),
)
"""The two parts: each a list of `wl` commands run one after another in one process."""

_RUN = """
import sys
from wlcli.cli import app
for args in {commands!r}:
    try:
        code = app(list(args), standalone_mode=False)
    except SystemExit as err:
        code = err.code
    if code:
        sys.exit(code)
"""


def main() -> int:
    """Run the parts side by side; 0, or the first failing part's exit code (its output printed)."""
    start = time.perf_counter()
    print("compiling the kernels once, in two processes (minutes from nothing, seconds once cached) ...", flush=True)
    procs = [
        subprocess.Popen([sys.executable, "-c", _RUN.format(commands=part)], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
        for part in PARTS
    ]  # fmt: skip
    for proc, part in zip(procs, PARTS):
        _, err = proc.communicate()
        if proc.returncode:
            print(f"compiling failed in `wl {' '.join(part[0])}` ...:\n{err[-3000:]}", file=sys.stderr)
            return proc.returncode
    print(f"compiled in {time.perf_counter() - start:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
