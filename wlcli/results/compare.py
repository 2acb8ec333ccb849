"""`wl compare`: the paper's two tables, rebuilt from the result records under a folder.

A result record is `<run>/result.json`, written by `wl evaluate --out` or `wl evolve`:

    {"kind": "evaluate" | "evolve", "format": 1, "method": ...,
     "summary": {the fields of `wl evaluate --json`},   # the held-out score for evolve
     "search_best": float | null, "config": {...}, "provenance": {...}}

Records of another format, or damaged ones, are named and skipped, never mixed in. When a
method has several records, the newest (by its `created` stamp) is used.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from wlcli.selection.registry import METHODS

RESULT_FORMAT = 1
RESULT_FILE = "result.json"
REQUIRED = ("kind", "format", "method", "summary", "created")
SUMMARY_REQUIRED = (
    "score_per_100",
    "ci95",
    "memory",
    "updates_learning",
    "updates_exploiting",
    "win_share",
    "leader_switch_rate",
)
ROW_ORDER = (
    "hand-coded",
    "q",
    "hierarchical",
    "wq",
    "collective-happiness",
    "w-learning",
    "w-learning-full",
    "negotiated",
    "collective-unhappiness",
    "random",
    "q-table",
)
PAPER_COMPETITION = {1: 234, 2: 27164, 3: 11978, 4: 558, 5: 10}  # §8, over 39,944 steps


@dataclass
class Loaded:
    """Records found, by method, and the folders skipped with the reason."""

    records: dict[str, dict] = field(default_factory=dict)
    skipped: list[tuple[str, str]] = field(default_factory=list)


def load_records(root: str | Path) -> Loaded:
    """Every result record below `root` (one level of run folders, or deeper)."""
    out = Loaded()
    for path in sorted(Path(root).rglob(RESULT_FILE)):
        try:
            rec = json.loads(path.read_text())
            missing = [k for k in REQUIRED if k not in rec]
            if missing:
                raise ValueError(f"no {missing[0]!r}")
            if rec["format"] != RESULT_FORMAT:
                raise ValueError(f"written by another version of wl (format {rec['format']}, this is {RESULT_FORMAT})")
            gone = [k for k in SUMMARY_REQUIRED if k not in rec["summary"]]
            if gone:
                raise ValueError(f"summary has no {gone[0]!r}")
        except (OSError, ValueError, TypeError) as err:
            out.skipped.append((str(path.parent), str(err)))
            continue
        rec["_folder"] = str(path.parent)
        old = out.records.get(rec["method"])
        if old is None or rec["created"] > old["created"]:
            out.records[rec["method"]] = rec
    return out


def general_table() -> pd.DataFrame:
    """The paper's 'General comparisons between the methods', from the registry."""
    rows = []
    for name in (
        "q",
        "hierarchical",
        "wq",
        "collective-happiness",
        "w-learning",
        "w-learning-full",
        "negotiated",
        "collective-unhappiness",
    ):
        m = METHODS[name]
        learn, exploit = m.paper_updates_learning, m.paper_updates_exploiting
        if name == "negotiated":
            exploit = "1 to n+1"
        if name == "collective-unhappiness":
            learn = "n"
        rows.append(
            {
                "method": m.title,
                "memory": m.symbol,
                "updates learning (per agent)": learn,
                "updates exploiting": exploit,
            }
        )
    return pd.DataFrame(rows)


