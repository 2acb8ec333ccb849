"""The search designs of docs/evolve.md side by side: each run's pick re-scored on the same held-out houses.

    .venv/bin/python studies/search_designs/search_designs.py LABEL=RUNS_DIR [LABEL=RUNS_DIR ...] [--repeats 20]

RUNS_DIR holds `evolve-<method>/` folders (as `make reproduce` writes them). For every method
and design: the search's wall time and world steps, what it reported as its best, and its pick
re-learnt from its own seed and scored on `--repeats` repetitions of the held-out houses (the
same houses for every design). Prints one Markdown table.
"""

import argparse
import json
from pathlib import Path

from wlcli.experiment import evolve as core

METHODS = ("negotiated", "wq", "w-learning", "collective-happiness", "collective-unhappiness", "w-learning-full")

if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("designs", nargs="+", help="LABEL=RUNS_DIR")
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    print(f"| method | design | wall s | world steps (M) | reported best | held out, {args.repeats} reps [95% CI] |")
    print("| --- | --- | ---: | ---: | --- | --- |")
    for method in METHODS:
        for spec in args.designs:
            label, _, root = spec.partition("=")
            folder = Path(root) / f"evolve-{method}"
            if not (folder / "checkpoint.json").is_file():
                continue
            state = core.load_state(folder)
            best = core.best_of(state)
            cost = core.search_cost(state)
            steps = (cost["world_steps_learning"] + cost["world_steps_scoring"]) / 1e6
            wall = json.loads((folder / "search.json").read_text())["wall_s"]
            reported = f"{best['fitness']:.2f}"
            if "estimate_ci95" in best:
                lo, hi = best["estimate_ci95"]
                reported += f" [{lo:.2f}, {hi:.2f}]"
            _, held = core.rescore(state, args.repeats)
            lo, hi = held["ci95"]
            print(
                f"| {method} | {label} | {wall:.0f} | {steps:.0f} | {reported} | "
                f"{held['score_per_100']:.2f} [{lo:.2f}, {hi:.2f}] |"
            )
