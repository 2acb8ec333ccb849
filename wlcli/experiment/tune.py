"""`wl tune`: search a method's own learning settings by one procedure and one budget (docs/tune.md).

The world and the strengths are fixed; only `LearnConfig` fields that the method's learning
reads are searched, within a space declared here per family (`space_for`). Optuna's TPE
sampler proposes; each trial learns one collection from its own seed and is scored on R
repetitions of the *search* houses, which every trial meets (common random numbers). Trial 0
is always the settings one starts from, so the tune never reports a pick worse than them on
the search houses. At the end the chosen trial and the starting settings are each re-learnt
from their own seeds (the same collections the trials scored) and scored on `held_out`
repetitions of houses no trial saw: before -> after in the same world.

Determinism: trial k draws its settings with a sampler seeded by (seed, k) from the history of
trials 0..k-1, and learns from seed (seed, k); an interrupted tune resumed from its study file
therefore gives the same trials as one never interrupted. A trial whose learning blows up
(NaN, inf) is recorded as failed and the tune goes on.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from wlcli.errors import WlError
from wlcli.experiment.tune_space import Choice, Float, Param, distributions, restrict, space_for, with_start  # noqa: F401
from wlcli.settings import TUNE_KEYS, TuneConfig  # noqa: F401

# -- the tuner ----------------------------------------------------------------------------------


def strengths_from(spec: str, method: str, roots: tuple[Path, ...] = ()) -> tuple[np.ndarray, str]:
    """The strengths of a saved result (a folder of `wl evolve` / `wl evaluate --out`, or its result.json).

    A relative path is looked up from the working directory, then under each of `roots` (the
    command passes the repository root beside the shipped recipes). The result must be of `method`.
    """
    import json

    from wlcli.agents.collection import AGENT_KEYS

    path = Path(spec)
    candidates = [path] if path.is_absolute() else [path, *(r / path for r in roots)]
    for candidate in candidates:
        file = candidate / "result.json" if candidate.is_dir() else candidate
        if file.is_file():
            break
    else:
        raise WlError(f"strengths from {spec}: no result.json there (give a folder of `wl evolve --out`)")
    try:
        record = json.loads(file.read_text())
        saved, weights = record["method"], record["summary"]["weights"]
    except (ValueError, KeyError, TypeError):
        raise WlError(f"strengths from {file}: not a wl result record") from None
    if saved != method:
        raise WlError(f"strengths from {file}: a result of {saved}, not of {method}")
    return np.array([float(weights[k]) for k in AGENT_KEYS]), str(file)


@dataclass
class TrialResult:
    number: int
    state: str  # complete | failed
    value: float | None
    params: dict
    scores: list
    wall_s: float
    error: str = ""


Objective = Callable[[int, dict], tuple[float, list]]
"""objective(k, params) -> (value, per-repetition scores); raise WlError or return NaN to fail."""


def _sampler_seed(seed: int, k: int) -> int:
    return int(np.random.SeedSequence(seed, spawn_key=(7, k)).generate_state(1, np.uint32)[0])


def open_study(path: Path | None, fingerprint: dict):
    """The study (in the journal file `path`, or in memory); a file from a different tune is a WlError."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = None
    if path is not None:
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        path.parent.mkdir(parents=True, exist_ok=True)
        storage = JournalStorage(JournalFileBackend(str(path)))
    study = optuna.create_study(storage=storage, study_name="wl-tune", direction="maximize", load_if_exists=True)
    saved = study.user_attrs.get("fingerprint")
    if saved is None:
        study.set_user_attr("fingerprint", fingerprint)
    elif saved != fingerprint:
        from wlcli.results.store import refuse_other_settings

        advice = "give another --out, or the same options as before to resume"
        refuse_other_settings(path, saved, fingerprint, "this tune asks", advice)
        raise WlError(f"{path}: holds a tune with other settings; {advice}")
    return study


