"""The fit of a map's cells to the paper's table (issue 37; the rule: docs/map.md, "The fit to the
paper's table"). Arrays in, tables out; nothing here reads a file.

    paper = paper_ratios({"hand-coded": 8.612, "q": 6.285, ...})   # method -> the paper's ratio
    fits = fit_table(scores, paper)       # one row per cell: ratios [95% CI], distance [95% CI], rank
    loo = leave_one_out(fits, paper)      # per method: the cell the other methods choose, its prediction

`scores` is {cell: {method: [run_1, run_2, ...]}}, each run an array [K] of its evaluation
repetitions' scores (a result record's `summary.scores`; K = 20 in the map). The rule:

- A method's score in a cell is the mean over its runs of each run's mean over its repetitions (one
  run: the record's `score_per_100`). Its **ratio** is that score over the cell's `hand-coded`
  score; a cell whose plain program scores 0 or less has no ratios and is not fitted.
- The **distance** of a cell is the root mean square, over the fitted methods M (those the paper
  scores, hand-coded aside, that the map runs), of (cell's ratio - paper's ratio). A cell lacking
  a method of M is not fitted (its distance would be over fewer terms).
- Its **interval** is the percentile bootstrap (95%): every method's score is redrawn on its own,
  from its runs' scores when it has 2 runs or more, else from its one run's repetitions; each
  draw gives ratios and a distance. A draw whose plain-program mean is 0 or less counts as
  infinitely far and leaves the ratios' intervals unbounded.
- **Leave one method out**: for each method of M, the cell nearest to the paper by the other
  methods of M alone, and that cell's ratio for the left-out method against the paper's. A
  cell **explains** a method where the paper's ratio lies inside that cell's interval for it; a
  method no cell explains is flagged.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from wlcli.results import stats as S
from wlcli.results.claims import _rng  # a row's generator, keyed by the row (claims' rule)

HAND = "hand-coded"
"""The method every ratio is to."""
LEVEL = 0.95
RESAMPLES = 10_000


def paper_ratios(paper_scores: dict[str, float]) -> dict[str, float]:
    """The paper's score of each method over its hand-coded score: {method: ratio}, hand-coded aside,
    in the order given."""
    if HAND not in paper_scores or not paper_scores[HAND] > 0:
        raise ValueError("the paper's scores need a positive hand-coded score")
    return {m: float(s) / float(paper_scores[HAND]) for m, s in paper_scores.items() if m != HAND}


def method_draws(runs: list, rng: np.random.Generator, resamples: int) -> tuple[float, np.ndarray, str]:
    """(score, draws [resamples], unit): a method's score in a cell (the mean of its runs' means), its
    bootstrap means, and what was redrawn: "runs" (2 runs or more) or "repetitions" (one run)."""
    runs = [np.asarray(r, dtype=np.float64).ravel() for r in runs]
    if not runs or any(r.size == 0 for r in runs):
        raise ValueError("every run needs at least one repetition's score")
    means = np.array([r.mean() for r in runs])
    x, unit = (means, "runs") if means.size >= 2 else (runs[0], "repetitions")
    draws = S.stratified_resample([x], rng, resamples).mean(axis=1)
    return float(means.mean()), draws, unit


def _distance(ratios: np.ndarray, paper: np.ndarray) -> np.ndarray:
    """RMS over the first axis of ratios [M, ...] minus the paper's [M]: [...]."""
    return np.sqrt(np.mean((ratios - paper.reshape((-1,) + (1,) * (ratios.ndim - 1))) ** 2, axis=0))


def cell_fit(cell_scores: dict, paper: dict[str, float], rng: np.random.Generator, resamples: int = RESAMPLES) -> dict:
    """One cell's row: `fitted`, and where fitted the plain program's score, every method's ratio with
    its interval ("{m}_ratio", "{m}_lo", "{m}_hi"), the distance with its interval, the fewest runs
    of a method and what the bootstrap redrew."""
    methods = list(paper)
    missing = [m for m in (HAND, *methods) if m not in cell_scores]
    if missing:
        return {"fitted": False, "note": f"no {', '.join(missing)}"}
    hand, hand_draws, unit = method_draws(cell_scores[HAND], rng, resamples)
    if not hand > 0:
        return {"fitted": False, "note": f"hand-coded scores {hand:.2f}: no ratio to it"}
    units = {unit}
    ratios = np.zeros(len(methods))
    draws = np.zeros((len(methods), resamples))
    ok = hand_draws > 0  # [B]
    safe = np.where(ok, hand_draws, 1.0)
    for i, m in enumerate(methods):
        score, d, u = method_draws(cell_scores[m], rng, resamples)
        units.add(u)
        ratios[i], draws[i] = score / hand, d / safe
    p = np.array([paper[m] for m in methods])
    tail = (1.0 - LEVEL) / 2.0
    dist_draws = np.where(ok, _distance(draws, p), np.inf)
    lo, hi = np.quantile(dist_draws, [tail, 1.0 - tail], method="inverted_cdf")
    row = {
        "fitted": True,
        "note": None,
        "runs": min(len(cell_scores[m]) for m in (HAND, *methods)),
        "resampled": units.pop() if len(units) == 1 else "mixed",
        "hand_coded": hand,
        "distance": float(_distance(ratios, p)),
        "distance_lo": float(lo),
        "distance_hi": float(hi),
    }
    for i, m in enumerate(methods):
        r_lo, r_hi = np.quantile(draws[i], [tail, 1.0 - tail]) if ok.all() else (-np.inf, np.inf)
        row.update({f"{m}_ratio": float(ratios[i]), f"{m}_lo": float(r_lo), f"{m}_hi": float(r_hi)})
    return row


