"""The fit of a map to the paper's table (issue 37, docs/map.md "The fit to the paper's table"):
map_fit.{md,csv} and map_loo.{md,csv} from a map's records and, where there are any, the
independent runs `wl runs` made of its cells (`make map-runs`). `make map-fit` runs it.

Run: .venv/bin/python docs/map_fit.py [GRID OUT RUNS TABLES]
     (defaults: recipes/map/grid.toml results/map results/map-runs results/tables)
"""

from __future__ import annotations

import sys
from pathlib import Path

from wlcli.errors import WlError
from wlcli.experiment.worldmap import load_grid, read_map
from wlcli.results import maptables as T

DEFAULTS = ("recipes/map/grid.toml", "results/map", "results/map-runs", "results/tables")


def main(argv: list[str]) -> int:
    if len(argv) not in (0, len(DEFAULTS)):
        print(f"usage: map_fit.py [GRID OUT RUNS TABLES] (all four or none; defaults {' '.join(DEFAULTS)})")
        return 2
    grid_file, out, runs_out, tables = argv or DEFAULTS
    try:
        grid = load_grid(grid_file)
        if not (Path(out) / "cells").is_dir():
            raise WlError(f"{out}: no map here (no cells/ folder); run `wl map --grid {grid_file} --out {out}` first")
        runs = T.read_cell_runs(grid, out, runs_out) if Path(runs_out).is_dir() else None
        written = T.write_fit_tables(grid, read_map(grid, out), tables, runs)
    except WlError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(", ".join(map(str, written)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
