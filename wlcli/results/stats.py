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
