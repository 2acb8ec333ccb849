"""Tables across independent runs (`wl runs --steps tables`, issue 23, docs/claims.md).

    runs = read_runs("results/independent", "default")     # method -> {run k: record}
    table = across_runs_tidy({"default": runs})            # per world x method: mean/IQM/median [CI]
    pairs, claims = claims_tidy({"default": runs})         # every claim: P(X > Y) [CI], verdict

A run's score is its held-out mean over the evaluation houses (`score_per_100`); the runs of a
method are its independent learnings. Intervals are stratified-bootstrap percentile intervals over
runs (the strata are worlds, so within one world it is the plain bootstrap over runs); the
probability of improvement P(X > Y) is the chance that a run of X scores above a run of Y (ties
half), its interval from resampling X's and Y's runs independently. A claim holds where P's 95%
interval lies above 1/2, is reversed where below, and is undecided otherwise.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pandas as pd

from wlcli.results import stats as S
from wlcli.results.compare import PAPER_ORDERINGS, ROW_ORDER, to_markdown

ALL_WORLDS = "all"
"""The row of a claim judged over every world at once (worlds as strata, P averaged over them)."""
W_METHODS = ("w-learning", "w-learning-full", "wq", "negotiated")
"""The paper's W-methods (W=Q counted among them, as in its table)."""
PAPER_LEARNERS = ("hierarchical", "wq", "w-learning", "w-learning-full", "negotiated")
"""The learners of the paper's table other than monolithic Q."""
NEGOTIATED_RIVALS = ("wq", "w-learning", "w-learning-full", "hierarchical", "q", "hand-coded")
"""Every other method of the paper's table."""


def _claims() -> list[tuple[str, list[tuple[str, str, str]]]]:
    """[(claim, [(x, relation, y), ...])]: a pair ordering is one comparison, a general claim several,
    all of which must hold."""
    out = [(f"{a} {r} {b}", [(a, r, b)]) for a, r, b in PAPER_ORDERINGS]
    out.append(("every W-method > hand-coded", [(m, ">", "hand-coded") for m in W_METHODS]))
    out.append(("monolithic q is the worst learner", [(m, ">", "q") for m in PAPER_LEARNERS]))
    out.append(("negotiated is best", [("negotiated", ">", m) for m in NEGOTIATED_RIVALS]))
    return out


CLAIMS = _claims()
VERDICTS = ("holds", "reversed", "undecided", "differs", "not separated", "too few runs", "not run")
MIN_RUNS = 5
"""Runs per method below which no comparison is decided. The bootstrap interval of P collapses to
[1, 1] whenever every run of X lies above every run of Y, however few runs there are; the exact
two-sided Mann-Whitney test makes that complete separation significant at 5% only from 4 runs
a side (p = 2/70 = 0.029; 3 a side gives p = 2/20 = 0.10), and 5 keeps a margin."""


def run_scores(runs: dict[int, dict]) -> np.ndarray:
    """A method's held-out score in each run, in run order."""
    return np.array([runs[k]["summary"]["score_per_100"] for k in sorted(runs)], dtype=np.float64)


def _rng(seed: int, *key: str) -> np.random.Generator:
    """The bootstrap's generator for one row, keyed by the row (world, method or comparison), so that
    a row's draws do not move when other rows are added."""
    words = [zlib.crc32(k.encode()) for k in key]
    return np.random.default_rng(np.random.SeedSequence([seed, *words]))


def across_runs_tidy(by_world: dict[str, dict], seed: int = 0, resamples: int = 20_000) -> pd.DataFrame:
    """One row per world x method: runs, mean / IQM / median with 95% intervals, the spread across
    runs, the best run (the paper's "best solution found") and run 1 (the single-run table)."""
    from wlcli.selection.registry import METHODS

    keys = [(w, m) for w in sorted(by_world) for m in ROW_ORDER if m in by_world[w]]
    rows = []
    for world, name in keys:
        rng = _rng(seed, world, name)
        runs = by_world[world][name]
        x = run_scores(runs)
        row = {"world": world, "method": name, "runs": int(x.size)}
        for agg in ("mean", "iqm", "median"):
            point, lo, hi = S.interval_estimate(x, agg, rng, resamples=resamples)
            row.update({agg: point, f"{agg}_lo": lo, f"{agg}_hi": hi})
        best = max(runs, key=lambda k: runs[k]["summary"]["score_per_100"])
        row.update(
            sd_across_runs=float(x.std(ddof=1)) if x.size > 1 else None,
            sd_across_houses=float(np.mean([np.std(r["summary"]["scores"], ddof=1) for r in runs.values()])),
            best_run=int(best),
            best_run_score=float(runs[best]["summary"]["score_per_100"]),
            run1_score=float(runs[1]["summary"]["score_per_100"]) if 1 in runs else None,
            paper_score=METHODS[name].paper_score,
        )
        rows.append(row)
    return pd.DataFrame(rows)


