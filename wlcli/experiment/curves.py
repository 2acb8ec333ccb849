"""Learning curves (issue 21): a method's held-out score against its experience, over learning seeds.

    rows = learning_curve(plan, seeds=[1, 2, 3], every=10)   # tidy rows, one per seed x checkpoint

`q` and the `hierarchical` switch are scored after every `every` trials, `w-learning-full` after
every `every` replay sweeps. A point is the protocol's score of the collection as it stood at that
checkpoint, on the houses `wl evaluate` would score it on with the same seed: the curve's point at
k trials equals `wl evaluate --set learn.trials=k` (tests/test_curves.py), since learning the first
k trials of a longer run is learning k trials.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from wlcli.errors import WlError
from wlcli.experiment.collection import evaluate, summary
from wlcli.experiment.plan import Plan
from wlcli.learning import child, root

CURVE_METHODS = ("q", "hierarchical", "w-learning-full")
COLUMNS = ("method", "world", "seed", "unit", "checkpoint", "interactions", "updates", "score", "ci_low", "ci_high")


@dataclass(frozen=True)
class CurvePoint:
    """One checkpoint of one learning: what it had learnt from, and its score there."""

    method: str
    world: str
    seed: int
    unit: str
    """What a checkpoint counts: trials (q, hierarchical) or sweeps (w-learning-full's replays)."""
    checkpoint: int
    interactions: int
    """World steps of the nets' own experience so far (the trials' steps, or the remembered run's)."""
    updates: int
    """Replayed net updates so far."""
    score: float
    ci_low: float
    ci_high: float


def learning_curve(plan: Plan, seeds: list[int], every: int, on_point=None) -> list[CurvePoint]:
    """Learn the plan's method once per seed, scoring it at every `every` checkpoints (and the last)."""
    from wlcli.families.fullspace.methods import learn_full

    m = plan.method
    if m.name not in CURVE_METHODS:
        raise WlError(f"--method {m.name}: curves are drawn for {', '.join(CURVE_METHODS)} (the nets)")
    if every < 1:
        raise WlError(f"--every {every} is out of range: allowed is at least 1")
    unit = "sweeps" if m.name == "w-learning-full" else "trials"
    last = plan.learn.wfull_sweeps if unit == "sweeps" else plan.learn.trials
    points: list[CurvePoint] = []
    for seed in seeds:
        seeded = replace(plan, seed=seed)

        def checkpoint(k, learnt, interactions, updates, *, seeded=seeded, seed=seed):
            if k % every and k != last:
                return
            ev = evaluate(m, learnt, seeded.world, seeded.protocol, seed)
            out = summary(m, learnt, ev, 0, seed, world=seeded.world)
            point = CurvePoint(
                m.name, plan.world_name, seed, unit, k, interactions, updates, out["score_per_100"], *out["ci95"]
            )
            points.append(point)
            if on_point is not None:
                on_point(point)

        learn_full(
            m,
            np.atleast_2d(seeded.weights),
            seeded.world,
            seeded.learn,
            [child(root(seed), 0, 0)],
            checkpoint=checkpoint,
        )
    return points
