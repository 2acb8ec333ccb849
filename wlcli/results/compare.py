"""`wl compare`: the paper's two tables, rebuilt from the result records under a folder
(`wlcli.results.records` reads them).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from wlcli.results.records import (  # noqa: F401  (re-exported: the record format and its reader)
    DEFAULT_WORLD,
    REQUIRED,
    RESULT_FILE,
    RESULT_FORMAT,
    SUMMARY_REQUIRED,
    Loaded,
    load_by_world,
    load_records,
    record_world,
)
from wlcli.selection.registry import METHODS

ROW_ORDER = (
    "hand-coded",
    "hand-coded-plus",
    "q",
    "hierarchical",
    "agent-hierarchy",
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
                "method": name,
                "title": m.title,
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
                "agent-hierarchy": "not in the paper",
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
                    "tuning": None,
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
                    "best found": _best_cell(best, rec.get("search_best_ci")),
                    "score [95% CI]": f"{s['score_per_100']:.3f} {_interval(s['ci95'])}",
                    "from": f"{rec['kind']}, {s.get('repeats', '?')} x {s.get('steps', '?')} steps",
                    "tuning": _tuning_cell(rec, learns),
                }
            )
        row.update({"paper memory": p_mem, "paper updates L / E": f"{p_learn} / {p_exploit}", "paper score": p_score})
        rows.append(row)
    return pd.DataFrame(rows, dtype=object)


def tuning_budget(rec: dict | None) -> tuple[int | None, int | None]:
    """(trials, repetitions) of the `wl tune` behind a record's learning settings, or (None, None)."""
    tune = ((rec or {}).get("config") or {}).get("tune")
    if tune is None and rec and rec.get("_folder"):  # a search's record: its folder's config.json says
        try:
            tune = json.loads((Path(rec["_folder"]) / "config.json").read_text()).get("tune")
        except (OSError, ValueError):
            tune = None
    tune = tune or {}
    return tune.get("trials"), tune.get("repeats")


def _tuning_cell(rec: dict, learns: bool) -> str:
    if not learns:
        return "n/applicable"
    trials, repeats = tuning_budget(rec)
    return "untuned" if trials is None else f"{trials} x {repeats}"


def _best_cell(best: float | None, band: list | None) -> str | None:
    if best is None:
        return None
    return f"{best:.3f}" if not band else f"{best:.3f} {_interval(band)}"


def _interval(band: list | None) -> str:
    """[low, high] to two places; a bound a record could not measure (null) shows as -."""
    low, high = band if band else (None, None)
    return "[" + ", ".join("-" if x is None else f"{x:.2f}" for x in (low, high)) + "]"


def house_robot_notes() -> list[str]:
    """Footnotes for the rows whose paper figure is marked (*)."""
    return [
        f"(*) {m.title}: {m.paper_memory_note}." for m in METHODS.values() if m.paper_memory_note and m.paper_memory
    ]


def _paper_number(text) -> float | None:
    """The paper's updates-per-step cell as a number ("average 2.3" -> 2.3), None if it has none."""
    for word in str(text).split():
        try:
            return float(word)
        except ValueError:
            continue
    return None


