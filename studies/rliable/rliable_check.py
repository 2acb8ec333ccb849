"""Cross-check of wlcli.results.stats against rliable (issue 23, docs/claims.md).

rliable is not a dependency of wl (docs/dependencies.md); this script needs it in a scratch
environment, next to wl's source:

    python3 -m venv /tmp/rlvenv && /tmp/rlvenv/bin/pip install rliable 'pandas<3'
    PYTHONPATH=. /tmp/rlvenv/bin/python studies/rliable/rliable_check.py

It draws synthetic scores of two methods (10 runs x 3 tasks, and 10 runs x 1 task, the shape of
one world's runs), computes the mean, median and IQM with their 95% stratified-bootstrap
intervals and P(X > Y) with both libraries, and prints them side by side. Point estimates must
agree exactly; the intervals differ only by bootstrap noise (different random streams).
"""

from __future__ import annotations

import numpy as np
from rliable import library as rly
from rliable import metrics

from wlcli.results import stats as S

rng = np.random.default_rng(2026)
rows = []
for tasks in (3, 1):
    x = rng.normal(10.0, 3.0, size=(10, tasks)) + np.arange(tasks) * 5.0
    y = rng.normal(8.0, 2.0, size=(10, tasks)) + np.arange(tasks) * 5.0
    aggs = {
        "mean": metrics.aggregate_mean,
        "median": metrics.aggregate_median,
        "iqm": metrics.aggregate_iqm,
    }
    func = lambda s: np.array([f(s) for f in aggs.values()])  # noqa: E731
    points, intervals = rly.get_interval_estimates(  # rliable's own RandomState
        {"x": x}, func, reps=50_000, random_state=np.random.RandomState(0)
    )
    for i, name in enumerate(aggs):
        ours = S.interval_estimate([x[:, t] for t in range(tasks)], name, np.random.default_rng(1), resamples=50_000)
        rows.append((f"{name}, {tasks} task(s)", points["x"][i], intervals["x"][0, i], intervals["x"][1, i], *ours))
    p_points, p_intervals = rly.get_interval_estimates(
        {"x,y": [x, y]}, metrics.probability_of_improvement, reps=2000, random_state=np.random.RandomState(0)
    )
    ours = S.probability_of_improvement(
        [x[:, t] for t in range(tasks)], [y[:, t] for t in range(tasks)], np.random.default_rng(1), resamples=2000
    )
    lo, hi = np.ravel(p_intervals["x,y"])
    rows.append((f"P(X > Y), {tasks} task(s)", p_points["x,y"], lo, hi, *ours))

print("| statistic | rliable | rliable 95% CI | wl | wl 95% CI |")
print("| --- | --- | --- | --- | --- |")
for name, rp, rlo, rhi, wp, wlo, whi in rows:
    print(f"| {name} | {float(rp):.4f} | [{float(rlo):.3f}, {float(rhi):.3f}] | {wp:.4f} | [{wlo:.3f}, {whi:.3f}] |")
