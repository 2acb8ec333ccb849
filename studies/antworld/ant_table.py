"""Ant World's table (issue 25, docs/antworld.md): every method of `wlcli.problems` on `ANT`, 5 independent
learnings (learning k at seed k, its 50 held-out episodes of 500 steps at seed 1000 + k, each episode
starting from the same seed for every method), the mean return per episode with a 95% bootstrap
interval over the learnings, memory and updates counted as for the house robot.

Writes results/tables/ant_world.{md,csv}. Run: .venv/bin/python studies/antworld/ant_table.py (2 processes, WORKERS=N
for another number), or `wl compare --problem ant --workers 2`, which runs the same.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from wlcli.experiment.problem_compare import write_tables
from wlcli.problems.ant import ANT

ROOT = Path(__file__).resolve().parents[2]
WORKERS = int(os.environ.get("WORKERS", "2"))
"""Processes the 60 jobs spread over (the rows are the same whatever it is)."""


def main() -> None:
    start = time.perf_counter()

    def report(done: int, total: int, label: str) -> None:
        print(f"[{done}/{total}] {label} ({time.perf_counter() - start:.0f} s)", flush=True)

    _tidy, text = write_tables(ANT, ROOT / "results" / "tables", stem="ant_world", command="wl compare --problem ant",
                               report=report, workers=WORKERS, spec="ant")  # fmt: skip
    print(text)
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":  # the worker processes import this file again
    main()
