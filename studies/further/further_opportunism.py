"""The opportunism measure run by run (issue 24, docs/further.md): for runs 1-5 of W=Q, W-learning and
negotiated W-learning in the default world (results/independent) and the opportunity world
(results/further/runs), each run's found strengths learnt afresh at seed k and watched by
`opportunism_probe` (10 houses x 2,000 steps, one reference set of agents at seed k).
Writes results/tables/further_opportunism.{md,csv}. Run: .venv/bin/python studies/further/further_opportunism.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.experiment.plan import resolve
from wlcli.experiment.probes import opportunism_probe
from wlcli.experiment.runs import read_runs
from wlcli.results.compare import to_markdown
from wlcli.results.stats import interval_estimate
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
CELL = "results/further/opportunity/cells/noise0.30-noslide-walls3/world.toml"
WORLDS = {
    "default": (ROOT / "results" / "independent", "default", "default"),
    "opportunity": (ROOT / "results" / "further" / "runs", "noise0.30-noslide-walls3", str(ROOT / CELL)),
}
rows = []
for label, (out, folder, world) in WORLDS.items():
    runs = read_runs(out, folder)
    for name in ("wq", "w-learning", "negotiated"):
        for k in range(1, 6):
            rec = runs.get(name, {}).get(k)
            if rec is None:
                continue
            weights = ",".join(f"{key}={v:.2f}" for key, v in rec["summary"]["weights"].items())
            plan = resolve(name, weights=weights, seed=k, scale="paper", world=world)
            r = opportunism_probe(plan)
            served = r["served_share"]
            others = sum(v for key, v in served.items() if key != "A_w")
            rows.append(
                {"world": label, "method": name, "run": k, "opportune_share": r["opportune_share"],
                 "served_goal_agents": others, "goal_switches_per_100": r["goal_switches_per_100"]}
            )  # fmt: skip
tidy = pd.DataFrame(rows)
write_text_atomic(ROOT / "results" / "tables" / "further_opportunism.csv", tidy.to_csv(index=False))
show = []
rng = np.random.default_rng(0)
for (label, name), sub in tidy.groupby(["world", "method"], sort=False):
    cells = {}
    for col in ("opportune_share", "served_goal_agents", "goal_switches_per_100"):
        m, lo, hi = interval_estimate(sub[col].to_numpy(float), "mean", rng, resamples=20_000)
        cells[col] = (
            f"{m:.3f} [{lo:.3f}, {hi:.3f}]" if col != "goal_switches_per_100" else f"{m:.1f} [{lo:.1f}, {hi:.1f}]"
        )
    show.append({"world": label, "method": name, "runs": len(sub), **cells})
text = "\n".join(
    [
        "# Opportunism run by run (issue 24, docs/further.md)\n",
        "Per run k (1-5), the run's found strengths learnt afresh at seed k, watched 10 houses x 2,000",
        "steps; shares of steps whose action also serves an agent other than the one obeyed (all of them,",
        "and the goal agents without A_w), and goal switches per 100 steps; mean over runs with a 95%",
        "bootstrap interval. Made by `.venv/bin/python studies/further/further_opportunism.py`"
        " (`make further-runs`).\n",
        to_markdown(pd.DataFrame(show)),
    ]
)
write_text_atomic(ROOT / "results" / "tables" / "further_opportunism.md", text)
print(text)