def fit_table(scores: dict, paper: dict[str, float], seed: int = 0, resamples: int = RESAMPLES) -> pd.DataFrame:
    """One row per cell of `scores`: `cell_fit`'s columns, `rank` (1 = nearest the paper) and
    `within_best` (its distance inside the nearest cell's interval); fitted cells first, by distance."""
    rows = [{"cell": c, **cell_fit(scores[c], paper, _rng(seed, "fit", c), resamples)} for c in scores]
    table = pd.DataFrame(rows)
    if "distance" not in table:
        table["distance"] = np.nan
    table = table.sort_values(["distance", "cell"], na_position="last", kind="stable").reset_index(drop=True)
    fitted = table.fitted.astype(bool)
    table["rank"] = pd.Series(range(1, len(table) + 1), dtype="Int64").where(fitted)
    table["within_best"] = False
    if fitted.any():
        table.loc[fitted, "within_best"] = table.distance[fitted] <= table.distance_hi.iloc[0]
    first = ["cell", "rank", "within_best"]
    return table[first + [c for c in table.columns if c not in first]]


def leave_one_out(fits: pd.DataFrame, paper: dict[str, float]) -> pd.DataFrame:
    """One row per method of `paper`: the cell nearest the paper by the other methods' ratios
    (`chosen_cell`, its distance over them), the left-out method's ratio there [95% CI] against
    the paper's, whether that interval holds the paper's ratio, how many cells' intervals do
    (`cells_explaining`, and which), the cell whose ratio is nearest the paper's, and `explained`."""
    fitted = fits[fits.fitted.astype(bool)]
    rows = []
    for m in paper:
        others = [o for o in paper if o != m]
        p = paper[m]
        row = {"method": m, "paper_ratio": p}
        if fitted.empty or not others:
            rows.append({**row, "explained": None})
            continue
        ratios = fitted[[f"{o}_ratio" for o in others]].to_numpy().T  # [M-1, cells]
        d = _distance(ratios, np.array([paper[o] for o in others]))
        order = np.lexsort((fitted.cell.to_numpy(), d))  # nearest first, ties by cell id
        best = fitted.iloc[order[0]]
        lo, hi = fitted[f"{m}_lo"].to_numpy(), fitted[f"{m}_hi"].to_numpy()
        inside = (lo <= p) & (p <= hi)
        gap = np.abs(fitted[f"{m}_ratio"].to_numpy() - p)
        closest = fitted.iloc[int(np.lexsort((fitted.cell.to_numpy(), gap))[0])]
        rows.append(
            {
                **row,
                "chosen_cell": best.cell,
                "chosen_distance": float(d[order[0]]),
                "predicted_ratio": float(best[f"{m}_ratio"]),
                "predicted_lo": float(best[f"{m}_lo"]),
                "predicted_hi": float(best[f"{m}_hi"]),
                "difference": float(best[f"{m}_ratio"] - p),
                "inside_chosen": bool(best[f"{m}_lo"] <= p <= best[f"{m}_hi"]),
                "cells_explaining": int(inside.sum()),
                "explaining_cells": ";".join(fitted.cell[inside]),
                "closest_cell": closest.cell,
                "closest_ratio": float(closest[f"{m}_ratio"]),
                "explained": bool(inside.any()),
            }
        )
    return pd.DataFrame(rows)


INFER_RUNS = 3
"""The fewest runs of every fitted method a cell needs to be the inferred world (the map across
learnings' count, `make map-runs`)."""


def inferred(fits: pd.DataFrame, min_runs: int = INFER_RUNS) -> pd.DataFrame:
    """The inferred world (issue 37, docs/map.md "The inferred world"): among the fitted cells of `fits`
    (one or more fit tables concatenated, a `grid` column naming each row's table) with at least
    `min_runs` runs of every fitted method, the nearest to the paper's table by distance (ties by grid,
    then cell id), and the runner-up where its distance lies inside the winner's interval. Rows of
    `fits`, nearest first, with `role` "inferred" or "runner-up"; empty when no cell qualifies.

    The rule was committed before any run in the world it picks; the world is chosen by learned
    scores and is labelled so wherever it is reported; nothing is tuned or calibrated in it."""
    ok = fits.fitted.astype(bool) & (pd.to_numeric(fits.get("runs"), errors="coerce").fillna(0) >= min_runs)
    pool = fits[ok].sort_values(["distance", "grid", "cell"], kind="stable").reset_index(drop=True)
    if pool.empty:
        return pool.assign(role=pd.Series(dtype=str))
    chosen = pool.iloc[:1].assign(role="inferred")
    if len(pool) > 1 and pool.distance.iloc[1] <= pool.distance_hi.iloc[0]:
        chosen = pd.concat([chosen, pool.iloc[1:2].assign(role="runner-up")], ignore_index=True)
    return chosen
