"""Calibration by the plain hand-coded program (SPEC §8): candidate worlds in a written order.

    rows = calibrate(candidates, target=8.612, band=1.0)   # candidates: [(label, WorldConfig)]

Each candidate is scored by `hand-coded` over `seeds` x `repeats` protocol repetitions; the
first whose mean lies within `band` of `target` is the one taken. No other method's score
enters: learned scores are predictions to hold against the paper's, never inputs here.
"""

from __future__ import annotations

from dataclasses import dataclass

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