def house_robot_tidy(loaded: Loaded, world: str = DEFAULT_WORLD) -> pd.DataFrame:
    """The house-robot table for programs: one row per method id, one number per cell."""
    rows = []
    for name in ROW_ORDER:
        m = METHODS[name]
        rec = loaded.records.get(name)
        s = rec["summary"] if rec else {}
        learns = m.uses_q or m.full_space
        row = {
            "world": world,
            "method": name,
            "title": m.title,
            "section": m.section,
            "beyond_paper": "[beyond the paper]" in m.title or name == "random",
            "source": rec["kind"] if rec else None,
            "repeats": s.get("repeats"),
            "steps": s.get("steps"),
            "score": s.get("score_per_100"),
            "ci_low": (s["ci95"] or [None, None])[0] if rec else None,
            "ci_high": (s["ci95"] or [None, None])[1] if rec else None,
            "best_found": rec.get("search_best") if rec else None,
            "best_found_ci_low": None,
            "best_found_ci_high": None,
            "memory": s.get("memory") if learns else None,
            "parameters": s.get("parameters", s.get("memory")) if learns and rec else None,
            "updates_learning": s.get("updates_learning") if learns else None,
            "updates_exploiting": s.get("updates_exploiting") if learns else None,
            "tune_trials": tuning_budget(rec)[0] if learns else None,
            "tune_repeats": tuning_budget(rec)[1] if learns else None,
            "stuck_rate": s.get("stuck_rate"),
            "stay_rate": s.get("stay_rate"),
            "paper_memory": m.paper_memory,
            "paper_updates_learning": _paper_number(m.paper_updates_learning),
            "paper_updates_exploiting": _paper_number(m.paper_updates_exploiting),
            "paper_score": m.paper_score,
        }
        band = (rec or {}).get("search_best_ci")
        if band:
            row["best_found_ci_low"], row["best_found_ci_high"] = band
        rows.append(row)
    return pd.DataFrame(rows)


def breakdown_tidy(loaded: Loaded, world: str = DEFAULT_WORLD) -> pd.DataFrame:
    """Where each method's points come from: one row per method x reward term (long format)."""
    rows = []
    for name in ROW_ORDER:
        rec = loaded.records.get(name)
        if rec is None or "breakdown" not in rec["summary"]:
            continue
        for term, v in rec["summary"]["breakdown"].items():
            rows.append(
                {
                    "world": world,
                    "method": name,
                    "term": term,
                    "events_per_100": v["events_per_100"],
                    "points_per_100": v["points_per_100"],
                }
            )
    return pd.DataFrame(rows, columns=["world", "method", "term", "events_per_100", "points_per_100"])


def breakdown_table(loaded: Loaded) -> pd.DataFrame:
    """The breakdown for reading: a row per method, points per 100 steps by term, stuck and stay rates."""
    rows = []
    for name in ROW_ORDER:
        rec = loaded.records.get(name)
        if rec is None or "breakdown" not in rec["summary"]:
            continue
        s = rec["summary"]
        row = {"method": METHODS[name].title}
        for term, v in s["breakdown"].items():
            row[term.replace("_", " ")] = f"{v['points_per_100']:+.2f} ({v['events_per_100']:.2f})"
        row["score"] = f"{s['score_per_100']:.2f}"
        row["stuck"] = f"{s['stuck_rate']:.1%}"
        row["stay"] = f"{s['stay_rate']:.1%}"
        rows.append(row)
    return pd.DataFrame(rows, dtype=object)


PAPER_ORDERINGS = (
    ("negotiated", ">", "wq"),
    ("wq", ">", "w-learning-full"),
    ("w-learning-full", ">", "hierarchical"),
    ("w-learning-full", ">", "w-learning"),
    ("hierarchical", "~", "w-learning"),
    ("hierarchical", ">", "hand-coded"),
    ("w-learning", ">", "hand-coded"),
    ("wq", ">", "hand-coded"),
    ("negotiated", ">", "hand-coded"),
    ("hand-coded", ">", "q"),
)
"""The paper's orderings (its house-robot table): negotiated > W=Q > W-full > hierarchical ≈
W-subspaces > hand-coded > monolithic Q, as pairs, with every W-method above hand-coded."""


def ordering_verdict(a: dict | None, relation: str, b: dict | None) -> str:
    """Whether a paper ordering holds between two summaries, judged where their 95% intervals separate.

    '>' : "holds" (a's interval above b's), "reversed" (below), "not separated" (they overlap).
    '~' : "holds" (they overlap), "differs" (separated). "not run" when either is missing.
    """
    if a is None or b is None:
        return "not run"
    if None in (a["ci95"] or [None]) or None in (b["ci95"] or [None]):
        return "no interval"
    (a_lo, a_hi), (b_lo, b_hi) = a["ci95"], b["ci95"]
    above, below = a_lo > b_hi, a_hi < b_lo
    if relation == "~":
        return "differs" if (above or below) else "holds"
    return "holds" if above else ("reversed" if below else "not separated")


