"""The peer table (issue 21, docs/neural.md): Stable-Baselines3's DQN beside our q, seed by seed.

Seed k of `wl peer` meets the held-out houses of run k of `wl runs` (every method of run k is
scored with --seed k), so each row compares learners on the same houses. Reads results/peers and
results/independent/default (run k's q and hand-coded; results/runs for run 1 when the runs are
not there); writes results/tables/peers.md and peers.csv. Run: .venv/bin/python studies/peers/peer_table.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.results.compare import to_markdown
from wlcli.results.stats import interval_estimate
from wlcli.results.store import write_text_atomic

ROOT = Path(__file__).resolve().parents[2]
PEERS = ROOT / "results" / "peers" / "sb3-dqn"
RUNS = ROOT / "results" / "independent" / "default"
TABLES = ROOT / "results" / "tables"


def record(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.is_file() else None


def ours(method: str, k: int) -> dict | None:
    rec = record(RUNS / f"run-{k:02d}" / method / "result.json")
    if rec is None and k == 1:
        rec = record(ROOT / "results" / "runs" / method / "result.json")
    return rec


rows = []
for folder in sorted(PEERS.glob("seed-*"), key=lambda p: int(p.name[5:])):
    k = int(folder.name[5:])
    peer = record(folder / "result.json")
    if peer is None:
        continue
    row = {"seed": k, "sb3_dqn": peer["summary"]["score_per_100"]}
    row["sb3_dqn_lo"], row["sb3_dqn_hi"] = peer["summary"]["ci95"]
    row["train_s"] = peer["summary"]["train_s"]
    for name in ("q", "hand-coded"):
        rec = ours(name, k)
        key = name.replace("-", "_")
        row[key] = rec["summary"]["score_per_100"] if rec else None
        row[f"{key}_lo"], row[f"{key}_hi"] = rec["summary"]["ci95"] if rec else (None, None)
    rows.append(row)
table = pd.DataFrame(rows)
write_text_atomic(TABLES / "peers.csv", table.to_csv(index=False))


def ci(v, lo, hi) -> str:
    return "-" if v is None or pd.isna(v) else f"{v:.2f} [{lo:.2f}, {hi:.2f}]"


md = [
    "# A peer: Stable-Baselines3's DQN beside our q (issue 21, docs/neural.md)\n",
    "DQN at the library's defaults (MlpPolicy 64-64), gamma 0.6, 140,000 interactions (q's 100 trials",
    "of 1,400 steps), the 57-unit one-hot inputs our nets read; scored by our protocol on the houses of",
    "run k (20 repetitions). Made by `make peers`.\n",
]
show = [
    {
        "seed / run": r.seed,
        "SB3 DQN [95% CI]": ci(r.sb3_dqn, r.sb3_dqn_lo, r.sb3_dqn_hi),
        "our q": ci(r.q, r.q_lo, r.q_hi),
        "hand-coded": ci(r.hand_coded, r.hand_coded_lo, r.hand_coded_hi),
        "DQN trained in": f"{r.train_s:.0f} s",
    }
    for r in table.itertuples(index=False)
]
md.append(to_markdown(pd.DataFrame(show)))
if len(table) >= 2:
    rng = np.random.default_rng(0)
    line = ["\nAcross seeds (mean of the runs, 95% bootstrap interval over seeds):"]
    for col, label in (("sb3_dqn", "SB3 DQN"), ("q", "our q")):
        x = table[col].dropna().to_numpy(dtype=float)
        if x.size >= 2:
            m, lo, hi = interval_estimate(x, "mean", rng, resamples=20_000)
            line.append(f"{label} {m:.2f} [{lo:.2f}, {hi:.2f}] over {x.size} seeds;")
    md.append(" ".join(line).rstrip(";") + ".")
write_text_atomic(TABLES / "peers.md", "\n".join(md) + "\n")
print("\n".join(md))
