"""The map of worlds (SPEC §9.1, `wl map`): a grid of world shapes, each calibrated by the plain
hand-coded program alone, then every method run in every cell that lands.

    grid = load_grid("recipes/map/grid.toml")
    for cell in grid.cells():
        calibrate_cell(grid, cell, out)            # out/cells/ID/calibration.json (+ world.toml)
    run_jobs(map_jobs(grid, out))                  # out/cells/ID/runs/METHOD/result.json

The folder, one cell a folder, so that every piece resumes on its own:

    OUT/cells/ID/calibration.json   every candidate measured, the knobs' values, landed or not
    OUT/cells/ID/world.toml         the calibrated world file (only where the cell landed); every
                                    record of the cell names it as its world
    OUT/cells/ID/runs/METHOD/       a run folder per method (result.json; a search's checkpoint)

No learned score enters a choice here: the grid, the knobs' order and what runs are read from the
grid file, which was committed before any learned method ran in a cell (docs/map.md).

Resumes are checked: a cell's calibration.json is reused only if it was made by this grid's
calibration settings (`calibration_settings`: the cell's shape, the base world, target, tolerance,
repetitions, seeds, iterations and knobs), else one WlError naming the file and the setting; its
runs are checked as every job's (`wlcli.experiment.jobs`). world.toml is written before
calibration.json, which marks the cell done.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from wlcli.config import GlobalReward, WorldConfig
from wlcli.errors import ConfigError, WlError
from wlcli.experiment.calibrate import Knob, calibrate_knobs, score_hand_coded
from wlcli.experiment.jobs import Job
from wlcli.learning import SCALES
from wlcli.recipe import load_world, read_toml
from wlcli.results.store import crash_point, refuse_other_settings, write_json_atomic, write_text_atomic

GRID_KEYS = ("description", "base", "grid", "calibration", "runs")
CALIBRATION_KEYS = ("program", "target", "tolerance", "repetitions", "seed", "confirm_seed", "iterations", "knobs")
RUNS_KEYS = ("seed", "repeats", "scale", "fixed", "trained", "searched")
SHAPE_FIELDS = ("action_noise", "wall_slide", "internal_walls")
"""The grid's axes, in the order a cell's id names them."""
CALIBRATION_FILE = "calibration.json"
WORLD_FILE = "world.toml"
CALIBRATION_FORMAT = 2
"""2: the record holds `settings`, what made it (format 1 records are checked on the fields they hold)."""
MAX_REPETITIONS = 100_000
"""Repetitions of the plain program per point measured (the shipped grid: 100)."""
MAX_ITERATIONS = 50
"""Halvings per knob: 50 bring a knob's interval below 1e-15, where a float stops moving."""
MAX_REPEATS = 10_000
"""Held-out repetitions of each run."""
MAX_CELLS = 1_000
"""Cells of a grid (the shipped grid: 36; each runs every method of [runs])."""


@dataclass(frozen=True)
class Grid:
    """A loaded, checked grid file."""

    path: str
    base: str
    axes: dict
    """{field: [values]} over SHAPE_FIELDS, in the file's order."""
    target: float
    tolerance: float
    repetitions: int
    seed: int
    confirm_seed: int
    iterations: int
    knobs: tuple[Knob, ...]
    runs_seed: int
    repeats: int
    methods: tuple[str, ...]
    """Every method run in a landed cell, fixed programs first, then the trained, then the searched."""
    scale: str = "paper"
    """The runs' sizes (`--scale`): paper, or quick for a smoke run of the whole map."""
    description: str = ""

    def cells(self) -> list[dict]:
        """The cells, the product of the axes in the file's order: [{field: value}]."""
        names = list(self.axes)
        return [dict(zip(names, combo)) for combo in itertools.product(*(self.axes[n] for n in names))]

    def base_world(self) -> WorldConfig:
        return load_world(self.base).config


