"""The map's tables (`wl map`): every cell's calibration, every method's score and ratio to that
cell's plain program, and where each of the paper's claims holds.

    tidy = map_tidy(cells)              # one row per cell x method (cells without runs: one row)
    text = map_markdown(grid, cells)    # the tables for reading

Ratios are to the cell's own `hand-coded` held-out score (seed and repetitions as every other row
of the cell), not to the calibration mean, so numerator and denominator come from one protocol.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from wlcli.results.compare import PAPER_ORDERINGS, ROW_ORDER, ordering_verdict, to_markdown

W_METHODS = ("wq", "w-learning", "negotiated")
"""The W-methods the paper tested that the map runs (w-learning-full is left out, docs/map.md)."""

CLAIMS = tuple(f"{a} {r} {b}" for a, r, b in PAPER_ORDERINGS) + ("every W-method > hand-coded",)
"""The paper's orderings (its house-robot table), and its conclusion (§11) as one claim: each of
W=Q, W-learning and negotiated W-learning above the plain program."""


def _shape_cols(cell) -> dict:
    cal = cell.calibration or {}
    knobs = cal.get("rates", cal.get("knobs", {}))  # every knob's value in the world, moved or not
    return {
        "cell": cell.id,
        "action_noise": cell.shape["action_noise"],
        "wall_slide": cell.shape["wall_slide"],
        "internal_walls": cell.shape["internal_walls"],
        "landed": cal.get("landed"),
        "p_grow": knobs.get("p_grow"),
        "p_ignite": knobs.get("p_ignite"),
        "calibration_score": cal.get("score"),
    }


def calibration_tidy(cells) -> pd.DataFrame:
    """One row per cell: its shape, whether it landed, the knobs' values, the plain program's means."""
    rows = []
    for cell in cells:
        cal = cell.calibration or {}
        confirm = cal.get("confirm", {})
        rows.append(
            {
                **_shape_cols(cell),
                "calibrated": cell.calibration is not None,
                "candidates_measured": len(cal.get("trail", [])),
                "confirm_score": confirm.get("mean"),
                "confirm_se": confirm.get("se"),
                "reason": cal.get("reason") or None,
            }
        )
    return pd.DataFrame(rows)


def map_tidy(cells) -> pd.DataFrame:
    """One row per cell x method run there: score, interval, ratio to the cell's hand-coded, verdict."""
    rows = []
    for cell in cells:
        hand = cell.records.get("hand-coded")
        hand_s = hand["summary"] if hand else None
        for name in ROW_ORDER:
            rec = cell.records.get(name)
            if rec is None:
                continue
            s = rec["summary"]
            ratio = None
            if hand_s is not None and hand_s["score_per_100"] > 0:
                ratio = s["score_per_100"] / hand_s["score_per_100"]
            rows.append(
                {
                    **_shape_cols(cell),
                    "method": name,
                    "source": rec["kind"],
                    "score": s["score_per_100"],
                    "ci_low": s["ci95"][0],
                    "ci_high": s["ci95"][1],
                    "ratio_to_hand_coded": ratio,
                    "above_hand_coded": None if name == "hand-coded" else ordering_verdict(s, ">", hand_s),
                    "world_file": (rec.get("config") or {}).get("world_name"),
                }
            )
    columns = list(_shape_cols(cells[0]).keys()) if cells else []
    columns += ["method", "source", "score", "ci_low", "ci_high", "ratio_to_hand_coded", "above_hand_coded"]
    return pd.DataFrame(rows, columns=columns + ["world_file"])


def claim_verdict(records: dict, claim: str) -> str:
    """One claim in one cell, judged where the 95% intervals separate: holds, reversed, not separated,
    differs (for ~), or not run."""
    if claim == "every W-method > hand-coded":
        verdicts = [claim_verdict(records, f"{m} > hand-coded") for m in W_METHODS]
        if "not run" in verdicts:
            return "not run"
        if all(v == "holds" for v in verdicts):
            return "holds"
        return "reversed" if all(v == "reversed" for v in verdicts) else "not separated"
    a, rel, b = claim.split(" ")
    sa, sb = (records[n]["summary"] if n in records else None for n in (a, b))
    return ordering_verdict(sa, rel, sb)


