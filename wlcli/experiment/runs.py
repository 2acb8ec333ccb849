"""Independent runs (`wl runs`, issue 23): N whole pipelines of every method in one world, so that a
claim rests on the spread across learnings, not on one learning's luck.

    jobs = runs_jobs("default", n=10, out="results/independent")
    run_jobs(jobs)                      # resumes job by job; a search cut short from its checkpoint
    table = read_runs("results/independent", "default")     # method -> [record of run 1, 2, ...]

Run k is the single-run comparison of `make reproduce` at seed k: every method learnt, searched
and scored with `--seed k`, so its learning seeds, its search's seeds and its held-out houses are
all children of `SeedSequence(k)` (each method's plan spawns them). Run 1 is therefore the
committed single-run table itself, and runs 2..N are fresh learnings of the same recipes.

The folder, one world a folder, one run a folder, each run laid out as `results/runs`:

    OUT/WORLD/run-01/hand-coded/result.json
    OUT/WORLD/run-01/evolve-wq/result.json      (+ checkpoint.json, best/, search.json)
    ...
    OUT/WORLD/run-10/...

Jobs are ordered run by run, so a session cut short leaves whole runs behind it.
"""

from __future__ import annotations

import json
from pathlib import Path

from wlcli.errors import WlError
from wlcli.experiment.jobs import Job, check_finished, check_record  # noqa: F401 (runs' names)

FIXED = ("hand-coded", "hand-coded-plus", "random")
TRAINED = ("q", "hierarchical", "q-table", "agent-hierarchy")
SEARCHED = ("negotiated", "wq", "w-learning", "collective-happiness", "collective-unhappiness", "w-learning-full")
METHODS = FIXED + TRAINED + SEARCHED
"""Every method of the paper's comparison, in `make reproduce`'s order."""
MAX_RUNS = 1000


def world_label(world: str) -> str:
    """A world's folder name: its preset's name, or a world file's stem (a map cell's `world.toml`:
    its cell's folder name)."""
    if not (world.endswith(".toml") or "/" in world):
        return world
    path = Path(world)
    return path.parent.name if path.stem == "world" and path.parent.name else path.stem


def run_folder(out: str | Path, world: str, k: int) -> Path:
    return Path(out) / world_label(world) / f"run-{k:02d}"


def method_folder(run: str | Path, method: str, searched: bool) -> Path:
    """A method's folder inside a run, named as in results/runs (searches as evolve-METHOD)."""
    return Path(run) / (f"evolve-{method}" if searched else method)


def check_n(n, what: str = "--n") -> int:
    """A number of runs: an integer from 1 to MAX_RUNS, else one WlError saying what is allowed."""
    try:
        value = int(str(n).strip())
    except ValueError:
        raise WlError(f"{what} {n!r} is not a number of runs: allowed is an integer from 1 to {MAX_RUNS}") from None
    if not 1 <= value <= MAX_RUNS:
        raise WlError(f"{what} {value} is out of range: allowed is an integer from 1 to {MAX_RUNS}")
    return value


def check_methods(methods: list[str] | None) -> tuple[str, ...]:
    if not methods:
        return METHODS
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise WlError(f"--methods: {unknown[0]!r} is not a method of the comparison; allowed: {', '.join(METHODS)}")
    return tuple(m for m in METHODS if m in methods)


def runs_jobs(
    world: str,
    n: int,
    out: str | Path,
    methods: list[str] | None = None,
    *,
    first: int = 1,
    repeats: int = 20,
    scale: str = "paper",
) -> list[Job]:
    """Runs first..first+n-1 of every method (or `methods`) in `world`: one job per run and method."""
    from wlcli.recipe import load_world
    from wlcli.selection.registry import get_method

    load_world(world)  # an unknown world is one clear error before anything is written
    n = check_n(n)
    first = check_n(first, "--first")
    chosen = check_methods(methods)
    jobs = []
    for k in range(first, first + n):
        run = run_folder(out, world, k)
        for name in chosen:
            folder = method_folder(run, name, get_method(name).searched)
            jobs.append(Job(str(folder), name, world, k, repeats, scale))
    check_finished(jobs)
    return jobs


def run_number(folder: Path) -> int | None:
    name = folder.name
    if name.startswith("run-") and name[4:].isdigit():
        return int(name[4:])
    return None


def worlds_in(out: str | Path) -> list[str]:
    """The worlds `out` holds runs of (folder names), sorted."""
    root = Path(out)
    if not root.is_dir():
        return []
    return sorted(p.name for p in root.iterdir() if p.is_dir() and any(run_number(q) for q in p.iterdir()))


def read_runs(out: str | Path, world: str) -> dict[str, dict[int, dict]]:
    """Every finished record of `world`'s runs: {method: {run number: result record}}.

    A record that is not its folder's own (another method, world or seed; a score that is not a
    number) or cannot be read is a WlError naming it, so that nothing foreign or damaged is mixed
    into an aggregate. `world` is the folder's name for a preset, or the world file for a file.
    """
    base = Path(out) / world_label(world)
    table: dict[str, dict[int, dict]] = {}
    if not base.is_dir():
        return table
    named = None  # the one world every record of the folder names
    for run in sorted(base.iterdir()):
        k = run_number(run)
        if k is None or not run.is_dir():
            continue
        for path in sorted(run.glob("*/result.json")):
            try:
                rec = json.loads(path.read_text())
            except (OSError, ValueError) as err:
                raise WlError(f"{path}: not a result record ({err})") from None
            named = named or _world_of(rec, world)
            check_record(path, rec, named, k)
            table.setdefault(rec["method"], {})[k] = rec
    return table


def _world_of(rec: dict, world: str) -> str:
    """The world a folder's records must name: the one asked for, or (a folder name standing for a
    world file) the file its records name, when that file's stem is the folder's."""
    from wlcli.results.records import record_world

    made_in = record_world(rec)
    if made_in != world and (made_in.endswith(".toml") or "/" in made_in) and world_label(made_in) == world:
        return made_in
    return world
