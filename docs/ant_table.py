"""Ant World's table (issue 25, docs/antworld.md): every method of `wlcli.problems` on `ANT`, 5 independent
learnings (learning k at seed k, its 50 held-out episodes of 500 steps at seed 1000 + k, each episode
starting from the same seed for every method), the mean return per episode with a 95% bootstrap interval over the learnings, and
memory counted as for the house robot (the values a method stores).

Writes results/tables/ant_world.{md,csv}. Run: .venv/bin/python docs/ant_table.py (about 2.5 min on one core)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.problems import METHODS
from wlcli.problems.ant import ANT
from wlcli.problems.compare import compare
from wlcli.results.compare import to_markdown
from wlcli.results.stats import interval_estimate, probability_of_improvement
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
SEEDS = (1, 2, 3, 4, 5)
EPISODES, STEPS = 50, 500
NAMES = {
    "random": "Random actions",
    "program": "Hand-coded program (strict hierarchy: flee, home, food)",
    "q-table": "Q-learning (monolithic, lookup table)",
    "wq": "W=Q",
    "w-learning": "W-learning (subspaces)",
    "negotiated": "Negotiated W-learning",
    "collective-happiness": "Max Collective Happiness",
}
q_values = int(sum(ANT.subspace_sizes())) * 9
MEMORY = {"random": 0, "program": 0, "q-table": int(np.prod(ANT.components)) * 9, "wq": q_values,
          "w-learning": q_values + int(sum(ANT.subspace_sizes())), "negotiated": q_values,
          "collective-happiness": q_values}  # fmt: skip

tidy = compare(ANT, METHODS, seeds=SEEDS, episodes=EPISODES, max_steps=STEPS)
tidy["memory"] = tidy.method.map(MEMORY)
write_text_atomic(ROOT / "results" / "tables" / "ant_world.csv", tidy.to_csv(index=False))

rng = np.random.default_rng(0)
program = tidy[tidy.method == "program"].sort_values("seed").mean_return.to_numpy()
rows = []
for method, sub in tidy.groupby("method", sort=False):
    x = sub.sort_values("seed").mean_return.to_numpy()
    m, lo, hi = interval_estimate(x, "mean", rng, resamples=20_000)
    wins = {c[5:]: sub[c].mean() for c in sub.columns if c.startswith("wins_")}
    if method == "program":
        vs = "-"
    else:
        p, plo, phi = probability_of_improvement(x, program, np.random.default_rng(1))
        vs = f"{p:.2f} [{plo:.2f}, {phi:.2f}]"
    rows.append({
        "method": NAMES[method],
        "learnings": len(x),
        "mean return per episode [95% CI]": f"{m:.2f} [{lo:.2f}, {hi:.2f}]",
        "sd across learnings": f"{x.std(ddof=1):.2f}",
        "P(> program)": vs,
        "memory (values)": MEMORY[method],
        "share of steps each agent decided": ", ".join(f"{k} {v:.2f}" for k, v in wins.items())
        if any(v > 0 for v in wins.values()) else "-",
    })  # fmt: skip
text = "\n".join(
    [
        "# Ant World (issue 25, docs/antworld.md)\n",
        f"Every method on Ant World, {len(SEEDS)} independent learnings (learning k at seed k), each scored on",
        f"{EPISODES} held-out episodes of {STEPS} steps (seed 1000 + k; episode e starts alike for every method). The",
        "return per episode: +1 a delivery, -10 a catch. Intervals: bootstrap over the learnings. The plain",
        "program is the problem's calibrating program. Made by `.venv/bin/python docs/ant_table.py` (`make ant`).\n",
        to_markdown(pd.DataFrame(rows)),
    ]
)
write_text_atomic(ROOT / "results" / "tables" / "ant_world.md", text)
print(text)