def claims_tidy(cells) -> pd.DataFrame:
    """One row per claim x landed cell with runs: the verdict."""
    rows = []
    for cell in cells:
        if not cell.records:
            continue
        for claim in CLAIMS:
            rows.append({"claim": claim, "cell": cell.id, "verdict": claim_verdict(cell.records, claim)})
    return pd.DataFrame(rows, columns=["claim", "cell", "verdict"])


VERDICTS = ("holds", "reversed", "not separated", "differs", "not run")


def claims_summary(claims: pd.DataFrame) -> pd.DataFrame:
    """Per claim: how many cells give each verdict, and which cells it holds or is reversed in."""
    rows = []
    for claim in CLAIMS:
        sub = claims[claims.claim == claim]
        row = {"claim": claim}
        for v in VERDICTS:
            row[v] = int((sub.verdict == v).sum())
        row["holds in"] = ", ".join(sub.cell[sub.verdict == "holds"]) or "-"
        row["reversed in"] = ", ".join(sub.cell[sub.verdict == "reversed"]) or "-"
        rows.append(row)
    return pd.DataFrame(rows, dtype=object)


def map_markdown(grid, cells) -> str:
    """The map for reading: the calibration of every cell, the ratios per cell and method, the claims."""
    cal = calibration_tidy(cells)
    lines = [
        f"# The map of worlds ({grid.path})\n",
        f"Every cell calibrated by `hand-coded` alone: its knobs ({', '.join(k.field for k in grid.knobs)}, in this "
        f"order) bisected until its mean over {grid.repetitions} repetitions (seed {grid.seed}) lies in "
        f"{grid.target} ± {grid.tolerance}; 'confirm' is {grid.repetitions} more repetitions (seed "
        f"{grid.confirm_seed}), reported only.\n",
    ]
    rows = []
    for r in cal.itertuples(index=False):
        status = "not yet" if not r.calibrated else ("yes" if r.landed else f"no: {r.reason}")
        rows.append(
            {
                "cell": r.cell,
                "noise": r.action_noise,
                "slide": "on" if r.wall_slide else "off",
                "walls": r.internal_walls,
                "landed": status,
                "p_grow": _fmt(r.p_grow, 4),
                "p_ignite": _fmt(r.p_ignite, 4),
                "hand-coded (calibration)": _fmt(r.calibration_score, 2),
                "confirm": _fmt(r.confirm_score, 2),
                "candidates": r.candidates_measured,
            }
        )
    lines.append(to_markdown(pd.DataFrame(rows, dtype=object)))
    tidy = map_tidy(cells)
    if not tidy.empty:
        lines.append(
            f"\n## Ratio to the cell's hand-coded (held out, {grid.repeats} repetitions, seed {grid.runs_seed})\n\n"
            "(+): above hand-coded with separated 95% intervals; (-): below; no mark: not separated.\n"
        )
        methods = [m for m in ROW_ORDER if m in set(tidy.method) and m != "hand-coded"]
        rows = []
        for cell in cells:
            sub = tidy[tidy.cell == cell.id]
            if sub.empty:
                continue
            hand = sub[sub.method == "hand-coded"]
            row = {
                "cell": cell.id,
                "hand-coded": f"{hand.score.iloc[0]:.2f}" if not hand.empty else "-",
            }
            for m in methods:
                hit = sub[sub.method == m]
                if hit.empty or pd.isna(hit.ratio_to_hand_coded.iloc[0]):
                    row[m] = "-"
                    continue
                mark = {"holds": " (+)", "reversed": " (-)"}.get(hit.above_hand_coded.iloc[0], "")
                row[m] = f"{hit.ratio_to_hand_coded.iloc[0]:.2f}{mark}"
            rows.append(row)
        lines.append(to_markdown(pd.DataFrame(rows, dtype=object)))
        lines.append("\n## The paper's claims, cell by cell (judged where the 95% intervals separate)\n")
        lines.append(to_markdown(claims_summary(claims_tidy(cells))))
    return "\n".join(lines)


