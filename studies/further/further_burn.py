"""Non-recoverable states (issue 24, experiment 2; docs/further.md): the burn-down world's 5 independent
runs (results/further/burn-runs, `make further-burn`) beside the default world's
(results/independent/default). Per method: the score and the burn-downs per 100 steps across runs;
P(a collective method burns the house down more often than W-learning / W=Q), with the verdict's
rule of docs/further.md; and each method's margin over the plain program in both worlds.

Writes results/tables/further_burn.{md,csv}. Run: .venv/bin/python studies/further/further_burn.py
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.experiment.runs import read_runs, worlds_in
from wlcli.results.claims import run_scores
from wlcli.results.compare import to_markdown
from wlcli.results.stats import improvement_verdict, interval_estimate, probability_of_improvement
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
RESULTS = Path(os.environ.get("WL_RESULTS", ROOT / "results"))
METHODS = ("hand-coded", "wq", "w-learning", "negotiated", "collective-happiness", "collective-unhappiness")
COLLECTIVE = ("collective-happiness", "collective-unhappiness")
W_METHODS = ("w-learning", "wq")
MIN_RUNS = 5

burn_out = RESULTS / "further" / "burn-runs"
WORLDS = {"default": read_runs(RESULTS / "independent", "default")}
folders = worlds_in(burn_out)
if len(folders) > 1:
    raise SystemExit(
        f"error: {burn_out} holds {len(folders)} worlds ({', '.join(folders)}); the burn-down runs are one"
    )
for folder in folders:
    WORLDS["burn-down"] = read_runs(burn_out, folder)


def burns(records: dict) -> np.ndarray:
    """Burn-downs per 100 held-out steps, run by run (a record without the term is an error: its world
    had no burn-down rule, or the record predates it)."""
    out = []
    for k in sorted(records):
        terms = records[k]["summary"].get("breakdown", {})
        if "burnt_down" not in terms:
            raise SystemExit(f"error: run {k}'s record of {records[k]['summary'].get('method')} has no burn-down term")
        out.append(terms["burnt_down"]["events_per_100"])
    return np.array(out, dtype=float)


rows = []
for world, runs in WORLDS.items():
    hand = run_scores(runs["hand-coded"]).mean() if "hand-coded" in runs else np.nan
    for name in METHODS:
        if name not in runs:
            continue
        x = run_scores(runs[name])
        m, lo, hi = interval_estimate(x, "mean", np.random.default_rng(0))
        rows.append({"world": world, "kind": "score", "what": name, "runs": x.size, "value": m, "lo": lo, "hi": hi,
                     "margin_over_hand_coded": m / hand})  # fmt: skip
        if world == "burn-down":
            b = burns(runs[name])
            m, lo, hi = interval_estimate(b, "mean", np.random.default_rng(0))
            rows.append({"world": world, "kind": "burn-downs per 100 steps", "what": name, "runs": b.size,
                         "value": m, "lo": lo, "hi": hi})  # fmt: skip
    for c in COLLECTIVE:
        for w in W_METHODS:
            if c not in runs or w not in runs:
                continue
            n = min(len(runs[c]), len(runs[w]))
            if world == "burn-down":
                p, lo, hi = probability_of_improvement(burns(runs[c]), burns(runs[w]), np.random.default_rng(1))
                rows.append({"world": world, "kind": "P(more burn-downs)", "what": f"{c} > {w}", "runs": n,
                             "value": p, "lo": lo, "hi": hi,
                             "verdict": improvement_verdict(lo, hi) if n >= MIN_RUNS else "too few runs"})  # fmt: skip
            p, lo, hi = probability_of_improvement(run_scores(runs[w]), run_scores(runs[c]), np.random.default_rng(2))
            rows.append({"world": world, "kind": "P(higher score)", "what": f"{w} > {c}", "runs": n, "value": p,
                         "lo": lo, "hi": hi,
                         "verdict": improvement_verdict(lo, hi) if n >= MIN_RUNS else "too few runs"})  # fmt: skip
tidy = pd.DataFrame(rows)
write_text_atomic(RESULTS / "tables" / "further_burn.csv", tidy.to_csv(index=False))

pairs = tidy[tidy.kind == "P(more burn-downs)"]
if len(pairs) == len(COLLECTIVE) * len(W_METHODS) and (pairs.verdict != "too few runs").all():
    if (pairs.verdict == "reversed").any():
        verdict = "refuted"
    elif (pairs.verdict == "holds").all():
        verdict = "confirmed"
    else:
        verdict = "undecided"
else:
    verdict = "not yet decidable (runs missing)"

show = []
for r in tidy.itertuples(index=False):
    fmt = ".3f" if r.kind.startswith("burn") else ".2f"
    cell = f"{r.value:{fmt}} [{r.lo:{fmt}}, {r.hi:{fmt}}]"
    if r.kind == "score":
        cell += f"; {r.margin_over_hand_coded:.2f} x hand-coded"
    elif r.kind.startswith("P("):
        cell += f"; {r.verdict}"
    show.append({"world": r.world, "measure": r.kind, "what": r.what, "runs": r.runs, "value [95% CI]": cell})
text = "\n".join(
    [
        "# Issue 24, experiment 2: non-recoverable states (docs/further.md)\n",
        "The burn-down world (recipes/further/burn.toml: a fire left large for 20 steps burns the house",
        "down, 50 points, the house starts again; calibrated by the plain program alone) beside the",
        "default world. Across independent runs (run k at seed k), held out: scores, burn-downs per 100",
        "steps, and P(X > Y) with its verdict. Made by `make further-burn` and `make runs`.\n",
        to_markdown(pd.DataFrame(show)),
        "",
        "Prediction (the collective methods burn the house down more often than W-learning and W=Q):",
        f"**{verdict}** (the rule: all four P(collective > W-method) hold to confirm; any reversed refutes).",
    ]
)
write_text_atomic(RESULTS / "tables" / "further_burn.md", text)
print(text)

from wlcli.results.figures import run_strips  # noqa: E402

scores = {world: {n: run_scores(runs[n]) for n in METHODS if n in runs} for world, runs in WORLDS.items()}
burnt = {"burn-down": {n: burns(WORLDS["burn-down"][n]) for n in METHODS if n in WORLDS["burn-down"]}}
print(
    run_strips(
        [("Score, per run", scores, "points / 100 steps"), ("Burn-downs, per run", burnt, "per 100 steps")],
        RESULTS / "figures" / "further_burn.png",
        "Non-recoverable states: the burn-down world beside the default (issue 24, experiment 2)",
    )
)
