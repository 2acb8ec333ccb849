"""Ant World with its strengths searched (issues 25 and 36, docs/antworld.md): for W=Q, W-learning,
negotiated W-learning and Max Collective Happiness, the house robot's genetic search
(`wlcli.experiment.problem_search`, `wl evolve --problem ant`) at the paper's size (population 60,
30 generations) at seeds 1-5, the pick held out on the 50 episodes `make ant` scores, beside the set
strengths of results/tables/ant_world.csv and the plain program.

Writes OUT/ant_world_searched.{md,csv} (OUT: results/tables, or the folder given as the one argument).
Run: .venv/bin/python studies/antworld/ant_search.py [OUT]  (two processes, WORKERS=N for another number;
about 2 min on 2 cores). Each search's run folder is a temporary one, removed when it is done.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.experiment.problem_search import PAPER_SIZE, SEARCHED
from wlcli.results.compare import to_markdown
from wlcli.results.stats import improvement_verdict, interval_estimate, probability_of_improvement
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
SEEDS = (1, 2, 3, 4, 5)
WORKERS = int(os.environ.get("WORKERS", "2"))


def job(args):
    from wlcli.experiment.problem_search import search
    from wlcli.problems.ant import ANT

    method, seed = args
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ant-search-") as folder:
        r = search(Path(folder) / "run", ANT, "ant", method, seed=seed)
    best = r["best"]
    return {"method": method, "seed": seed, "mean_return": r["held_out"]["mean_return"],
            "estimate": best.get("estimate"), "search_mean": best.get("search_mean"),
            **{f"r_{k}": v for k, v in r["strengths"].items()},
            **{f"wins_{k}": v for k, v in r["held_out"]["win_share"].items()},
            "wall_s": round(time.perf_counter() - start, 1)}  # fmt: skip


def main(out: Path) -> None:
    start = time.perf_counter()
    jobs = [(m, k) for m in SEARCHED for k in SEEDS]
    jobs.sort(key=lambda j: j[0] != "w-learning")  # the longest first
    with ProcessPoolExecutor(WORKERS) as pool:
        tidy = pd.DataFrame(list(pool.map(job, jobs))).sort_values(["method", "seed"])
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "ant_world_searched.csv", tidy.drop(columns="wall_s").to_csv(index=False))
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
    population, generations = PAPER_SIZE
    text = "\n".join(
        [
            "# Ant World, strengths searched (issues 25 and 36, docs/antworld.md)\n",
            "Per method and seed k (1-5): the strengths searched by the house robot's genetic search",
            f"(population {population}, {generations} generations; `wl evolve --problem ant`,",
            "`wlcli/experiment/problem_search.py`), the pick scored on the 50 held-out episodes of seed 1000 + k that",
            f"`make ant` scores. The plain program scores {program.mean():.2f} there. Made by",
            "`.venv/bin/python studies/antworld/ant_search.py` (`make ant`).\n",
            to_markdown(pd.DataFrame(rows)),
        ]
    )
    write_text_atomic(out / "ant_world_searched.md", text)
    print(text)
    print(tidy[["method", "seed", "wall_s"]].to_string(index=False))
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":  # the worker processes import this file again
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "results" / "tables")
