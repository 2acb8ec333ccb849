"""Compile the kernels once before the suite, half in each of two processes (`make test`).

With a cold cache, both of pytest-xdist's workers reach the same kernels at about the same time and
compile them side by side, each for itself (the house's exploit loop alone is a minute of compiling).
Here each part of the engine is compiled by one process only, the two parts at once, about three
minutes each on this project's machine: the house robot's tabular loops, its world's step loops (the
bench's) and the problems' compiled driver in one; the full-space family's nets and table in the other. numba's cache then serves both
workers. Nothing is written but the cache (the commands score and print, they save nothing).

    python -m wlcli._warm
"""

from __future__ import annotations

import subprocess
import sys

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
        app(list(args), standalone_mode=False)
    except SystemExit as err:
        if err.code:
            sys.exit(err.code)
"""


def main() -> int:
    procs = [
        subprocess.Popen([sys.executable, "-c", _RUN.format(commands=part)], stdout=subprocess.DEVNULL)
        for part in PARTS
    ]
    return max(p.wait() for p in procs)


if __name__ == "__main__":
    sys.exit(main())