def finished(study) -> list[TrialResult]:
    """The trials that ended, in order; a trial left running by an interruption is marked failed and dropped."""
    from optuna.trial import TrialState

    out = []
    for t in study.get_trials(deepcopy=False):
        if t.state == TrialState.RUNNING:
            study.tell(t.number, state=TrialState.FAIL)
            study.set_user_attr(f"interrupted_{t.number}", True)
            continue
        if study.user_attrs.get(f"interrupted_{t.number}"):
            continue
        if t.state not in (TrialState.COMPLETE, TrialState.FAIL):
            continue
        out.append(
            TrialResult(
                number=len(out),
                state="complete" if t.state == TrialState.COMPLETE else "failed",
                value=t.value if t.state == TrialState.COMPLETE else None,
                params=dict(t.params),
                scores=list(t.user_attrs.get("scores", [])),
                wall_s=float(t.user_attrs.get("wall_s", 0.0)),
                error=str(t.user_attrs.get("error", "")),
            )
        )
    return out


def run_trials(
    space: dict[str, Param],
    start: dict[str, Any],
    objective: Objective,
    config: TuneConfig,
    *,
    seed: int,
    study,
    progress: Callable[[TrialResult, int], None] | None = None,
) -> list[TrialResult]:
    """Run the study up to `config.trials` finished trials (trial 0: `start`); returns every trial."""
    import warnings

    import optuna
    from optuna.trial import TrialState

    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    dists = distributions(space)
    done = finished(study)
    for k in range(len(done), config.trials):
        study.sampler = optuna.samplers.TPESampler(
            seed=_sampler_seed(seed, k),
            n_startup_trials=config.startup,
            multivariate=True,
        )
        waiting = study.get_trials(deepcopy=False, states=(TrialState.WAITING,))
        if k == 0 and not waiting:
            study.enqueue_trial({n: start[n] for n in space})
        trial = study.ask(dists)
        params = dict(trial.params)
        t0 = time.perf_counter()
        error = ""
        try:
            value, scores = objective(k, params)
        except WlError as err:
            value, scores, error = math.nan, [], str(err)
        wall = time.perf_counter() - t0
        trial.set_user_attr("wall_s", wall)
        trial.set_user_attr("scores", [float(s) for s in scores])
        if value is None or not math.isfinite(value):
            trial.set_user_attr("error", error or "the score is not a finite number")
            study.tell(trial, state=TrialState.FAIL)
            result = TrialResult(k, "failed", None, params, list(scores), wall, error or "not finite")
        else:
            study.tell(trial, float(value))
            result = TrialResult(k, "complete", float(value), params, [float(s) for s in scores], wall)
        done.append(result)
        if progress is not None:
            progress(result, config.trials)
    return done


def best_trial(trials: list[TrialResult]) -> TrialResult:
    ok = [t for t in trials if t.state == "complete"]
    if not ok:
        raise WlError("every trial failed: nothing to choose (see the trial table's errors)")
    return max(ok, key=lambda t: (t.value, -t.number))


# -- the tune of one method --------------------------------------------------------------------


