"""Experiment 1 of issue 24 (docs/further.md): W-learning against W=Q in the opportunity world and
in the default world, across independent runs. Reads results/further/runs (`make further-runs`)
and results/independent/default (`make runs`); writes results/tables/further_opportunity.md and
.csv. Run: .venv/bin/python studies/further/further_table.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.experiment.runs import read_runs, worlds_in
from wlcli.results.claims import run_scores
from wlcli.results.compare import to_markdown
from wlcli.results.stats import improvement_verdict, interval_estimate, probability_of_improvement
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
WORLDS = {"default": (ROOT / "results" / "independent", "default")}
for name in worlds_in(ROOT / "results" / "further" / "runs"):
    WORLDS["opportunity"] = (ROOT / "results" / "further" / "runs", name)
PAIRS = (("w-learning", "wq"), ("negotiated", "wq"), ("w-learning", "hand-coded"), ("wq", "hand-coded"))

rows = []
for label, (out, folder) in WORLDS.items():
    runs = read_runs(out, folder)
    for name in ("hand-coded", "wq", "w-learning", "negotiated"):
        if name in runs:
            x = run_scores(runs[name])
            m, lo, hi = interval_estimate(x, "mean", np.random.default_rng(0))
            rows.append({"world": label, "kind": "score", "what": name, "runs": x.size, "value": m, "lo": lo, "hi": hi})
    for a, b in PAIRS:
        if a in runs and b in runs:
            p, lo, hi = probability_of_improvement(run_scores(runs[a]), run_scores(runs[b]), np.random.default_rng(1))
            n = min(len(runs[a]), len(runs[b]))
            verdict = improvement_verdict(lo, hi) if n >= 5 else "too few runs"
            diff = float(run_scores(runs[a]).mean() - run_scores(runs[b]).mean())
            rows.append(
                {"world": label, "kind": "P(X > Y)", "what": f"{a} > {b}", "runs": n, "value": p, "lo": lo, "hi": hi,
                 "mean_difference": diff, "verdict": verdict}
            )  # fmt: skip
tidy = pd.DataFrame(rows)
write_text_atomic(ROOT / "results" / "tables" / "further_opportunity.csv", tidy.to_csv(index=False))
show = []
for r in tidy.itertuples(index=False):
    cell = f"{r.value:.2f} [{r.lo:.2f}, {r.hi:.2f}]"
    extra = "" if r.kind == "score" else f"; difference of means {r.mean_difference:+.2f}; {r.verdict}"
    what = r.what if r.kind == "score" else f"P({r.what})"
    show.append({"world": r.world, "what": what, "runs": r.runs, "value [95% CI]": cell + extra})
text = "\n".join(
    [
        "# Issue 24, experiment 1: opportunity (docs/further.md)\n",
        "Scores (mean across runs) and P(X > Y) across independent runs, run k at seed k, in the",
        "opportunity world (recipes/further/opportunity.toml, calibrated by the plain program alone)",
        "and the default world. Made by `make further-runs` and `make runs`.\n",
        to_markdown(pd.DataFrame(show)),
    ]
)
write_text_atomic(ROOT / "results" / "tables" / "further_opportunity.md", text)
print(text)

from wlcli.results.figures import run_strips  # noqa: E402

groups = {label: {n: run_scores(runs[n]) for n in ("hand-coded", "wq", "w-learning", "negotiated") if n in runs}
          for label, runs in ((label, read_runs(out, folder)) for label, (out, folder) in WORLDS.items())}  # fmt: skip
print(
    run_strips(
        [("Score, per run", groups, "points / 100 steps")],
        ROOT / "results" / "figures" / "further_opportunity.png",
        "Opportunity: W-learning against W=Q, default and opportunity worlds (issue 24, experiment 1)",
    )
)
