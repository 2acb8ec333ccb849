"""README's headline (issue 37): the paper's table beside ours in several worlds, each across its independent
runs, and each of the paper's claims with its verdict in each world, read from the worlds' across-runs and
claims tables (`wl runs --steps tables`: across_runs.csv, claims.csv).

    write({"default": ("results/tables", "default"),
           "inferred": ("results/tables/inferred", "noise0.10-noslide-walls4")}, "results/tables")
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from wlcli.errors import WlError
from wlcli.selection.registry import METHODS

PROGRAM = "hand-coded"
"""Every ratio is a score over this method's in the same world (the paper's too: 8.612)."""

ORDER = ("hand-coded", "q", "hierarchical", "w-learning", "wq", "w-learning-full", "negotiated",
         "collective-happiness", "collective-unhappiness")  # fmt: skip
"""The rows first, as the paper's table and README give them; the project's own methods follow."""


def _world_rows(folder: Path, world: str, what: str) -> pd.DataFrame:
    path = Path(folder) / f"{what}.csv"
    if not path.is_file():
        raise WlError(f"{path}: no such table; make it with `wl runs --out RUNS --steps tables --tables {folder}`")
    t = pd.read_csv(path)
    return t[t.world == world]  # none where no run of the world has landed yet: its columns stay empty


def scores(worlds: dict[str, tuple[str | Path, str]]) -> pd.DataFrame:
    """One row per method (the registry's order) run in the first world: the paper's score and ratio, and
    for each world (label -> (tables folder, world name)) its runs, mean, interval and ratio."""
    paper_program = METHODS[PROGRAM].paper_score
    out = None
    for label, (folder, world) in worlds.items():
        t = _world_rows(Path(folder), world, "across_runs").set_index("method")
        program = t["mean"].get(PROGRAM, np.nan) if not t.empty else np.nan
        part = pd.DataFrame(
            {
                f"{label}_runs": t["runs"],
                f"{label}_mean": t["mean"],
                f"{label}_lo": t["mean_lo"],
                f"{label}_hi": t["mean_hi"],
                f"{label}_ratio": t["mean"] / program,
            }
        )
        out = part if out is None else out.join(part, how="left")
    order = [m for m in ORDER if m in out.index] + [m for m in METHODS if m in out.index and m not in ORDER]
    out = out.loc[order]
    paper = pd.Series({m: METHODS[m].paper_score for m in order}, dtype=float)
    out.insert(0, "paper_ratio", paper / paper_program)
    out.insert(0, "paper", paper)
    out.insert(0, "title", [METHODS[m].title for m in order])
    return out.rename_axis("method").reset_index()


def claims(worlds: dict[str, tuple[str | Path, str]]) -> pd.DataFrame:
    """One row per claim of the paper (the first world's order): each world's P(X > Y) of its weakest
    comparison, its interval and verdict."""
    out = None
    for label, (folder, world) in worlds.items():
        t = _world_rows(Path(folder), world, "claims").set_index("claim")
        part = pd.DataFrame(
            {
                f"{label}_weakest": t["weakest"],
                f"{label}_p": t["p_improve"],
                f"{label}_lo": t["p_lo"],
                f"{label}_hi": t["p_hi"],
                f"{label}_verdict": t["verdict"],
            }
        )
        out = part if out is None else out.join(part, how="left")
    return out.rename_axis("claim").reset_index()


def _ci(mean, lo, hi) -> str:
    return "-" if pd.isna(mean) else f"{mean:.2f} [{lo:.2f}, {hi:.2f}]"


def markdown(table: pd.DataFrame, verdicts: pd.DataFrame, titles: dict[str, str]) -> str:
    """The two tables as README shows them; `titles` names each world's column (label -> heading)."""
    labels = list(titles)
    head = ["method", "paper", "paper ratio"]
    for label in labels:
        head += [f"{titles[label]}: mean [95% CI]", "ratio"]
    lines = ["| " + " | ".join(head) + " |", "| --- | ---: | ---: |" + " --- | ---: |" * len(labels)]
    for _, r in table.iterrows():
        cells = [r.title, "untested" if pd.isna(r.paper) else f"{r.paper:.3f}",
                 "" if pd.isna(r.paper_ratio) else f"{r.paper_ratio:.2f}"]  # fmt: skip
        for label in labels:
            n = r[f"{label}_runs"]
            shown = _ci(r[f"{label}_mean"], r[f"{label}_lo"], r[f"{label}_hi"])
            runs = "" if pd.isna(n) else f" ({int(n)} run{'s' if int(n) != 1 else ''})"
            cells += [shown + runs, "" if pd.isna(n) else f"{r[f'{label}_ratio']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "| the paper's claim | " + " | ".join(f"{titles[k]}: verdict, P(X > Y) [95% CI]" for k in labels) + " |",
    ]
    lines.append("| --- |" + " --- |" * len(labels))
    for _, r in verdicts.iterrows():
        cells = [r.claim]
        for label in labels:
            v = r[f"{label}_verdict"]
            if pd.isna(v):
                cells.append("-")
                continue
            weakest = r[f"{label}_weakest"]
            aside = f" ({weakest})" if isinstance(weakest, str) and weakest != r.claim else ""
            cells.append(f"{v}, {_ci(r[f'{label}_p'], r[f'{label}_lo'], r[f'{label}_hi'])}{aside}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write(worlds: dict[str, tuple[str, str]], titles: dict[str, str], out: str) -> list[Path]:
    """headline.{md,csv} and headline_claims.csv in `out`, atomically."""
    from wlcli.results.store import write_text_atomic

    if set(titles) != set(worlds):
        raise WlError(f"titles for {sorted(titles)}, worlds {sorted(worlds)}: give one title a world")
    table, verdicts = scores(worlds), claims(worlds)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "headline.csv", folder / "headline_claims.csv", folder / "headline.md"]
    write_text_atomic(paths[0], table.to_csv(index=False))
    write_text_atomic(paths[1], verdicts.to_csv(index=False))
    head = "# The headline: the paper's table beside ours, across independent runs\n\n"
    write_text_atomic(paths[2], head + markdown(table, verdicts, titles))
    return paths
