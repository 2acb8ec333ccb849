"""The switch probe's table across worlds (issue 37): Hierarchical Q-learning's switch four ways over the same
agents (`wl probe switch`, one record a seed), beside the world's plain program across its runs, so that a
reader sees whether the agents bound the method below the program there as in the default world
(docs/neural.md, "Why the nets lose").

    write({"default": "results/probes/switch", ...}, {"default": "results/independent/default", ...}, out)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.errors import WlError

SWITCHES = ("learnt from scratch", "the fixed switch", "imitating the fixed switch", "imitation, then Q-learning")
"""The probe's four switches, in its order."""


def switch_records(folder: Path) -> pd.DataFrame:
    """Tidy rows (seed, switch, score) of every `seed-K/switch.json` under `folder`."""
    rows = []
    for f in sorted(Path(folder).glob("seed-*/switch.json")):
        record = json.loads(f.read_text())
        for r in record["rows"]:
            rows.append({"seed": int(record["seed"]), "switch": r["switch"], "score": float(r["score"])})
    return pd.DataFrame(rows, columns=["seed", "switch", "score"])


def program_scores(runs: Path) -> list[float]:
    """The plain program's score of each run under `runs` (`run-KK/hand-coded/result.json`)."""
    files = sorted(Path(runs).glob("run-*/hand-coded/result.json"))
    return [float(json.loads(f.read_text())["summary"]["score_per_100"]) for f in files]


def switch_table(switches: dict[str, Path], runs: dict[str, Path]) -> pd.DataFrame:
    """One tidy table: world, seed, switch, score, with the world's plain program's mean over its runs
    (`program`, NaN where it has none) and the number of those runs."""
    parts = []
    for world, folder in switches.items():
        t = switch_records(folder)
        if t.empty:
            continue
        program = program_scores(runs[world]) if world in runs else []
        parts.append(
            t.assign(
                world=world,
                program=float(np.mean(program)) if program else np.nan,
                program_runs=len(program),
            )
        )
    if not parts:
        raise WlError(f"no switch probe records (seed-K/switch.json) under {', '.join(map(str, switches.values()))}")
    return pd.concat(parts, ignore_index=True)[["world", "seed", "switch", "score", "program", "program_runs"]]


def switch_markdown(tidy: pd.DataFrame) -> str:
    lines = [
        "# Hierarchical Q-learning's switch over the same agents, world by world",
        "",
        "`wl probe switch` (docs/neural.md): the agents and switch hierarchical learns, then over those same",
        "agents the fixed order of the plain program, a switch that imitates it, and that imitation learnt on",
        "by the method's own Q-learning; score per 100 steps, one learning a seed. The plain program is the",
        "world's own, the mean over its runs. Where the fixed switch stays below the program, the agents",
        "bound the method below it, whatever its switch learns.",
        "",
    ]
    for world, t in tidy.groupby("world", sort=False):
        seeds = sorted(t.seed.unique())
        lines += [f"## {world}", "", "| switch | " + " | ".join(f"seed {s}" for s in seeds) + " | mean |"]
        lines.append("| --- |" + " ---: |" * (len(seeds) + 1))
        for name in SWITCHES:
            row = t[t.switch == name].set_index("seed").score
            cells = [f"{row[s]:.2f}" if s in row.index else "-" for s in seeds]
            lines.append(f"| {name} | " + " | ".join(cells) + f" | {row.mean():.2f} |")
        program, n = t.program.iloc[0], int(t.program_runs.iloc[0])
        shown = f"{program:.2f} (mean of {n} runs)" if n else "no runs yet"
        lines += ["", f"The plain program in this world: {shown}.", ""]
    return "\n".join(lines)


def write(switches: dict[str, str], runs: dict[str, str], out: str) -> list[Path]:
    """probe_switch.csv and .md in `out` (atomically), from the probes' and runs' records."""
    from wlcli.results.store import write_text_atomic

    tidy = switch_table({k: Path(v) for k, v in switches.items()}, {k: Path(v) for k, v in runs.items()})
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "probe_switch.csv", folder / "probe_switch.md"]
    write_text_atomic(paths[0], tidy.to_csv(index=False))
    write_text_atomic(paths[1], switch_markdown(tidy))
    return paths
