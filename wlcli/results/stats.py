"""Small pure statistics over repeated scores (rliable style: arrays in, numbers out)."""

from __future__ import annotations

import numpy as np


def bootstrap_ci(scores: np.ndarray, rng: np.random.Generator, level: float = 0.95, resamples: int = 10_000):
    """Percentile bootstrap interval of the mean of `scores` [K]. Returns (low, high).

    With one score the interval is that score on both sides (nothing to resample).
    """
    scores = np.asarray(scores, dtype=np.float64)
    if scores.size == 1:
        return float(scores[0]), float(scores[0])
    idx = rng.integers(0, scores.size, size=(resamples, scores.size))
    means = scores[idx].mean(axis=1)
    tail = (1.0 - level) / 2.0
    return float(np.quantile(means, tail)), float(np.quantile(means, 1.0 - tail))


def split_steps(total: int, parts: int) -> np.ndarray:
    """`total` steps over `parts` houses as evenly as they go: [parts] ints summing to total."""
    base, extra = divmod(total, parts)
    return np.array([base + (1 if j < extra else 0) for j in range(parts)], dtype=np.int64)


# Aggregates across independent runs (issue 23; after Agarwal et al., NeurIPS 2021, and their
# library rliable, reimplemented on numpy, docs/claims.md). Scores come as one array per task
# (a world): `tasks = [runs_of_world_1, runs_of_world_2, ...]`, ragged allowed.


def iqm(scores) -> float:
    """The interquartile mean: the mean of the middle half of the scores, a quarter cut from each end
    (as scipy.stats.trim_mean(x, 0.25): int(0.25 n) scores cut from each side)."""
    x = np.sort(np.asarray(scores, dtype=np.float64).ravel())
    cut = int(0.25 * x.size)
    return float(x[cut : x.size - cut].mean())


AGGREGATES = {"mean": lambda x: float(np.mean(x)), "iqm": iqm, "median": lambda x: float(np.median(x))}
"""The aggregates of a method's runs, by name."""


def _as_tasks(tasks) -> list[np.ndarray]:
    if isinstance(tasks, np.ndarray) and tasks.ndim == 1:
        tasks = [tasks]
    out = [np.asarray(t, dtype=np.float64).ravel() for t in tasks]
    if not out or any(t.size == 0 for t in out):
        raise ValueError("every task needs at least one run")
    return out


def stratified_resample(tasks, rng: np.random.Generator, resamples: int) -> np.ndarray:
    """[resamples, total runs]: each row draws every task's runs with replacement from that task alone
    (the strata), so each resample holds as many runs of each task as the data do."""
    parts = []
    for t in _as_tasks(tasks):
        parts.append(t[rng.integers(0, t.size, size=(resamples, t.size))])
    return np.concatenate(parts, axis=1)


def _batched(name: str, sample: np.ndarray) -> np.ndarray:
    """An aggregate over each row of `sample` [R, n]."""
    if name == "mean":
        return sample.mean(axis=1)
    if name == "median":
        return np.median(sample, axis=1)
    if name == "iqm":
        s = np.sort(sample, axis=1)
        cut = int(0.25 * s.shape[1])
        return s[:, cut : s.shape[1] - cut].mean(axis=1)
    raise ValueError(f"unknown aggregate {name!r}; allowed: {', '.join(AGGREGATES)}")


def interval_estimate(
    tasks, name: str, rng: np.random.Generator, level: float = 0.95, resamples: int = 20_000
) -> tuple[float, float, float]:
    """(point, low, high): an aggregate of all runs of all tasks, with its stratified-bootstrap
    percentile interval. One run: the interval is the point on both sides."""
    ts = _as_tasks(tasks)
    values = np.concatenate(ts)
    point = AGGREGATES[name](values)
    if all(t.size == 1 for t in ts):
        return point, point, point
    boot = _batched(name, stratified_resample(ts, rng, resamples))
    tail = (1.0 - level) / 2.0
    return point, float(np.quantile(boot, tail)), float(np.quantile(boot, 1.0 - tail))


def _p_greater(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + P(X = Y) / 2 for the last axes' empirical distributions (the Mann-Whitney U / nm);
    x [..., n], y [..., m]."""
    diff = x[..., :, None] - y[..., None, :]
    return ((diff > 0).mean(axis=(-2, -1))) + 0.5 * ((diff == 0).mean(axis=(-2, -1)))


def probability_of_improvement(
    x_tasks, y_tasks, rng: np.random.Generator, level: float = 0.95, resamples: int = 20_000
) -> tuple[float, float, float]:
    """(P, low, high): the probability that a run of X scores above a run of Y in a task, averaged over
    the tasks (ties count half), with a bootstrap interval that resamples X's and Y's runs
    independently within each task."""
    xs, ys = _as_tasks(x_tasks), _as_tasks(y_tasks)
    if len(xs) != len(ys):
        raise ValueError("X and Y need the same tasks")
    point = float(np.mean([_p_greater(x, y) for x, y in zip(xs, ys)]))
    if all(x.size == 1 and y.size == 1 for x, y in zip(xs, ys)):
        return point, point, point
    boot = np.zeros(resamples)
    for x, y in zip(xs, ys):
        chunk = max(1, 20_000_000 // (x.size * y.size))  # bounds the [chunk, n, m] comparisons in memory
        for start in range(0, resamples, chunk):
            r = min(chunk, resamples - start)
            bx = x[rng.integers(0, x.size, size=(r, x.size))]
            by = y[rng.integers(0, y.size, size=(r, y.size))]
            boot[start : start + r] += _p_greater(bx, by)
    boot /= len(xs)
    tail = (1.0 - level) / 2.0
    return point, float(np.quantile(boot, tail)), float(np.quantile(boot, 1.0 - tail))


def performance_profile(tasks, thresholds: np.ndarray) -> np.ndarray:
    """The fraction of runs scoring above each threshold, averaged over tasks: [len(thresholds)]."""
    ts = _as_tasks(tasks)
    tau = np.asarray(thresholds, dtype=np.float64)
    return np.mean([(t[None, :] > tau[:, None]).mean(axis=1) for t in ts], axis=0)


def improvement_verdict(low: float, high: float) -> str:
    """A claim 'X > Y' from P(X > Y)'s interval: holds (above 1/2), reversed (below), else undecided."""
    if low > 0.5:
        return "holds"
    if high < 0.5:
        return "reversed"
    return "undecided"


def runs_to_decide(p: float, low: float, high: float, runs: int) -> float:
    """How many runs per method would make P's interval clear 1/2, were P and the spread what they
    are now: the interval's reach toward 1/2 (P - low above 1/2, high - P below) shrinks as
    1/sqrt(runs), so runs * (reach / |P - 1/2|)^2, rounded up, and at least one more than now; inf
    where P is 1/2 (no difference measured) or the answer passes a million runs."""
    gap = abs(p - 0.5)
    if gap < 1e-9:  # P averaged over worlds can miss 1/2 by a rounding error
        return float("inf")
    reach = (p - low) if p > 0.5 else (high - p)
    need = runs * (reach / gap) ** 2
    if need > 1e6:
        return float("inf")
    return float(max(runs + 1, int(np.ceil(need - 1e-9))))  # an open claim needs more
