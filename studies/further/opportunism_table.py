"""The opportunism table (issue 24, docs/further.md): per method, over the seeds under
results/probes/opportunism/seed-K (`wl probe opportunism`, `make opportunism`), the share of steps
whose action also serves an agent other than the one obeyed, the share that serves A_w alone
among the others' stakes, and the goal switches per 100 steps. Writes results/tables/opportunism.md
and .csv. Run: .venv/bin/python studies/further/opportunism_table.py
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from wlcli.results.compare import ROW_ORDER, to_markdown
from wlcli.results.store import write_text_atomic
from wlcli.selection.registry import METHODS

ROOT = Path(__file__).resolve().parents[2]
rows = []
for path in sorted((ROOT / "results" / "probes" / "opportunism").glob("seed-*/opportunism-*.json")):
    rec = json.loads(path.read_text())
    row = {"method": rec["method"], "seed": rec["seed"], "opportune_share": rec["opportune_share"]}
    row["goal_switches_per_100"] = rec["goal_switches_per_100"]
    row.update({f"served_{k}": v for k, v in rec["served_share"].items()})
    rows.append(row)
tidy = pd.DataFrame(rows)
write_text_atomic(ROOT / "results" / "tables" / "opportunism.csv", tidy.to_csv(index=False))
show = []
for name in ROW_ORDER:
    sub = tidy[tidy.method == name]
    if sub.empty:
        continue
    switches = sub.goal_switches_per_100.dropna()
    others = sub[[c for c in sub.columns if c.startswith("served_") and c != "served_A_w"]].sum(axis=1)
    show.append(
        {
            "method": METHODS[name].title,
            "seeds": len(sub),
            "serves another agent (share of steps)": (
                f"{sub.opportune_share.mean():.3f} ({sub.opportune_share.min():.3f}-{sub.opportune_share.max():.3f})"
            ),
            "of which A_w": f"{sub.served_A_w.mean():.3f}",
            "the other 6 agents, summed": f"{others.mean():.3f}",
            "goal switches per 100 steps": "-" if switches.empty else f"{switches.mean():.1f}",
        }
    )
text = "\n".join(
    [
        "# Opportunism (issue 24, docs/further.md)\n",
        "Share of steps whose executed action also serves an agent other than the one the method obeyed",
        "(its Q within 10% of its range of its best, where it has a stake: a range at least a quarter of",
        "its widest), judged by one reference set of agents (a W=Q Q phase at the seed) for every",
        "method; mean over the seeds (lowest-highest), 10 houses x 2,000 steps each, default world.",
        "Made by `make opportunism`.\n",
        to_markdown(pd.DataFrame(show)),
    ]
)
write_text_atomic(ROOT / "results" / "tables" / "opportunism.md", text)
print(text)
