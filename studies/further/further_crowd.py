"""Competition in a single-goal problem (issue 24, experiment 3; docs/further.md): crowds of 8, 16 and
32 agents all after putting out fire, arbitrated by W-learning and negotiated W-learning, against one
Q-learner on the goal; then each crowd with a random quarter of its agents removed. 5 independent
runs (run k at seed k), the paper's protocol, default world.

Writes results/tables/further_crowd.{md,csv}. Run: .venv/bin/python studies/further/further_crowd.py (about a
minute on 2 cores)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.experiment import crowd as C
from wlcli.experiment.plan import resolve
from wlcli.learning import Protocol, child, root
from wlcli.results.compare import to_markdown
from wlcli.results.stats import improvement_verdict, interval_estimate, probability_of_improvement
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
RUNS = range(1, 6)
"""The runs the verdict's rule was written for (docs/further.md)."""
MORE_RUNS = range(1, 21)
"""A second reading at 20 runs, chosen after the 5-run table had every comparison undecided (the
experiment takes seconds); reported beside the 5-run verdict, not in its place."""
SIZES = (8, 16, 32)
UNEXPRESSED = 0.01

learning = resolve("w-learning", seed=1, scale="paper").learn  # the recipe's [learn]; the seed is set below
world = resolve("w-learning", seed=1, scale="paper").world
protocol = Protocol()
rows = []
for k in MORE_RUNS:
    seq = root(k)
    single = C.single_spec()
    held_out = child(seq, 62)
    learnt = C.learn_crowd("negotiated", single, world, learning, child(seq, 61))
    ev = C.evaluate_crowd("negotiated", single, learnt, world, protocol, seed=held_out)
    rows.append({"run": k, "crowd": "single Q-learner", "size": 1, "method": "-", "agents": "all",
                 "score": ev["score"].mean(), "fire_score": ev["fire_score"].mean(), "unexpressed": 0.0})  # fmt: skip
    for n in SIZES:
        g = np.random.default_rng(child(seq, 60, n))
        spec = C.crowd_spec(n, g)
        removed = g.choice(n, size=n // 4, replace=False)
        present = np.ones(n, bool)
        present[removed] = False
        for method in C.METHODS:
            learnt = C.learn_crowd(method, spec, world, learning, child(seq, 61))
            for agents, mask in (("all", None), ("a quarter removed", present)):
                ev = C.evaluate_crowd(method, spec, learnt, world, protocol, seed=held_out, present=mask)
                share = ev["win_share"] if mask is None else ev["win_share"][present]
                rows.append({"run": k, "crowd": f"{method}, {n} agents", "size": n, "method": method, "agents": agents,
                             "score": ev["score"].mean(), "fire_score": ev["fire_score"].mean(),
                             "unexpressed": float((share < UNEXPRESSED).mean())})  # fmt: skip
tidy = pd.DataFrame(rows)
write_text_atomic(ROOT / "results" / "tables" / "further_crowd.csv", tidy.to_csv(index=False))


def ci(x, fmt, rng):
    m, lo, hi = interval_estimate(np.asarray(x, float), "mean", rng, resamples=20_000)
    return f"{m:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"


def reading(tidy: pd.DataFrame) -> tuple[pd.DataFrame, list[str], str, int]:
    """The table, the rule's parts per crowd, the verdict, and the crowds meeting all three parts."""
    rng = np.random.default_rng(0)
    single = tidy[tidy["size"] == 1].sort_values("run").fire_score.to_numpy()
    show = []
    for (crowd, agents), sub in tidy.groupby(["crowd", "agents"], sort=False):
        sub = sub.sort_values("run")
        cell = {"crowd": crowd, "agents": agents, "runs": len(sub), "goal's score [95% CI]": ci(sub.fire_score, ".2f", rng),
                "sd across runs": f"{sub.fire_score.std(ddof=1):.2f}", "global score": ci(sub.score, ".2f", rng),
                "unexpressed": f"{sub.unexpressed.mean():.2f}"}  # fmt: skip
        if sub["size"].iloc[0] > 1:
            p, lo, hi = probability_of_improvement(sub.fire_score.to_numpy(), single, np.random.default_rng(1))
            cell["P(> single)"] = f"{p:.2f} [{lo:.2f}, {hi:.2f}]; {improvement_verdict(lo, hi)}"
        else:
            cell["P(> single)"] = "-"
        show.append(cell)
    verdicts = []
    for n in SIZES:
        for method in C.METHODS:
            name = f"{method}, {n} agents"
            full = tidy[(tidy.crowd == name) & (tidy.agents == "all")].sort_values("run")
            part = tidy[(tidy.crowd == name) & (tidy.agents != "all")].sort_values("run")
            v = []
            for sub in (full, part):
                _p, lo, hi = probability_of_improvement(sub.fire_score.to_numpy(), single, np.random.default_rng(1))
                v.append(improvement_verdict(lo, hi))
            verdicts.append((name, v[0], v[1], full.unexpressed.mean() >= 0.25))
    holds = sum(a != "reversed" and b != "reversed" and m for _n, a, b, m in verdicts)
    reversed_ = sum(a == "reversed" or b == "reversed" for _n, a, b, _m in verdicts)
    verdict = "confirmed" if holds >= 4 else "refuted" if reversed_ >= 4 else "undecided"
    lines = [f"- {n}: crowd vs single {a}; without a quarter {b}; a quarter or more unexpressed: {'yes' if m else 'no'}"
             for n, a, b, m in verdicts]  # fmt: skip
    return pd.DataFrame(show), lines, verdict, holds


show5, lines5, verdict5, holds5 = reading(tidy[tidy.run.isin(RUNS)])
show20, lines20, verdict20, holds20 = reading(tidy)
separated = sum("; holds" in c or "; reversed" in c for c in show20["P(> single)"])
text = "\n".join(
    [
        "# Issue 24, experiment 3: competition in a single-goal problem (docs/further.md)\n",
        "Crowds after one goal (putting out fire) in the default world, against one Q-learner on it (A_f",
        "alone), across independent runs (run k at seed k), held out by the paper's protocol. *Goal's",
        "score*: the fire's share of the global reward per 100 steps. *Unexpressed*: the share of the",
        f"present agents that decide fewer than {UNEXPRESSED:.0%} of the steps. *A quarter removed*: a random quarter made",
        "absent after learning, nothing re-learnt. Made by `.venv/bin/python studies/further/further_crowd.py`",
        "(`make crowd`).\n",
        f"## Runs 1-{max(RUNS)} (the rule's)\n",
        to_markdown(show5),
        "",
        *lines5,
        "",
        f"Prediction (a robust solution at the price of unexpressed behaviours): **{verdict5}** ({holds5} of 6",
        "crowds meet all three parts of the rule; 4 are needed). The rule asks that no crowd be *worse* than",
        "the single learner; it does not ask that one be better.\n",
        f"## Runs 1-{max(MORE_RUNS)} (a second reading, chosen after the table above)\n",
        to_markdown(show20),
        "",
        *lines20,
        "",
        f"By the same rule: **{verdict20}** ({holds20} of 6); {separated} of the 12 comparisons with the single",
        "learner are separated either way.",
    ]
)
write_text_atomic(ROOT / "results" / "tables" / "further_crowd.md", text)
print(text)

from wlcli.results.figures import run_strips  # noqa: E402

groups = {}
for agents in ("all", "a quarter removed"):
    sub = tidy[tidy.agents == agents]
    groups[agents] = {c: g.sort_values("run").fire_score.to_numpy() for c, g in sub.groupby("crowd", sort=False)}
print(
    run_strips(
        [(f"The goal's score, runs 1-{max(MORE_RUNS)}", groups, "fire points / 100 steps")],
        ROOT / "results" / "figures" / "further_crowd.png",
        "Single-goal crowds against one Q-learner (issue 24, experiment 3)",
    )
)
