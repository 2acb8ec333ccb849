"""Hierarchical's settings as tuned on one learning a trial (its recipe) against the pick of a tune
on 3 learnings a trial (`wl tune --recipe hierarchical --learnings 3`), over independent learnings.

    .venv/bin/python studies/tune/tune_learnings.py [--seeds 1-10]

Each seed is one whole learning of each setting, scored on 20 held-out repetitions (the houses of
`wl evaluate --seed K --repeats 20`, so both settings meet the same houses at a seed). Prints a
Markdown table: per seed, then the mean, with a 95% bootstrap interval over the seeds, the paired
difference, and how many learnings fall below half the plain program's mean on the same houses. Reads the pick from results/tune/hierarchical-learnings3/tune.json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from wlcli.cli.curve import parse_seeds
from wlcli.experiment.pipeline import score_plan
from wlcli.experiment.plan import resolve
from wlcli.results.stats import bootstrap_ci

TUNE = Path(__file__).resolve().parents[2] / "results/tune/hierarchical-learnings3/tune.json"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1-10")
    args = parser.parse_args()
    changed = json.loads(TUNE.read_text())["changed"]
    pick = [f"learn.{k}={json.dumps(v)}" for k, v in changed.items()]
    rows = {"recipe": [], "pick": []}
    seeds = parse_seeds(args.seeds)
    hand = []
    for seed in seeds:
        for name, sets in (("recipe", []), ("pick", pick)):
            plan = resolve(None, recipe="hierarchical", seed=seed, scale="paper", repeats=20, sets=sets)
            rows[name].append(score_plan(plan)["score_per_100"])
        hand.append(score_plan(resolve("hand-coded", seed=seed, scale="paper", repeats=20))["score_per_100"])
    a, b = np.array(rows["recipe"]), np.array(rows["pick"])
    rng = np.random.default_rng(0)
    print("| seed | the recipe (1 learning a trial) | the pick of 3 learnings a trial | difference |")
    print("| --- | ---: | ---: | ---: |")
    for seed, x, y in zip(seeds, a, b):
        print(f"| {seed} | {x:.2f} | {y:.2f} | {y - x:+.2f} |")
    (lo_a, hi_a), (lo_b, hi_b), (lo_d, hi_d) = (bootstrap_ci(v, rng) for v in (a, b, b - a))
    print(
        f"| mean [95% CI over seeds] | {a.mean():.2f} [{lo_a:.2f}, {hi_a:.2f}] | {b.mean():.2f} [{lo_b:.2f}, {hi_b:.2f}] "
        f"| {(b - a).mean():+.2f} [{lo_d:+.2f}, {hi_d:+.2f}] |"
    )
    half = 0.5 * float(np.mean(hand))
    print(
        f"| below 0.5 x the plain program ({half:.2f}) | {int((a < half).sum())} of {len(a)} | {int((b < half).sum())} of {len(b)} | |"
    )
    print(f"\nthe pick: {', '.join(pick)}; higher in {int((b > a).sum())} of {len(seeds)} seeds")


if __name__ == "__main__":
    main()