def house_robot_table(loaded: Loaded) -> pd.DataFrame:
    """The paper's house-robot table with our measurements beside its figures, one row per method.

    Columns: ours (memory in values stored, updates per step learning / exploiting, the search's
    best, the held-out score [95% interval], where it came from), then the paper's.
    """
    rows = []
    for name in ROW_ORDER:
        m = METHODS[name]
        title, p_mem, p_learn, p_exploit, p_score = (
            m.title,
            m.paper_memory,
            m.paper_updates_learning,
            m.paper_updates_exploiting,
            m.paper_score,
        )
        if m.paper_memory_note and p_mem is not None:
            p_mem = f"{p_mem:,} (*)"
        if p_score is None:
            p_score = {
                "collective-happiness": "untested",
                "collective-unhappiness": "untested",
                "q-table": "not in the paper",
                "random": "not in the paper",
            }.get(name)
        rec = loaded.records.get(name)
        row = {"method": title}
        if rec is None:
            row.update(
                {
                    "memory": None,
                    "floats stored": None,
                    "updates L / E": None,
                    "best found": None,
                    "score [95% CI]": None,
                    "from": "not run",
                }
            )
        else:
            s = rec["summary"]
            best = rec.get("search_best")
            learns = m.uses_q or m.full_space
            row.update(
                {
                    "memory": s["memory"] if learns else "n/applicable",
                    "floats stored": s.get("parameters", s["memory"]) if learns else "n/applicable",
                    "updates L / E": (
                        f"{s['updates_learning']:.2f} / {s['updates_exploiting']:.2f}" if learns else "n/applicable"
                    ),
                    "best found": None if best is None else f"{best:.3f}",
                    "score [95% CI]": f"{s['score_per_100']:.3f} [{s['ci95'][0]:.2f}, {s['ci95'][1]:.2f}]",
                    "from": f"{rec['kind']}, {s.get('repeats', '?')} x {s.get('steps', '?')} steps",
                }
            )
        row.update({"paper memory": p_mem, "paper updates L / E": f"{p_learn} / {p_exploit}", "paper score": p_score})
        rows.append(row)
    return pd.DataFrame(rows, dtype=object)


def house_robot_notes() -> list[str]:
    """Footnotes for the rows whose paper figure is marked (*)."""
    return [
        f"(*) {m.title}: {m.paper_memory_note}." for m in METHODS.values() if m.paper_memory_note and m.paper_memory
    ]


def competition_table(loaded: Loaded) -> pd.DataFrame | None:
    """Negotiated W-learning's competition lengths beside the paper's (§8), as shares."""
    rec = loaded.records.get("negotiated")
    if rec is None or "competition_length" not in rec["summary"]:
        return None
    ours = {int(k): v for k, v in rec["summary"]["competition_length"].items()}
    n_ours, n_paper = sum(ours.values()) or 1, sum(PAPER_COMPETITION.values())
    return pd.DataFrame(
        [
            {
                "length": L,
                "ours": ours.get(L, 0),
                "ours share": round(ours.get(L, 0) / n_ours, 4),
                "paper": PAPER_COMPETITION.get(L, 0),
                "paper share": round(PAPER_COMPETITION.get(L, 0) / n_paper, 4),
            }
            for L in range(1, 10)
        ]
    )


def winners_table(loaded: Loaded) -> pd.DataFrame:
    """Win share per agent and leader-switch rate per method (single-mindedness, the paper's Figure 4)."""
    rows = []
    for name in ROW_ORDER:
        rec = loaded.records.get(name)
        if rec is None:
            continue
        s = rec["summary"]
        rows.append(
            {
                "method": name,
                **{k: round(v, 3) for k, v in s["win_share"].items()},
                "leader switch rate": round(s["leader_switch_rate"], 3),
            }
        )
    return pd.DataFrame(rows)


def to_markdown(df: pd.DataFrame) -> str:
    """A GitHub table (pandas' own needs the tabulate package)."""

    def cell(v):
        if v is None or (isinstance(v, float) and pd.isna(v)):
            return "-"
        return f"{v:,}" if isinstance(v, int) and not isinstance(v, bool) else str(v)

    head = "| " + " | ".join(map(str, df.columns)) + " |"
    rule = "| " + " | ".join("---" for _ in df.columns) + " |"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.astype(object).itertuples(index=False)]
    return "\n".join([head, rule, *body]) + "\n"