def tune_method(plan, config: TuneConfig, settings: list[str] | None, study, progress=None) -> dict:
    """Tune `plan`'s method; returns the record (trials, pick, before -> after on held-out houses)."""
    from wlcli.experiment.collection import child, evaluate, learn
    from wlcli.results.stats import bootstrap_ci

    method = plan.method
    base = plan.learn
    from wlcli.learning import SIZE_KEYS

    space0 = restrict(space_for(method), settings, method.name)
    if plan.scale != "paper":  # the scale fixes the amounts of experience (plan.resolve)
        space0 = {n: p for n, p in space0.items() if n not in SIZE_KEYS}
    start = {n: getattr(base, n) for n in space0}
    space = with_start(space0, start)
    root = np.random.SeedSequence(plan.seed)
    search_houses = child(root, 1)
    held_houses = child(root, 4)
    strengths = np.atleast_2d(plan.weights)

    L = config.learnings

    def learnt_for(k: int, params: dict):
        """Trial k's L learnings: seed (2, k), then (2, k, j) for j = 1..L-1."""
        learning = replace(base, **_typed(base, params))
        seeds = [child(root, 2, k)] + [child(root, 2, k, j) for j in range(1, L)]
        return learn(method, np.repeat(strengths, L, axis=0), plan.world, learning, seeds)

    def objective(k: int, params: dict):
        try:
            learnt = learnt_for(k, params)
        except FloatingPointError as err:
            raise WlError(f"learning diverged: {err}") from None
        ev = evaluate(method, learnt, plan.world, replace(plan.protocol, repeats=config.repeats), search_houses)
        scores = ev.scores.mean(axis=0)  # per repetition, the mean over the trial's learnings
        return float(scores.mean()), list(scores)

    trials = run_trials(space, start, objective, config, seed=plan.seed, study=study, progress=progress)
    pick = best_trial(trials)
    held = replace(plan.protocol, repeats=config.held_out)
    rng = np.random.default_rng(child(root, 5))
    out = {}
    for label, trial in (("before", trials[0]), ("after", pick)):
        if trial.state != "complete":
            out[label] = None
            continue
        learnt = learnt_for(trial.number, trial.params)
        scores = evaluate(method, learnt, plan.world, held, held_houses).scores.mean(axis=0)
        low, high = bootstrap_ci(scores, rng)
        out[label] = {
            "trial": trial.number,
            "score_per_100": float(scores.mean()),
            "ci95": [low, high],
            "scores": [float(s) for s in scores],
            "search_score": trial.value,
        }
    chosen = _typed(base, pick.params)
    return {
        "method": method.name,
        "budget": {"trials": config.trials, "repeats": config.repeats, "held_out": config.held_out}
        | ({"learnings": L} if L > 1 else {}),
        "space": {n: p.describe() for n, p in space.items()},
        "strengths": {k: float(v) for k, v in zip("dpcwusmf", strengths[0])},
        "start": start,
        "chosen": chosen,
        "changed": {n: v for n, v in chosen.items() if v != start[n]},
        "pick": pick.number,
        "before": out["before"],
        "after": out["after"],
        "failed": sum(t.state == "failed" for t in trials),
        "trials": [dataclasses.asdict(t) for t in trials],
    }


def _typed(base, params: dict) -> dict:
    """Optuna's values in the LearnConfig's own types (choices of ints come back as ints, floats stay floats)."""
    out = {}
    for name, value in params.items():
        kind = type(getattr(base, name))
        out[name] = kind(value) if kind in (int, float) else value
    return out


def trial_rows(record: dict) -> list[dict]:
    """The trial table, one row per trial: its number, state, search score, settings, time, error."""
    rows = []
    for t in record["trials"]:
        row = {
            "method": record["method"],
            "trial": t["number"],
            "state": t["state"],
            "score_per_100": t["value"],
            "chosen": t["number"] == record["pick"],
        }
        row.update(t["params"])
        row["wall_s"] = round(t["wall_s"], 3)
        row["error"] = t["error"]
        rows.append(row)
    return rows


# -- writing the pick into a recipe ------------------------------------------------------------


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)  # a real exactly as the trial used it


def recipe_with_learn(text: str, learn: dict, comment: str) -> str:
    """The recipe's text with its [learn] table replaced by `learn` (inserted before the next
    table if it had none); every other line stays as it was."""
    lines = text.splitlines()
    block = [
        "[learn]",
        *(f"# {c}" for c in comment.splitlines()),
        *(f"{k} = {_toml_value(v)}" for k, v in learn.items()),
    ]
    headers = [i for i, line in enumerate(lines) if line.startswith("[")]
    start = next((i for i in headers if lines[i].strip() == "[learn]"), None)
    if start is not None:
        end = next((i for i in headers if i > start), len(lines))
        while end > start + 1 and not lines[end - 1].strip():
            end -= 1
        out = lines[:start] + block + lines[end:]
    else:
        at = next((i for i in headers if lines[i].strip() in ("[search]", "[tune]", "[paper]")), len(lines))
        out = lines[:at] + block + [""] + lines[at:]
    return "\n".join(out) + "\n"
