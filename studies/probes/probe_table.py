"""The procedure probes' table of docs/neural.md, from results/probes/procedure/*/{q,hierarchical}.csv
(`make probes`): each variant's learning curves over 5 learning seeds, summarised.

    .venv/bin/python studies/probes/probe_table.py
"""

from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]

VARIANTS = {
    "paper": "the paper's: 30 sweeps over the last trial",
    "sweeps-5": "5 sweeps",
    "sweeps-1": "1 sweep",
    "frozen": "targets frozen at each sweep's start",
    "memory-10": "memory of the last 10 trials",
    "memory-10-frozen": "memory of 10, frozen targets",
}


def summary(frame: pd.DataFrame) -> list[str]:
    last = frame[frame.checkpoint == frame.checkpoint.max()].set_index("seed").score
    best = frame.groupby("seed").score.max()
    return [
        f"{last.mean():.2f}",
        f"{last.min():.2f}",
        f"{last.max():.2f}",
        f"{frame.score.mean():.2f}",
        f"{(best - last).mean():.2f}",
    ]


if __name__ == "__main__":
    root = ROOT / "results" / "probes" / "procedure"
    print(
        "| method | procedure | last point, mean of 5 seeds | lowest | highest | mean of every point | best minus last |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for method in ("hierarchical", "q"):
        for name, label in VARIANTS.items():
            path = root / name / f"{method}.csv"
            if path.is_file():
                print(f"| {method} | {label} | " + " | ".join(summary(pd.read_csv(path))) + " |")
    # the switch probe (`wl probe switch`, seeds 1-5): the four switches over the same agents
    switch = sorted(
        (ROOT / "results" / "probes" / "switch").glob("seed-*/switch.json"), key=lambda p: int(p.parent.name[5:])
    )
    if switch:
        import json

        records = [json.loads(p.read_text()) for p in switch]
        names = [r["switch"] for r in records[0]["rows"]]
        print()
        print("| switch over the same agents | " + " | ".join(f"seed {r['seed']}" for r in records) + " | mean |")
        print("| --- | " + " | ".join("---:" for _ in records) + " | ---: |")
        for i, name in enumerate(names):
            scores = [r["rows"][i]["score"] for r in records]
            print(f"| {name} | " + " | ".join(f"{s:.2f}" for s in scores) + f" | {sum(scores) / len(scores):.2f} |")