def _scores_by_world(by_world: dict[str, dict], method: str, worlds: list[str]) -> list[np.ndarray]:
    return [run_scores(by_world[w][method]) for w in worlds]


def _ran_both(by_world: dict[str, dict], x: str, y: str, worlds: list[str], least: int = 1) -> list[str]:
    """The worlds among `worlds` where both methods have at least `least` runs."""
    return [w for w in worlds if len(by_world[w].get(x, {})) >= least and len(by_world[w].get(y, {})) >= least]


PAIR_COLUMNS = (
    "world", "claim", "comparison", "x", "y", "relation", "worlds", "runs_x", "runs_y", "mean_x", "mean_y",
    "p_improve", "p_lo", "p_hi", "verdict", "runs_to_decide",
)  # fmt: skip


def _general_verdict(verdicts: list[str]) -> str:
    """A claim of several comparisons: reversed if one is reversed (whatever the others), else not run
    or too few runs if one is, holds if all hold, else undecided."""
    if len(verdicts) == 1:
        return verdicts[0]
    for v in ("reversed", "not run", "too few runs"):
        if v in verdicts:
            return v
    return "holds" if all(v == "holds" for v in verdicts) else "undecided"


def claims_tidy(by_world: dict[str, dict], seed: int = 0, resamples: int = 20_000) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(pairs, claims). pairs: one row per world x claim x comparison, with P(X > Y), its interval,
    its verdict and the runs that would decide it. claims: one row per world x claim, with the
    verdict of all its comparisons together and its weakest comparison. World "all" judges each
    comparison over every world where both methods have at least MIN_RUNS runs (worlds as strata;
    `worlds` counts them); where both ran in some world but in none so often, *too few runs*."""
    worlds = sorted(by_world)
    scopes = [(w, [w]) for w in worlds]
    if len(worlds) > 1:
        scopes.append((ALL_WORLDS, worlds))
    pairs = []
    for scope, ws in scopes:
        for claim, comparisons in CLAIMS:
            for x, rel, y in comparisons:
                comparison = f"{x} {rel} {y}"
                row = {"world": scope, "claim": claim, "comparison": comparison, "x": x, "y": y, "relation": rel}
                used = _ran_both(by_world, x, y, ws, MIN_RUNS if scope == ALL_WORLDS else 1)
                if not used:  # over every world, one where both ran but fewer than MIN_RUNS times is too few
                    few = scope == ALL_WORLDS and _ran_both(by_world, x, y, ws, 1)
                    pairs.append({**row, "worlds": 0, "verdict": "too few runs" if few else "not run",
                                  "runs_to_decide": MIN_RUNS if few else None})  # fmt: skip
                    continue
                sx, sy = _scores_by_world(by_world, x, used), _scores_by_world(by_world, y, used)
                rng = _rng(seed + 1, scope, comparison)
                p, lo, hi = S.probability_of_improvement(sx, sy, rng, resamples=resamples)
                runs = min(min(a.size for a in sx), min(b.size for b in sy))
                verdict = S.improvement_verdict(lo, hi)
                if runs < MIN_RUNS:
                    verdict = "too few runs"
                elif rel == "~":
                    verdict = "not separated" if verdict == "undecided" else "differs"
                need = None
                if verdict in ("undecided", "not separated"):
                    need = S.runs_to_decide(p, lo, hi, runs)
                elif verdict == "too few runs":
                    need = max(MIN_RUNS, S.runs_to_decide(p, lo, hi, runs))
                pairs.append(
                    {
                        **row,
                        "worlds": len(used),
                        "runs_x": int(sum(a.size for a in sx)),
                        "runs_y": int(sum(b.size for b in sy)),
                        "mean_x": float(np.mean(np.concatenate(sx))),
                        "mean_y": float(np.mean(np.concatenate(sy))),
                        "p_improve": p,
                        "p_lo": lo,
                        "p_hi": hi,
                        "verdict": verdict,
                        "runs_to_decide": None if need is None or math.isinf(need) else int(need),
                    }
                )
    pairs_df = pd.DataFrame(pairs, columns=list(PAIR_COLUMNS))
    for col in ("worlds", "runs_x", "runs_y", "runs_to_decide"):  # counts stay integers where some rows have none
        pairs_df[col] = pairs_df[col].astype("Int64")
    claims = []
    for (scope, claim), group in pairs_df.groupby(["world", "claim"], sort=False):
        verdict = _general_verdict(list(group["verdict"]))
        ran = group[group["verdict"] != "not run"]
        measured = ran[ran["p_improve"].notna()]
        weakest = measured.loc[measured["p_improve"].idxmin()] if len(measured) else None
        need = ran[ran["verdict"].isin(["undecided", "not separated", "too few runs"])]["runs_to_decide"]
        claims.append(
            {
                "world": scope,
                "claim": claim,
                "comparisons": len(group),
                "holding": int((group["verdict"] == "holds").sum()),
                "reversed": int((group["verdict"] == "reversed").sum()),
                "weakest": None if weakest is None else weakest["comparison"],
                "p_improve": None if weakest is None else float(weakest["p_improve"]),
                "p_lo": None if weakest is None else float(weakest["p_lo"]),
                "p_hi": None if weakest is None else float(weakest["p_hi"]),
                "verdict": verdict,
                # every open comparison must close; one that never would (P at 1/2) leaves it empty
                "runs_to_decide": (
                    int(need.max())
                    if verdict in ("undecided", "not separated", "too few runs") and len(need) and not need.isna().any()
                    else None
                ),
            }
        )
    claims_df = pd.DataFrame(claims)
    claims_df["runs_to_decide"] = claims_df["runs_to_decide"].astype("Int64")
    return pairs_df, claims_df


def _ci(point, lo, hi, digits: int = 2) -> str:
    return f"{point:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def runs_markdown(table: pd.DataFrame, pairs: pd.DataFrame, claims: pd.DataFrame, made_by: str) -> tuple[str, str]:
    """(across_runs.md, claims.md) for reading; `made_by`: the command that made them, as they say."""
    from wlcli.selection.registry import METHODS

    lines = [
        "# Across independent runs\n",
        "Each run is a whole pipeline at its own seed (learning, search and held-out houses); a run's score",
        "is its held-out mean over 20 repetitions. Intervals: stratified bootstrap over runs, 95%",
        "(docs/claims.md). *best run*: the highest run, which is what the paper reported; *run 1*: the",
        f"single-run table (`results/tables/house_robot.md`). Made by {made_by}.\n",
    ]
    for world, group in table.groupby("world", sort=False):
        lines.append(f"## {world}\n")
        rows = []
        for r in group.itertuples(index=False):
            rows.append(
                {
                    "method": METHODS[r.method].title,
                    "runs": r.runs,
                    "mean [95% CI]": _ci(r.mean, r.mean_lo, r.mean_hi),
                    "IQM [95% CI]": _ci(r.iqm, r.iqm_lo, r.iqm_hi),
                    "median [95% CI]": _ci(r.median, r.median_lo, r.median_hi),
                    "sd across runs": "-" if pd.isna(r.sd_across_runs) else f"{r.sd_across_runs:.2f}",
                    "best run": f"{r.best_run_score:.2f} (run {r.best_run})",
                    "run 1": "-" if pd.isna(r.run1_score) else f"{r.run1_score:.2f}",
                    "paper": "-" if r.paper_score is None or pd.isna(r.paper_score) else f"{r.paper_score:.3f}",
                }
            )
        lines.append(to_markdown(pd.DataFrame(rows)))
    runs_md = "\n".join(lines)

    lines = [
        "# The paper's claims across independent runs\n",
        "P(X > Y): the probability that a run of X scores above a run of Y (ties half), with a 95%",
        "bootstrap interval over runs. A claim *holds* where the interval lies above 1/2, is *reversed*",
        "below it, and is *undecided* otherwise (for X ~ Y: *differs* where separated, else *not",
        f"separated*); with fewer than {MIN_RUNS} runs a side nothing is decided (*too few runs*). A general",
        "claim holds when all its comparisons hold, is reversed when one is,",
        "and shows its weakest comparison. *runs to decide*: runs per method that would clear 1/2 were",
        "P and its spread what they are now (empty where decided, or where P is 1/2 exactly).",
        f"World *{ALL_WORLDS}*: every world at once, worlds as strata. Made by {made_by}.\n",
    ]
    for world, group in claims.groupby("world", sort=False):
        lines.append(f"## {world}\n")
        rows = []
        for r in group.itertuples(index=False):
            p = "-" if r.p_improve is None or pd.isna(r.p_improve) else _ci(r.p_improve, r.p_lo, r.p_hi)
            rows.append(
                {
                    "claim": r.claim,
                    "verdict": r.verdict,
                    "P(X > Y) [95% CI]": p + ("" if r.comparisons == 1 or p == "-" else f" ({r.weakest})"),
                    "comparisons holding": f"{r.holding} of {r.comparisons}",
                    "runs to decide": "-"
                    if r.runs_to_decide is None or pd.isna(r.runs_to_decide)
                    else int(r.runs_to_decide),
                }
            )
        lines.append(to_markdown(pd.DataFrame(rows)))
    general = pairs[pairs["claim"].isin([c for c, cs in CLAIMS if len(cs) > 1])]
    if len(general):
        lines.append("## The general claims' comparisons\n")
        rows = []
        for r in general.itertuples(index=False):
            ran = r.verdict != "not run"
            rows.append(
                {
                    "world": r.world,
                    "claim": r.claim,
                    "comparison": r.comparison,
                    "P(X > Y) [95% CI]": _ci(r.p_improve, r.p_lo, r.p_hi) if ran else "-",
                    "verdict": r.verdict,
                    "runs to decide": "-" if not ran or pd.isna(r.runs_to_decide) else int(r.runs_to_decide),
                }
            )
        lines.append(to_markdown(pd.DataFrame(rows)))
    return runs_md, "\n".join(lines)
