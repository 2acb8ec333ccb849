"""Ant World with its strengths searched (issue 25, docs/antworld.md): for W=Q, W-learning, negotiated
W-learning and Max Collective Happiness, `wlcli.problems.search.search_strengths` at seeds 1-5
(population 10, 6 generations; the pick held out on the 50 episodes `make ant` scores), beside the
set strengths of results/tables/ant_world.csv and the plain program.

Writes results/tables/ant_world_searched.{md,csv}. Run: .venv/bin/python studies/antworld/ant_search.py
(two processes; about 4.6 min on 2 cores)
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.problems.search import SEARCHED, search_strengths
from wlcli.results.compare import to_markdown
from wlcli.results.stats import improvement_verdict, interval_estimate, probability_of_improvement
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
SEEDS = (1, 2, 3, 4, 5)
POPULATION, GENERATIONS = 10, 6


def job(args):
    from wlcli.problems.ant import ANT

    method, seed = args
    r = search_strengths(ANT, method, seed=seed, population=POPULATION, generations=GENERATIONS)
    return {"method": method, "seed": seed, "mean_return": r["held_out"]["mean_return"],
            **{f"r_{k}": v for k, v in r["strengths"].items()},
            **{f"wins_{k}": v for k, v in r["held_out"]["win_share"].items()}}  # fmt: skip


if __name__ == "__main__":
    jobs = [(m, k) for m in SEARCHED for k in SEEDS]
    jobs.sort(key=lambda j: j[0] != "w-learning")  # the longest first
    with ProcessPoolExecutor(2) as pool:
        tidy = pd.DataFrame(list(pool.map(job, jobs))).sort_values(["method", "seed"])
    write_text_atomic(ROOT / "results" / "tables" / "ant_world_searched.csv", tidy.to_csv(index=False))
    set_ = pd.read_csv(ROOT / "results" / "tables" / "ant_world.csv")
    program = set_[set_.method == "program"].sort_values("seed").mean_return.to_numpy()
    rng = np.random.default_rng(0)
    rows = []
    for method in SEARCHED:
        x = tidy[tidy.method == method].sort_values("seed").mean_return.to_numpy()
        y = set_[set_.method == method].sort_values("seed").mean_return.to_numpy()
        m, lo, hi = interval_estimate(x, "mean", rng, resamples=20_000)
        my, _, _ = interval_estimate(y, "mean", rng, resamples=20_000)
        p, plo, phi = probability_of_improvement(x, program, np.random.default_rng(1))
        q, qlo, qhi = probability_of_improvement(x, y, np.random.default_rng(2))
        sub = tidy[tidy.method == method]
        strengths = ", ".join(f"{c[2:]} {sub[c].mean():.2f}" for c in sub.columns if c.startswith("r_"))
        rows.append({
            "method": method, "learnings": len(x), "searched [95% CI]": f"{m:.2f} [{lo:.2f}, {hi:.2f}]",
            "set strengths (ant_world.md)": f"{my:.2f}",
            "P(searched > set)": f"{q:.2f} [{qlo:.2f}, {qhi:.2f}]; {improvement_verdict(qlo, qhi)}",
            "P(searched > program)": f"{p:.2f} [{plo:.2f}, {phi:.2f}]; {improvement_verdict(plo, phi)}",
            "mean strengths found": strengths,
        })  # fmt: skip
    text = "\n".join(
        [
            "# Ant World, strengths searched (issue 25, docs/antworld.md)\n",
            f"Per method and seed k (1-5): the strengths searched (population {POPULATION}, {GENERATIONS} generations, docs in",
            "`wlcli/problems/search.py`), the pick scored on the 50 held-out episodes of seed 1000 + k that",
            f"`make ant` scores. The plain program scores {program.mean():.2f} there. Made by",
            "`.venv/bin/python studies/antworld/ant_search.py` (`make ant`).\n",
            to_markdown(pd.DataFrame(rows)),
        ]
    )
    write_text_atomic(ROOT / "results" / "tables" / "ant_world_searched.md", text)
    print(text)
