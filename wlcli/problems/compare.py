"""Every method on a problem, across learnings: a table for reading and a tidy frame for programs."""

from __future__ import annotations

import sys
import time

import numpy as np
import pandas as pd

from wlcli.errors import WlError
from wlcli.problems.core import METHODS, Problem, ProblemError, evaluate, learn


def compare(problem: Problem, methods=METHODS, seeds=(1, 2), episodes: int = 50, max_steps: int = 200) -> pd.DataFrame:
    """One row per (method, learning seed): the mean return over `episodes` held-out episodes
    (learning at seed k, the episodes at seed 1000 + k: episode e starts from the same seed for
    every method)."""
    problem.check()
    rows = []
    for method in methods:
        if method == "program" and problem.program is None:
            if len(methods) == 1:
                raise ProblemError(f"problem {problem.name}: method program needs the problem's fixed program")
            continue
        for k in seeds:
            start = time.perf_counter()
            learnt = learn(problem, method, seed=k)
            ev = evaluate(problem, learnt, seed=1000 + k, episodes=episodes, max_steps=max_steps)
            rows.append({"problem": problem.name, "method": method, "seed": k, "mean_return": ev["mean_return"],
                         "lo": ev["ci95"][0], "hi": ev["ci95"][1], "seconds": time.perf_counter() - start,
                         **{f"wins_{name}": v for name, v in ev["win_share"].items()}})  # fmt: skip
    if not rows:
        raise ProblemError(f"problem {problem.name}: no method to run")
    return pd.DataFrame(rows)


def markdown(tidy: pd.DataFrame) -> str:
    from wlcli.results.compare import to_markdown

    show = []
    for method, sub in tidy.groupby("method", sort=False):
        wins = {c[5:]: sub[c].mean() for c in sub.columns if c.startswith("wins_")}
        show.append({
            "method": method,
            "learnings": len(sub),
            "mean return per episode (each learning, 95% CI over its episodes)": "; ".join(
                f"{r.mean_return:.2f} [{r.lo:.2f}, {r.hi:.2f}]" for r in sub.itertuples()),
            "mean of the learnings": f"{sub.mean_return.mean():.2f}",
            "share of steps each agent decided": ", ".join(f"{k} {v:.2f}" for k, v in wins.items()) if
            any(v > 0 for v in wins.values()) else "-",
        })  # fmt: skip
    return to_markdown(pd.DataFrame(show))


def main(problem: Problem, argv: list[str] | None = None) -> None:
    """Run every method on the problem and print the table; a bad problem is one line and exit 2."""
    try:
        tidy = compare(problem)
    except WlError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    print(markdown(tidy))
    print(f"\n{tidy.seconds.sum():.0f} s; seeds {sorted(set(tidy.seed))}; {np.unique(tidy.method).size} methods")
