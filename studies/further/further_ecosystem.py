"""The ecosystem mind (issue 24, experiment 4; docs/further.md): for runs 1-5 of W=Q and negotiated
W-learning in the default world (results/independent/default), each run's found strengths learnt
afresh at seed k, then every agent in turn arrives at step 500 and leaves at step 1,000 of each of
200 houses of 1,500 steps (`wl probe ecosystem`'s defaults), nothing re-learnt.

Writes results/tables/further_ecosystem.{md,csv} and results/figures/further_ecosystem.png.
Run: .venv/bin/python studies/further/further_ecosystem.py   (about a minute on 2 cores)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.agents.collection import AGENT_NAMES
from wlcli.experiment.collection import learn
from wlcli.experiment.ecosystem import run_ecosystem
from wlcli.experiment.plan import resolve
from wlcli.experiment.runs import read_runs
from wlcli.results.compare import to_markdown
from wlcli.results.stats import interval_estimate
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
RUNS = range(1, 6)
METHODS = ("wq", "negotiated")
HOUSES, STEPS, WINDOW = 200, 1500, 50
MIN_WINS = 0.01
"""A newcomer counts toward the verdict where it wins at least this share of the states it contests."""

runs = read_runs(ROOT / "results" / "independent", "default")
rows, curves = [], []
for name in METHODS:
    for k in RUNS:
        rec = runs[name][k]
        weights = ",".join(f"{key}={v:.2f}" for key, v in rec["summary"]["weights"].items())
        plan = resolve(name, weights=weights, seed=k, scale="paper")
        q = learn(plan.method, plan.weights, plan.world, plan.learn, plan.seed).q[0]
        for n in range(len(AGENT_NAMES)):
            r = run_ecosystem(name, q, plan.world, k, n, HOUSES, STEPS, window=WINDOW)
            keys = ("arrival_effect", "departure_effect", "newcomer_wins", "contested_share", "newcomer_wins_contested",
                    "residents_bid_without", "residents_bid_with", "bid_rose_share", "bid_fell_share", "newcomer_led_first",
                    "compared_share")  # fmt: skip
            rows.append({"method": name, "run": k, "newcomer": r["newcomer"], **{key: r[key] for key in keys}})
            response = np.array(r["curve_schedule"]) - np.array(r["curve_residents"])
            for j, v in enumerate(response):
                curves.append({"method": name, "run": k, "newcomer": r["newcomer"], "step": j * WINDOW, "response": v})
tidy = pd.DataFrame(rows)
tidy["bid_change"] = tidy.residents_bid_with - tidy.residents_bid_without
write_text_atomic(ROOT / "results" / "tables" / "further_ecosystem.csv", tidy.to_csv(index=False))
write_text_atomic(ROOT / "results" / "further" / "ecosystem_curves.csv", pd.DataFrame(curves).to_csv(index=False))

rng = np.random.default_rng(0)


def ci(x: np.ndarray, fmt: str) -> tuple[str, float, float]:
    m, lo, hi = interval_estimate(np.asarray(x, float), "mean", rng, resamples=20_000)
    return f"{m:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]", lo, hi


show, verdicts = [], {}
for (name, newcomer), sub in tidy.groupby(["method", "newcomer"], sort=False):
    arrival, *_ = ci(sub.arrival_effect, "+.2f")
    departure, *_ = ci(sub.departure_effect, "+.2f")
    wins, *_ = ci(sub.newcomer_wins_contested, ".3f")
    change, lo, hi = ci(sub.bid_change, "+.4f")
    moved = "rise" if lo > 0 else "fall" if hi < 0 else "none detected"
    if name == "wq" and (sub.bid_change == 0).all():
        moved = "none (exactly 0)"
    counts = sub.newcomer_wins_contested.mean() >= MIN_WINS
    verdicts.setdefault(name, []).append((newcomer, moved, counts))
    show.append(
        {"method": name, "newcomer": newcomer, "runs": len(sub), "arrival effect": arrival,
         "departure effect": departure, "wins contested": wins,
         "residents' bid without": f"{sub.residents_bid_without.mean():.4f}", "bid change [95% CI]": change,
         "rose / fell": f"{sub.bid_rose_share.mean():.2f} / {sub.bid_fell_share.mean():.2f}",
         "led first": f"{sub.newcomer_led_first.mean():.2f}", "bids": moved}
    )  # fmt: skip
counted = [(n, m) for n, m, c in verdicts["negotiated"] if c]
rises = sum(m == "rise" for _n, m in counted)
wq_still = all(m.startswith("none (exactly") for _n, m, _c in verdicts["wq"])
if rises * 2 >= len(counted) and counted and wq_still:
    verdict = "confirmed"
elif rises == 0:
    verdict = "refuted"
else:
    verdict = "undecided"
text = "\n".join(
    [
        "# Issue 24, experiment 4: the ecosystem mind (docs/further.md)\n",
        f"Per run k (1-5) of the default world, its found strengths learnt afresh at seed k; every agent",
        f"in turn arrives at step {STEPS // 3} and leaves at step {2 * STEPS // 3} of each of {HOUSES} houses of {STEPS} steps,",
        "nothing re-learnt. *Arrival effect*: points per 100 steps while it is there, against the same",
        "houses with the residents alone; *departure effect*: after it leaves, against the same houses",
        "with it there throughout. *Wins contested*: the share of the states it contests (its best action",
        "is not the residents' choice) that it wins. *Bid change*: the residents' best bid in those",
        "states with the newcomer minus without it, both from the same first leader (W=Q: Q_i(x, a_i);",
        "negotiated: W_i against the final leader's action); *rose / fell*: shares of those states;",
        "*led first*: the share of its steps the newcomer was drawn to lead first (negotiated; left out",
        "of the bids). Means over runs with 95% bootstrap intervals. Made by",
        "`.venv/bin/python studies/further/further_ecosystem.py` (`make ecosystem`).\n",
        to_markdown(pd.DataFrame(show)),
        "",
        f"Prediction (negotiated residents' bids rise when a newcomer arrives, W=Q's cannot): **{verdict}**.",
        f"Negotiated: bids rise for {rises} of the {len(counted)} newcomers that win at least {MIN_WINS:.0%} of the",
        "states they contest; W=Q: "
        + ("unchanged in every state, as its rule says." if wq_still else "moved (a bug)."),
    ]
)
write_text_atomic(ROOT / "results" / "tables" / "further_ecosystem.md", text)
print(text)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

curve = pd.DataFrame(curves).groupby(["method", "newcomer", "step"], sort=False).response.mean().reset_index()
fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
for ax, name in zip(axes, METHODS, strict=True):
    for newcomer, sub in curve[curve.method == name].groupby("newcomer", sort=False):
        ax.plot(sub.step + WINDOW / 2, sub.response, label=newcomer, lw=1.2)  # at the window's middle
    ax.axvspan(STEPS // 3, 2 * STEPS // 3, color="0.9", zorder=0)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_title({"wq": "W=Q", "negotiated": "Negotiated W-learning"}[name])
    ax.set_xlabel("step of the house (grey: the newcomer is there)")
    ax.set_yscale("symlog", linthresh=2.0)
axes[0].set_ylabel("points / 100 steps, against the residents alone")
axes[1].legend(title="newcomer", fontsize=8, ncol=2)
fig.suptitle("An agent arrives and leaves, nothing re-learnt (5 runs, 200 houses each)")
fig.tight_layout()
path = ROOT / "results" / "figures" / "further_ecosystem.png"
tmp = path.with_suffix(".tmp.png")
fig.savefig(tmp, dpi=110)
tmp.replace(path)
print(path)