def _fmt(v, digits: int) -> str:
    return "-" if v is None or (isinstance(v, float) and pd.isna(v)) else f"{v:.{digits}f}"


# --- the fit to the paper's table (issue 37, docs/map.md; the rule is wlcli/results/fit.py's) ---
FIT_FILES = ("map_fit.md", "map_fit.csv", "map_loo.md", "map_loo.csv")


def paper_fit_ratios(grid) -> dict[str, float]:
    """The paper's ratio to its plain program of every method the grid runs that the paper scores, in
    the tables' row order."""
    from wlcli.results.fit import paper_ratios
    from wlcli.selection.registry import METHODS

    runs = [m for m in ROW_ORDER if m in grid.methods and METHODS[m].paper_score is not None]
    return paper_ratios({m: METHODS[m].paper_score for m in runs})


def fit_scores(cells, runs: dict | None = None) -> dict:
    """{cell: {method: [scores [K] of each run]}} for the fit: a cell's independent runs where `runs`
    ({cell id: read_runs' {method: {k: record}}}) holds the method there, else the map's own record,
    one run (the map's record is run 1 of `wl runs`: the same job, so it is never counted twice)."""
    out = {}
    for cell in cells:
        if not cell.records:
            continue
        own = (runs or {}).get(cell.id, {})
        table = {m: [rec["summary"]["scores"]] for m, rec in cell.records.items()}
        for m, by_k in own.items():
            table[m] = [by_k[k]["summary"]["scores"] for k in sorted(by_k)]
        out[cell.id] = table
    return out


