"""Print the before -> after table of every tune under results/tune/ (docs/tune.md, README).

.venv/bin/python studies/tune/tune_table.py            # Markdown, from results/tune/*/tune.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ORDER = [
    "q",
    "hierarchical",
    "q-table",
    "w-learning-full",
    "wq",
    "w-learning",
    "negotiated",
    "collective-happiness",
    "collective-unhappiness",
]


def fmt(v) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def main(root: Path) -> None:
    print(
        "| method | budget | before [95% CI] | after [95% CI] | moved | search score before / after "
        "| settings changed |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in ORDER:
        path = root / name / "tune.json"
        if not path.is_file():
            continue
        d = json.loads(path.read_text())
        b, a, budget = d["before"], d["after"], d["budget"]
        changed = ", ".join(f"{k} {fmt(d['start'][k])} → {fmt(v)}" for k, v in d["changed"].items()) or "none"
        print(
            f"| {name} | {budget['trials']} x {budget['repeats']} | {b['score_per_100']:.2f} "
            f"[{b['ci95'][0]:.2f}, {b['ci95'][1]:.2f}] | {a['score_per_100']:.2f} [{a['ci95'][0]:.2f}, "
            f"{a['ci95'][1]:.2f}] | {a['score_per_100'] - b['score_per_100']:+.2f} | "
            f"{b['search_score']:.2f} / {a['search_score']:.2f} | {changed} |"
        )


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "results" / "tune")