def cell_id(shape: dict) -> str:
    """A cell's folder name, e.g. noise0.10-slide-walls3 (noise, sliding on/off, internal walls)."""
    slide = "slide" if shape["wall_slide"] else "noslide"
    noise = shape["action_noise"]
    text = f"{noise:.2f}" if round(noise, 2) == noise else f"{noise:g}"  # 0.10 as ever; 0.025 not as 0.03
    return f"noise{text}-{slide}-walls{shape['internal_walls']}"


def _need(table: dict, key: str, kind, where: str):
    if key not in table:
        raise WlError(f"{where}: no {key!r}")
    value = table[key]
    ok = isinstance(value, kind) and not (kind in (int, float, (int, float)) and isinstance(value, bool))
    if not ok:
        names = {int: "an integer", float: "a number", (int, float): "a number", str: "a string", list: "a list"}
        raise WlError(f"{where}: {key} = {value!r} has the wrong type: expected {names.get(kind, kind)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise WlError(f"{where}: {key} = {value} is not a finite number")
    return value


def _unknown(table: dict, allowed: tuple, where: str) -> None:
    bad = [k for k in table if k not in allowed]
    if bad:
        raise WlError(f"{where}: unknown key {bad[0]!r}; allowed: {', '.join(allowed)}")


def load_grid(path: str | Path) -> Grid:
    """Read and check a grid file; anything wrong is one WlError naming the file, the key and what is allowed."""
    from wlcli.selection.registry import METHODS

    path = Path(path)
    data = read_toml(path, "grid file", GRID_KEYS)
    where = f"grid file {path}"
    base = data.get("base", "default")
    if not isinstance(base, str):
        raise WlError(f"{where}: base = {base!r} must name a world preset or file")
    base_world = load_world(base).config
    axes_table = data.get("grid")
    if not isinstance(axes_table, dict) or not axes_table:
        raise WlError(f"{where}: [grid] must be a table of {', '.join(SHAPE_FIELDS)} -> lists of values")
    _unknown(axes_table, SHAPE_FIELDS, f"{where} [grid]")
    axes = {}
    for name in SHAPE_FIELDS:
        values = axes_table.get(name, [getattr(base_world, name)])
        if not isinstance(values, list) or not values:
            raise WlError(f"{where} [grid]: {name} must be a non-empty list of values")
        if len(set(map(str, values))) != len(values):
            raise WlError(f"{where} [grid]: {name} lists a value twice")
        checked = []
        for v in values:
            try:
                checked.append(getattr(WorldConfig.from_dict({**_shape_dict(base_world), name: v}), name))
            except ConfigError as err:
                raise WlError(f"{where} [grid]: {name} value {v!r}: {err}") from None
        axes[name] = checked
    cal = data.get("calibration")
    if not isinstance(cal, dict):
        raise WlError(f"{where}: [calibration] must be a table")
    _unknown(cal, CALIBRATION_KEYS, f"{where} [calibration]")
    cwhere = f"{where} [calibration]"
    program = cal.get("program", "hand-coded")
    if program != "hand-coded":
        raise WlError(f"{cwhere}: program = {program!r}: only hand-coded may calibrate a world (SPEC §8)")
    target = float(_need(cal, "target", (int, float), cwhere))
    tolerance = float(_need(cal, "tolerance", (int, float), cwhere))
    repetitions = _need(cal, "repetitions", int, cwhere)
    iterations = cal.get("iterations", 14)
    seed, confirm = cal.get("seed", 21), cal.get("confirm_seed", 22)
    if tolerance <= 0:
        raise WlError(f"{cwhere}: tolerance = {tolerance} is out of range: allowed is more than 0")
    if not 2 <= repetitions <= MAX_REPETITIONS:
        raise WlError(
            f"{cwhere}: repetitions = {repetitions} is out of range: allowed is 2 to {MAX_REPETITIONS:,} "
            "(each point measured plays that many repetitions of the plain program's protocol)"
        )
    if not isinstance(iterations, int) or isinstance(iterations, bool) or not 1 <= iterations <= MAX_ITERATIONS:
        raise WlError(
            f"{cwhere}: iterations = {iterations!r} is out of range: allowed is an integer from 1 to {MAX_ITERATIONS}"
            " (more halvings cannot move a knob)"
        )
    for key, value in (("seed", seed), ("confirm_seed", confirm)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise WlError(f"{cwhere}: {key} = {value!r} is out of range: allowed is an integer, 0 or more")
    knobs = _knobs(cal.get("knobs"), cwhere)
    runs = data.get("runs", {})
    if not isinstance(runs, dict):
        raise WlError(f"{where}: [runs] must be a table")
    _unknown(runs, RUNS_KEYS, f"{where} [runs]")
    methods: list[str] = []
    for group in ("fixed", "trained", "searched"):
        names = runs.get(group, [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise WlError(f"{where} [runs]: {group} must be a list of method names")
        for n in names:
            if n not in METHODS:
                raise WlError(f"{where} [runs]: unknown method {n!r} in {group}; allowed: {', '.join(METHODS)}")
            searched = METHODS[n].searched
            if searched != (group == "searched"):
                kind = "is searched: list it under searched" if searched else "has no strengths to search"
                raise WlError(f"{where} [runs]: {n} {kind}")
        methods += names
    if "hand-coded" not in methods:
        raise WlError(f"{where} [runs]: fixed must include hand-coded (every ratio of the map is to it)")
    repeats = runs.get("repeats", 20)
    runs_seed = runs.get("seed", 1)
    for key, value, low in (("repeats", repeats, 2), ("seed", runs_seed, 0)):
        if not isinstance(value, int) or isinstance(value, bool) or value < low:
            raise WlError(f"{where} [runs]: {key} = {value!r} is out of range: allowed is an integer, at least {low}")
    if repeats > MAX_REPEATS:
        raise WlError(f"{where} [runs]: repeats = {repeats} is out of range: allowed is 2 to {MAX_REPEATS:,}")
    cells = math.prod(len(v) for v in axes.values())
    if cells > MAX_CELLS:
        raise WlError(
            f"{where} [grid]: {cells:,} cells (the product of the axes' lengths) is too many: allowed is at most "
            f"{MAX_CELLS:,} (each cell is calibrated, then runs {len(methods)} methods)"
        )
    scale = runs.get("scale", "paper")
    if scale not in SCALES:
        raise WlError(f"{where} [runs]: scale = {scale!r} is not allowed: allowed are {', '.join(SCALES)}")
    return Grid(
        str(path),
        base,
        axes,
        target,
        tolerance,
        repetitions,
        seed,
        confirm,
        iterations,
        tuple(knobs),
        runs_seed,
        repeats,
        tuple(methods),
        scale,
        str(data.get("description", "")),
    )


KNOB_FIELDS = ("p_grow", "p_ignite", "p_enter", "p_dirt")
"""World rates calibration may move (SPEC §8)."""


def _knobs(table, where: str) -> list[Knob]:
    if not isinstance(table, list) or not table:
        raise WlError(f"{where}: knobs must be a non-empty list of tables [[calibration.knobs]]")
    knobs = []
    for k in table:
        if not isinstance(k, dict):
            raise WlError(f"{where}: every knob must be a table with field, low and high")
        _unknown(k, ("field", "low", "high"), f"{where} knob")
        name = k.get("field")
        if name not in KNOB_FIELDS:
            raise WlError(f"{where}: knob field {name!r} is not allowed: allowed are {', '.join(KNOB_FIELDS)}")
        low, high = _need(k, "low", (int, float), f"{where} knob {name}"), _need(k, "high", (int, float), where)
        if not 0.0 <= low < high <= 1.0:
            raise WlError(f"{where}: knob {name}: low {low} and high {high} must satisfy 0 <= low < high <= 1")
        knobs.append(Knob(name, float(low), float(high)))
    if len({k.field for k in knobs}) != len(knobs):
        raise WlError(f"{where}: a knob is listed twice")
    return knobs


def _shape_dict(world: WorldConfig) -> dict:
    return {f.name: getattr(world, f.name) for f in fields(WorldConfig) if f.name != "reward"}


def cell_world(grid: Grid, shape: dict, knobs: dict | None = None) -> WorldConfig:
    """The base world with a cell's shape and the knobs' values."""
    return replace(grid.base_world(), **shape, **(knobs or {}))


def calibration_score(grid: Grid, world: WorldConfig, seed: int) -> tuple[float, float]:
    """`hand-coded`'s mean score and its standard error over the grid's repetitions at `seed`."""
    scores = score_hand_coded(world, seeds=(seed,), repeats=grid.repetitions)
    return float(scores.mean()), float(scores.std(ddof=1) / np.sqrt(scores.size))


def calibrate_cell(grid: Grid, shape: dict, out: str | Path, score=None) -> dict:
    """Calibrate one cell (or read its calibration, when done before); writes calibration.json and,
    where it landed, world.toml. `score(world) -> mean` replaces the plain program's (for tests)."""
    folder = Path(out) / "cells" / cell_id(shape)
    done = folder / CALIBRATION_FILE
    if done.is_file():
        return read_calibration(grid, shape, done)
    folder.mkdir(parents=True, exist_ok=True)
    measure = score or (lambda world: calibration_score(grid, world, grid.seed)[0])
    landing = calibrate_knobs(
        lambda values: measure(cell_world(grid, shape, values)),
        list(grid.knobs),
        grid.target,
        grid.tolerance,
        grid.iterations,
    )
    record = {
        "format": CALIBRATION_FORMAT,
        "settings": calibration_settings(grid, shape),
        "cell": cell_id(shape),
        "shape": shape,
        "grid": grid.path,
        "program": "hand-coded",
        "target": grid.target,
        "tolerance": grid.tolerance,
        "repetitions": grid.repetitions,
        "seed": grid.seed,
        "landed": landing.landed,
        "knobs": landing.values,
        "rates": {k.field: getattr(cell_world(grid, shape, landing.values), k.field) for k in grid.knobs},
        "score": landing.score,
        "reason": landing.reason,
        "trail": [{"knob": k, "value": v, "score": s} for k, v, s in landing.trail],
    }
    if landing.landed:
        world = cell_world(grid, shape, landing.values)
        if score is None:
            mean, se = calibration_score(grid, world, grid.confirm_seed)
            record["confirm"] = {"seed": grid.confirm_seed, "mean": mean, "se": se}
        write_text_atomic(folder / WORLD_FILE, world_file_text(grid, shape, world, record))
        crash_point("map.world")
    write_json_atomic(done, record)
    crash_point("map.calibration")
    return record


def calibration_settings(grid: Grid, shape: dict) -> dict:
    """Everything a cell's calibration depends on: the cell, the base world (its every value), and the
    grid's [calibration] (the grid's [runs] and other cells are not part of it)."""
    return {
        "shape": dict(shape),
        "base": grid.base,
        "base_world": grid.base_world().to_dict(),
        "program": "hand-coded",
        "target": grid.target,
        "tolerance": grid.tolerance,
        "repetitions": grid.repetitions,
        "seed": grid.seed,
        "confirm_seed": grid.confirm_seed,
        "iterations": grid.iterations,
        "knobs": [{"field": k.field, "low": k.low, "high": k.high} for k in grid.knobs],
    }


def read_calibration(grid: Grid, shape: dict, path: str | Path) -> dict:
    """A cell's calibration.json, if it was made by this grid's settings for the cell; else one WlError
    naming the file and the first setting that differs. A format 1 record (no `settings`) is checked on
    the settings it holds."""
    path = Path(path)
    try:
        record = json.loads(path.read_text())
        if not isinstance(record, dict) or record.get("format") not in (1, CALIBRATION_FORMAT):
            raise ValueError(f"format {record.get('format') if isinstance(record, dict) else None}")
    except (OSError, ValueError) as err:
        raise WlError(f"{path}: not a calibration of wl's, or damaged ({err}); remove it to calibrate again") from None
    asked = calibration_settings(grid, shape)
    if "settings" in record:
        made = record["settings"]
    else:  # format 1: the shape, target, tolerance, repetitions and seeds it names
        made = {k: record.get(k) for k in ("shape", "program", "target", "tolerance", "repetitions", "seed")}
        if "confirm" in record:
            made["confirm_seed"] = record["confirm"].get("seed")
        asked = {k: asked[k] for k in made}
    refuse_other_settings(
        path, made, asked, "the grid asks", "give another --out, or the grid it was calibrated by to resume it"
    )
    return record


def world_file_text(grid: Grid, shape: dict, world: WorldConfig, record: dict) -> str:
    """A world file (recipes/worlds format) for a calibrated cell: every field of its world, and the
    calibration beside it (reported, never read)."""
    lines = [
        f'description = "Map cell {record["cell"]} of {grid.path}: the {grid.base} world with this shape, '
        f'calibrated by the plain hand-coded program (SPEC §9.1)."',
        "",
        "[world]",
    ]
    for name, value in _shape_dict(world).items():
        lines.append(f"{name} = {_toml(value)}")
    moved = {f.name: getattr(world.reward, f.name) for f in fields(GlobalReward)}
    moved = {k: v for k, v in moved.items() if v != getattr(GlobalReward(), k)}
    if moved:  # the points the base world moved (a world with the default points has no table)
        lines += ["", "[world.reward]"] + [f"{k} = {_toml(v)}" for k, v in moved.items()]
    lines += [
        "",
        "[calibration]",
        'program = "hand-coded"',
        f"grid = {_toml(grid.path)}",
        f"knobs = {_toml(', '.join(f'{k} {v}' for k, v in record['knobs'].items()))}",
        f"hand_coded_mean = {record['score']:.4f}",
        f"repetitions = {grid.repetitions}",
        f"seed = {grid.seed}",
    ]
    if "confirm" in record:
        c = record["confirm"]
        lines += [f"confirm_mean = {c['mean']:.4f}", f"confirm_se = {c['se']:.4f}", f"confirm_seed = {c['seed']}"]
    return "\n".join(lines) + "\n"


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def map_jobs(grid: Grid, out: str | Path, methods: list[str] | None = None, cells: list[str] | None = None) -> list:
    """The jobs of every landed cell (already calibrated): each method into out/cells/ID/runs/NAME."""
    jobs = []
    for shape in grid.cells():
        cid = cell_id(shape)
        if cells and cid not in cells:
            continue
        folder = Path(out) / "cells" / cid
        world_file = folder / WORLD_FILE
        cal_file = folder / CALIBRATION_FILE
        if not cal_file.is_file() or not read_calibration(grid, shape, cal_file)["landed"]:
            continue  # not calibrated yet (a world.toml without calibration.json: cut short), or did not land
        for name in grid.methods:
            if methods and name not in methods:
                continue
            run = folder / "runs" / name
            jobs.append(Job(str(run), name, str(world_file), grid.runs_seed, grid.repeats, grid.scale))
    return jobs


@dataclass
class MapCell:
    """One cell as the tables read it: its shape, calibration and the records of its runs."""

    id: str
    shape: dict
    calibration: dict | None
    records: dict = field(default_factory=dict)
    """method -> result record."""


def read_map(grid: Grid, out: str | Path) -> list[MapCell]:
    """Every cell of the grid with what `out` holds for it (calibration, the runs' records)."""
    from wlcli.results.compare import load_records

    cells = []
    for shape in grid.cells():
        cid = cell_id(shape)
        folder = Path(out) / "cells" / cid
        cal_file = folder / CALIBRATION_FILE
        calibration = read_calibration(grid, shape, cal_file) if cal_file.is_file() else None
        records = {}
        if (folder / "runs").is_dir():
            records = load_records(folder / "runs", str(folder / WORLD_FILE)).records
        cells.append(MapCell(cid, shape, calibration, records))
    return cells