def fit_tidy(grid, cells, runs: dict | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(fits, loo): one row per cell with runs (its shape, ratios [95% CI], distance [95% CI], rank),
    nearest first; one row per fitted method (the leave-one-method-out check)."""
    from wlcli.results.fit import fit_table, leave_one_out

    paper = paper_fit_ratios(grid)
    fits = fit_table(fit_scores(cells, runs), paper)
    shapes = pd.DataFrame(
        [{"cell": c.id, **{k: c.shape[k] for k in ("action_noise", "wall_slide", "internal_walls")}} for c in cells]
    )
    fits = shapes.merge(fits, on="cell", how="right")
    return fits, leave_one_out(fits, paper)


def _ci(v, lo, hi) -> str:
    return "-" if pd.isna(v) else f"{v:.2f} [{lo:.2f}, {hi:.2f}]"


def fit_markdown(grid, fits: pd.DataFrame) -> str:
    """The fit table for reading: every fitted cell, nearest the paper first."""
    paper = paper_fit_ratios(grid)
    fitted = fits[fits.fitted.astype(bool)]
    units = sorted(set(fitted.resampled)) if not fitted.empty else []
    lines = [
        f"# The fit of the map's cells to the paper's table ({grid.path})\n",
        "Each method's score over its cell's `hand-coded` score, against the paper's ratios; the distance "
        f'is the root mean square of the differences over {", ".join(paper)} (docs/map.md, "The fit to the '
        "paper's table\"). Intervals: 95% percentile bootstrap, each method redrawn on its own from its runs "
        "(2 or more) or else from its one run's evaluation repetitions; redrawn here: "
        f"{', '.join(units) or '-'}. Over repetitions, an interval holds the held-out houses' noise, not "
        "the learning's luck. 'within' marks a distance inside the nearest cell's interval.\n",
        to_markdown(pd.DataFrame([{"": "paper", **{m: f"{r:.3f}" for m, r in paper.items()}}], dtype=object)),
    ]
    rows = []
    for r in fitted.to_dict("records"):  # (a method's columns are no identifiers: w-learning_ratio)
        row = {
            "rank": int(r["rank"]),
            "cell": r["cell"],
            "noise": r["action_noise"],
            "slide": "on" if r["wall_slide"] else "off",
            "walls": r["internal_walls"],
            "runs": int(r["runs"]),
            "distance [95% CI]": _ci(r["distance"], r["distance_lo"], r["distance_hi"]),
            "within": "yes" if r["within_best"] else "",
            "hand-coded": f"{r['hand_coded']:.2f}",
        }
        for m in paper:
            row[m] = _ci(r[f"{m}_ratio"], r[f"{m}_lo"], r[f"{m}_hi"])
        rows.append(row)
    lines.append(to_markdown(pd.DataFrame(rows, dtype=object)))
    left = fits[~fits.fitted.astype(bool)]
    if not left.empty:
        lines.append("Not fitted: " + "; ".join(f"{r.cell} ({r.note})" for r in left.itertuples(index=False)) + ".\n")
    return "\n".join(lines)


def loo_markdown(grid, loo: pd.DataFrame) -> str:
    """The leave-one-method-out table for reading."""
    rows = []
    for r in loo.itertuples(index=False):
        if pd.isna(r.explained):
            rows.append({"left out": r.method, "paper": f"{r.paper_ratio:.3f}", "chosen by the others": "-"})
            continue
        rows.append(
            {
                "left out": r.method,
                "paper": f"{r.paper_ratio:.3f}",
                "chosen by the others": r.chosen_cell,
                "their distance": f"{r.chosen_distance:.2f}",
                "predicted [95% CI]": _ci(r.predicted_ratio, r.predicted_lo, r.predicted_hi),
                "predicted - paper": f"{r.difference:+.2f}",
                "paper inside": "yes" if r.inside_chosen else "no",
                "cells explaining": r.cells_explaining,
                "closest cell": f"{r.closest_cell} ({r.closest_ratio:.2f})",
                "flag": "" if r.explained else "no cell explains it",
            }
        )
    return "\n".join(
        [
            f"# Leave one method out ({grid.path})\n",
            "For each method, the cell nearest the paper by the other methods' ratios alone, and the left-out "
            "method's ratio there against the paper's. A cell explains a method where the paper's ratio lies "
            "inside that cell's 95% interval for it; 'cells explaining' counts them over every fitted cell, "
            "and a method none explains is flagged.\n",
            to_markdown(pd.DataFrame(rows, dtype=object)),
        ]
    )


def fit_files(grid, cells, runs: dict | None = None) -> dict[str, str]:
    """map_fit.{md,csv} and map_loo.{md,csv}: {file name: text}."""
    fits, loo = fit_tidy(grid, cells, runs)
    return dict(
        zip(
            FIT_FILES,
            (fit_markdown(grid, fits), fits.to_csv(index=False), loo_markdown(grid, loo), loo.to_csv(index=False)),
        )
    )


def read_cell_runs(grid, out, runs_out) -> dict:
    """{cell id: {method: {k: record}}}: the independent runs `wl runs` made of each landed cell's
    world file (OUT/cells/ID/world.toml) under `runs_out` (map-runs' folder)."""
    from wlcli.experiment.runs import read_runs
    from wlcli.experiment.worldmap import WORLD_FILE, cell_id

    found = {}
    for shape in grid.cells():
        world = Path(out) / "cells" / cell_id(shape) / WORLD_FILE
        if world.is_file():
            runs = read_runs(runs_out, str(world))
            if runs:
                found[cell_id(shape)] = runs
    return found


def write_fit_tables(grid, cells, tables, runs: dict | None = None) -> list:
    """Write `fit_files` into the folder `tables`; returns the paths."""
    from wlcli.results.store import write_text_atomic

    tables = Path(tables)
    tables.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in fit_files(grid, cells, runs).items():
        write_text_atomic(tables / name, text)
        written.append(tables / name)
    return written


def inferred_worlds(grids: dict[str, Path]) -> list[Path]:
    """The world files of the inferred world and its runner-up (`fit.inferred`'s rule) from the fit
    tables of each grid: {the grid's output folder (its cells/CELL/world.toml): its map_fit.csv}. A
    table not yet written counts as no cells."""
    from wlcli.results.fit import inferred

    tables = [pd.read_csv(csv).assign(grid=str(out)) for out, csv in grids.items() if Path(csv).is_file()]
    if not tables:
        return []
    chosen = inferred(pd.concat(tables, ignore_index=True))
    return [Path(g) / "cells" / c / "world.toml" for g, c in zip(chosen.grid, chosen.cell, strict=True)]
