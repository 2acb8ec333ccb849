"""Calibration by the plain hand-coded program (SPEC §8): candidate worlds in a written order, or
knobs bisected in a written order (the map of worlds, SPEC §9.1).

    rows = calibrate(candidates, target=8.612, band=1.0)   # candidates: [(label, WorldConfig)]
    landing = calibrate_knobs(score, knobs, 8.612, 0.3, 14)  # knobs: [Knob("p_grow", 0, 0.6), ...]

Each candidate is scored by `hand-coded` over `seeds` x `repeats` protocol repetitions; the
first whose mean lies within `band` of `target` is the one taken. No other method's score
enters: learned scores are predictions to hold against the paper's, never inputs here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wlcli.config import WorldConfig
from wlcli.experiment.collection import LearnConfig, Protocol, evaluate, learn
from wlcli.selection.registry import get_method

PAPER_HAND_CODED = 8.612
"""The paper's score of its strict hierarchy (§3.2)."""


@dataclass(frozen=True)
class Candidate:
    """One measured candidate world."""

    label: str
    world: WorldConfig
    mean: float
    se: float
    n: int
    lands: bool


def score_hand_coded(world: WorldConfig, seeds=(11, 12, 13), repeats: int = 10) -> np.ndarray:
    """Scores [len(seeds) * repeats] of `hand-coded` under the paper's protocol in `world`."""
    method = get_method("hand-coded")
    learnt = learn(method, np.full(8, 0.5), world, LearnConfig(), seed=1)
    protocol = Protocol(repeats=repeats)
    return np.concatenate([evaluate(method, learnt, world, protocol, seed=s).scores.ravel() for s in seeds])


def calibrate(
    candidates: list[tuple[str, WorldConfig]],
    target: float = PAPER_HAND_CODED,
    band: float = 1.0,
    *,
    seeds=(11, 12, 13),
    repeats: int = 10,
    stop_at_first: bool = False,
) -> tuple[list[Candidate], Candidate | None]:
    """Measure the candidates in order; returns (every row measured, the first that lands or None)."""
    rows: list[Candidate] = []
    taken = None
    for label, world in candidates:
        scores = score_hand_coded(world, seeds, repeats)
        mean = float(scores.mean())
        se = float(scores.std(ddof=1) / np.sqrt(scores.size))
        row = Candidate(label, world, mean, se, int(scores.size), abs(mean - target) <= band)
        rows.append(row)
        if row.lands and taken is None:
            taken = row
            if stop_at_first:
                break
    return rows, taken


# --- calibration by bisection (the map of worlds, SPEC §9.1) -------------------------------------
@dataclass(frozen=True)
class Knob:
    """A world rate that calibration may move: bisected over [low, high], the score assumed to rise with it."""

    field: str
    low: float
    high: float


@dataclass
class Landing:
    """Where a calibration ended: `landed`, the knobs' values, the score there, and every point measured."""

    landed: bool
    values: dict
    """Every knob's final value (the closest point when it did not land)."""
    score: float
    trail: list = field(default_factory=list)
    """[(knob, value, score)] in the order measured."""
    reason: str = ""


def bisect_knob(score, low: float, high: float, *, target: float, tolerance: float, iterations: int, trail=None):
    """Bisect one knob for score(value) within target +- tolerance, `score` assumed to rise with it.

    Returns (status, value, score at value): status "landed"; "below" when even `high` scores below
    the band (value = high), "above" when even `low` scores above it (value = low); "unsettled"
    when `iterations` halvings did not land (value = the measured point nearest the target).
    `trail`, a list, gets every (value, score) measured.
    """
    trail = [] if trail is None else trail

    def measure(x: float) -> float:
        y = float(score(x))
        trail.append((x, y))
        return y

    near = lambda y: abs(y - target) <= tolerance  # noqa: E731
    y_low = measure(low)
    if near(y_low):
        return "landed", low, y_low
    if y_low > target:
        return "above", low, y_low
    y_high = measure(high)
    if near(y_high):
        return "landed", high, y_high
    if y_high < target:
        return "below", high, y_high
    for _ in range(iterations):
        mid = round((low + high) / 2.0, 6)  # the value written to the world file is the one measured
        y_mid = measure(mid)
        if near(y_mid):
            return "landed", mid, y_mid
        if y_mid < target:
            low = mid
        else:
            high = mid
    x, y = min(trail, key=lambda p: abs(p[1] - target))
    return "unsettled", x, y


def calibrate_knobs(score, knobs: list[Knob], target: float, tolerance: float, iterations: int) -> Landing:
    """Knob by knob in order, each bisected with the earlier ones where they stopped (`bisect_knob`).

    `score(values)` takes {field: value} for the knobs reached so far; a knob not yet reached is
    left out, so `score` keeps the base world's value for it. Stops at the first knob that lands;
    a knob that cannot land stays at the end of its range the target lies beyond.
    """
    values: dict = {}
    trail: list = []
    status, y = "", float("nan")
    for knob in knobs:
        points: list = []
        status, x, y = bisect_knob(
            lambda v, k=knob: score({**values, k.field: v}),
            knob.low,
            knob.high,
            target=target,
            tolerance=tolerance,
            iterations=iterations,
            trail=points,
        )
        trail += [(knob.field, v, s) for v, s in points]
        values[knob.field] = x
        if status == "landed":
            return Landing(True, values, y, trail)
    reasons = {
        "below": "the score stays below the band with every knob at its high end",
        "above": "the score stays above the band with every knob at its low end",
        "unsettled": "the bisection did not land within its iterations",
    }
    return Landing(False, values, y, trail, reasons.get(status, status))
