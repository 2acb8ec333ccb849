"""One call per job: score a plan into a run folder, or search a method's strengths into one.

    out = evaluate_to(folder, plan)                        # learn, score, folder/result.json
    out = evolve_to(folder, plan, ga, executor=executor)   # search (or resume it), re-score, result.json

`wl evaluate --out`, `wl evolve`, `wl map` and `wl runs` all go through these, so a record
written by any of them is the same record. A folder holding `result.json` is finished; an
evolve folder holding only `checkpoint.json` is a search to resume.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from wlcli.experiment import evolve as core
from wlcli.experiment.collection import evaluate, learn, summary
from wlcli.experiment.plan import Plan
from wlcli.results.records import RESULT_FILE
from wlcli.results.store import crash_point, provenance, save_result, save_run, write_json_atomic

QUICK_SEARCH = (10, 3)
"""Population and generations of every search at --scale quick, whatever the recipe says."""


def finished(folder: str | Path) -> bool:
    """A job's folder is finished once its result record is written (the last thing a job writes)."""
    return (Path(folder) / RESULT_FILE).is_file()


def score_plan(plan: Plan, learnt=None) -> dict:
    """Learn the plan's collection (unless `learnt` is given) and score it: `wl evaluate --json`'s object."""
    start = time.perf_counter()
    if learnt is None:
        learnt = learn(plan.method, plan.weights, plan.world, plan.learn, plan.seed)
    ev = evaluate(plan.method, learnt, plan.world, plan.protocol, plan.seed, device=plan.learn.device)
    out = summary(plan.method, learnt, ev, 0, plan.seed, world=plan.world)
    out.update(seed=plan.seed, scale=plan.scale, config=plan.to_dict(), wall_s=time.perf_counter() - start)
    return out


def evaluate_to(folder: str | Path, plan: Plan, learnt=None) -> dict:
    """`score_plan`, its record written to folder/result.json (atomically)."""
    out = score_plan(plan, learnt)
    save_result(folder, "evaluate", out, plan.to_dict())
    return out


def search_config(plan: Plan, **overrides) -> core.GAConfig:
    """The search's settings: the recipe's [search], quick's fixed sizes at --scale quick, then `overrides`
    (None values ignored)."""
    search = dict(plan.recipe.search) if plan.recipe else {}
    if plan.scale == "quick":  # quick searches are always tiny, whatever the recipe's paper-scale sizes
        search.update(population=QUICK_SEARCH[0], generations=QUICK_SEARCH[1])
    search.update({k: v for k, v in overrides.items() if v is not None})
    return core.GAConfig(**search)


def start_search(folder: str | Path, plan: Plan, ga: core.GAConfig, resume: bool = False) -> core.State:
    """Generation 0 of a new search in an empty `folder`: config.json, then its checkpoint (`core.begin`);
    with `resume`, the search already there if it was made by the same settings."""
    state = core.initial_state(
        plan.method.name,
        plan.seed,
        ga,
        world=plan.world,
        learning=plan.learn,
        protocol=plan.protocol,
        world_name=plan.world_name,
    )
    config = {**plan.to_dict(), "ga": state.ga, "provenance": provenance()}
    return core.begin(Path(folder), state, config, resume)


def finish_search(folder: str | Path, state: core.State, rescore: int | None = None) -> dict:
    """After the last generation: re-score the pick on held-out houses and write best/, search.json and
    result.json (last). Returns search.json's object."""
    folder = Path(folder)
    best = core.best_of(state)
    repeats = rescore or (state.ga["final_repeats"] if state.final is not None else state.protocol["repeats"])
    learnt, held_out = core.rescore(state, repeats)
    best_dir = folder / "best"
    if best_dir.exists():
        shutil.rmtree(best_dir)
    save_run(
        best_dir,
        learnt,
        {
            "method": state.method,
            "weights": [g / 100 for g in best["genes"]],
            "seed": state.seed,
            "world_name": state.world_name,
            "world": state.world,
            "learn": state.learn,
            "evaluate": state.protocol,
            "found": best,
        },
    )
    result = {
        "method": state.method,
        "best": best,
        "held_out": held_out,
        "seconds_per_generation": state.seconds,
        "wall_s": sum(state.seconds),
        **core.search_cost(state),
    }
    write_json_atomic(folder / "search.json", result)
    crash_point("evolve.search")
    config = {
        "ga": state.ga,
        "world_name": state.world_name,
        "world": state.world,
        "learn": state.learn,
        "evaluate": state.protocol,
        "seed": state.seed,
        "found": best,
        "tune": search_tune(folder),
    }
    save_result(
        folder, "evolve", held_out, config, search_best=best["fitness"], search_best_ci=best.get("estimate_ci95")
    )
    return result


def evolve_to(
    folder: str | Path,
    plan: Plan | None,
    ga: core.GAConfig | None,
    *,
    executor: core.Executor | None = None,
    on_generation: Callable[[core.State, np.ndarray, float], None] | None = None,
    rescore: int | None = None,
) -> dict:
    """Search into `folder`: a new search from `plan` and `ga`, or (plan None) the one there, resumed.

    A folder that already holds the search (its config.json, its checkpoint) is resumed if it was made
    by `plan` and `ga` (else a WlError naming the setting), so a job cut short anywhere continues where
    it stopped and gives the result an uninterrupted one gives.
    """
    folder = Path(folder)
    state = core.load_state(folder) if plan is None or ga is None else start_search(folder, plan, ga, resume=True)
    own = executor is None
    executor = executor or core.Executor()
    try:
        state = core.run(folder, state, executor, on_generation)
    finally:
        if own:
            executor.close()
    return finish_search(folder, state, rescore)


def search_tune(folder: Path) -> dict:
    """The tuning budget behind a search's learning settings, from the config it started with."""
    try:
        return dict(json.loads((Path(folder) / "config.json").read_text()).get("tune") or {})
    except (OSError, ValueError):
        return {}