def sensitivity_tidy(by_world: dict[str, Loaded]) -> pd.DataFrame:
    """Per world and method: the held-out score, its interval, and the ratio to that world's hand-coded.

    The ratio is left empty where hand-coded scores 0 or less (spec-1): it would flip sign.
    """
    rows = []
    for world in sorted(w for w in by_world if w):
        loaded = by_world[world]
        hand = loaded.records.get("hand-coded")
        hand_score = hand["summary"]["score_per_100"] if hand else None
        for name in ROW_ORDER:
            rec = loaded.records.get(name)
            if rec is None:
                continue
            s = rec["summary"]
            ratio = s["score_per_100"] / hand_score if hand_score is not None and hand_score > 0 else None
            rows.append(
                {
                    "world": world,
                    "method": name,
                    "score": s["score_per_100"],
                    "ci_low": (s["ci95"] or [None, None])[0],
                    "ci_high": (s["ci95"] or [None, None])[1],
                    "ratio_to_hand_coded": ratio,
                    "above_hand_coded": ordering_verdict(s, ">", hand["summary"] if hand else None)
                    if name != "hand-coded"
                    else None,
                    "paper_score": METHODS[name].paper_score,
                }
            )
    return pd.DataFrame(
        rows,
        columns=[
            "world",
            "method",
            "score",
            "ci_low",
            "ci_high",
            "ratio_to_hand_coded",
            "above_hand_coded",
            "paper_score",
        ],
    )


def orderings_tidy(by_world: dict[str, Loaded]) -> pd.DataFrame:
    """Per world, each of the paper's orderings and whether it holds where intervals separate."""
    rows = []
    for world in sorted(w for w in by_world if w):
        recs = by_world[world].records
        for a, rel, b in PAPER_ORDERINGS:
            sa, sb = (recs[n]["summary"] if n in recs else None for n in (a, b))
            rows.append({"world": world, "ordering": f"{a} {rel} {b}", "verdict": ordering_verdict(sa, rel, sb)})
    return pd.DataFrame(rows, columns=["world", "ordering", "verdict"])


def sensitivity_markdown(by_world: dict[str, Loaded]) -> str:
    """Two tables for reading: scores (ratio to hand-coded) per method x world, and the orderings."""
    tidy = sensitivity_tidy(by_world)
    worlds = sorted(w for w in by_world if w)
    lines = ["Held-out score per 100 steps [95% CI] (ratio to that world's hand-coded)\n"]
    rows = []
    for name in ROW_ORDER:
        row = {"method": METHODS[name].title, "paper": METHODS[name].paper_score}
        for world in worlds:
            hit = tidy[(tidy.world == world) & (tidy.method == name)]
            if hit.empty:
                row[world] = None
                continue
            r = hit.iloc[0]
            ratio = "" if pd.isna(r.ratio_to_hand_coded) else f" ({r.ratio_to_hand_coded:.2f})"
            row[world] = f"{r.score:.2f} [{r.ci_low:.2f}, {r.ci_high:.2f}]{ratio}"
        rows.append(row)
    lines.append(to_markdown(pd.DataFrame(rows, dtype=object)))
    lines.append("\nThe paper's orderings, judged where the 95% intervals separate\n")
    orders = orderings_tidy(by_world)
    wide = orders.pivot(index="ordering", columns="world", values="verdict").reindex(
        [f"{a} {r} {b}" for a, r, b in PAPER_ORDERINGS]
    )
    lines.append(to_markdown(wide.reset_index()))
    return "\n".join(lines)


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
