"""Learning and scoring collections of agents, batched: the core of `wl train` and `wl evaluate`.

    learnt = learn(method, strengths[C, 8], world, learning, seed)   # C collections at once
    result = evaluate(method, learnt, world, protocol, seed)         # the paper's §7 protocol

Each method's family (`family_of`, by the registry's `Method.family`) does the work: the fixed
programs and the tabular methods (`wlcli.families.tabular`) or the full-space ones
(`wlcli.families.fullspace.methods`). The shared types, configs and seeding live in `wlcli.learning`
and are re-exported here.
"""

from __future__ import annotations

import numpy as np

from wlcli.agents.collection import AGENT_KEYS, AGENT_NAMES
from wlcli.config import WorldConfig
from wlcli.learning import (
    MAX_ROUNDS,
    SCALES,
    SIZE_KEYS,
    Evaluation,
    Family,
    LearnConfig,
    Learnt,
    Protocol,
    child,
    configs_dict,
    gather,
    parse_weights,
    root,
    strengths_from_mapping,
    threads,
)
from wlcli.results.stats import bootstrap_ci
from wlcli.selection.registry import Method
from wlcli.world.engine import breakdown, default_threads, world_ranges

_root = root


def family_of(method: Method) -> Family:
    """The family that learns and scores `method` (the full-space one imports torch, so only when asked)."""
    from wlcli.families.tabular import FIXED, TABULAR

    if method.family == "full-space":
        from wlcli.families.fullspace.methods import FULL_SPACE

        return FULL_SPACE
    return FIXED if method.family == "fixed" else TABULAR


def learn(
    method: Method,
    strengths: np.ndarray,
    world: WorldConfig,
    learning: LearnConfig,
    seed: int | np.random.SeedSequence | list[np.random.SeedSequence],
    *,
    start_q: np.ndarray | None = None,
) -> Learnt:
    """Learn C collections (strengths [C, 8]) in parallel, collection c in world c of one batch.

    `seed` is one root (collection c takes its child (0, c)) or a list of C SeedSequences, one per
    collection; either way collection c's houses, exploration and starting tables come from its
    own seed alone, so how a population is split into batches changes nothing. With `start_q`
    [C, Q_SIZE] the Q phase is skipped and learning starts from those tables.
    """
    strengths = np.atleast_2d(np.asarray(strengths, dtype=np.float64))
    C = strengths.shape[0]
    if isinstance(seed, list):
        if len(seed) != C:
            raise ValueError(f"{len(seed)} seeds for {C} collections")
        seeds = seed
    else:
        seeds = [child(root(seed), 0, c) for c in range(C)]
    return family_of(method).learn(method, strengths, world, learning, seeds, start_q=start_q)


def evaluate(
    method: Method,
    learnt: Learnt,
    world: WorldConfig,
    protocol: Protocol,
    seed: int | np.random.SeedSequence,
    *,
    trace_steps: int = 0,
    device: str = "cpu",
) -> Evaluation:
    """Score every collection of `learnt` by the protocol: K repetitions x houses worlds each.

    World (c, k, h) plays house h of repetition k for collection c; every collection meets the
    same houses (common random numbers, fairer comparisons in the search). `device` is where
    the full-space methods' nets run.
    """
    return family_of(method).evaluate(method, learnt, world, protocol, seed, trace_steps=trace_steps, device=device)


def memory(method: Method, learnt: Learnt) -> int:
    """The paper's measure: values stored (tabular), or the state-action space covered (full space)."""
    return family_of(method).memory(method, learnt)


def parameters(method: Method, learnt: Learnt) -> int:
    """Floats one collection really stores, counted from its own arrays (tables plus net weights)."""
    return family_of(method).parameters(method, learnt)


def summary(
    method: Method, learnt: Learnt, ev: Evaluation, c: int, seed: int, *, world: WorldConfig | None = None
) -> dict:
    """The JSON object of `wl evaluate --json` for collection c."""
    scores = ev.scores[c]
    low, high = bootstrap_ci(scores, np.random.default_rng(child(_root(seed), 2)))
    steps = int(ev.steps_run[c])
    counts = learnt.counts[c]
    if method.uses_w and counts[2]:
        upd_learn = counts[3] / counts[2]
    elif counts[0]:
        upd_learn = counts[1] / counts[0]
    else:
        upd_learn = 0.0
    out = {
        "method": method.name,
        "score_per_100": float(scores.mean()),
        "ci95": [low, high],
        "scores": [float(s) for s in scores],
        "steps": ev.protocol.steps,
        "houses": ev.protocol.houses,
        "repeats": ev.protocol.repeats,
        "memory": memory(method, learnt),
        "parameters": parameters(method, learnt),
        "updates_learning": float(upd_learn),
        "updates_exploiting": float(ev.updates[c] / steps),
        "win_share": {name: float(ev.wins[c, i] / steps) for i, name in enumerate(AGENT_NAMES)},
        "leader_switch_rate": float(ev.switches[c] / max(1, steps - ev.protocol.houses * ev.protocol.repeats)),
        **breakdown(ev.events[c], steps, (world or WorldConfig()).reward, (world or WorldConfig()).burn_after > 0),
        "weights": {k: float(v) for k, v in zip(AGENT_KEYS, learnt.strengths[c])},
        "paper": {
            "memory": method.paper_memory,
            "updates_learning": method.paper_updates_learning,
            "updates_exploiting": method.paper_updates_exploiting,
            "score": method.paper_score,
        },
    }
    if "replay_updates" in learnt.extra:
        out["replay_updates"] = int(learnt.extra["replay_updates"][c])
    if method.paper_memory_note:
        out["paper"]["memory_note"] = method.paper_memory_note
    if method.name == "negotiated":
        hist = ev.comp_hist[c]
        out["competition_length"] = {str(L): int(hist[L]) for L in range(1, MAX_ROUNDS)}
        out["competition_length_mean"] = float((hist * np.arange(MAX_ROUNDS)).sum() / max(1, hist.sum()))
    return out


__all__ = [
    "AGENT_KEYS",
    "MAX_ROUNDS",
    "SCALES",
    "SIZE_KEYS",
    "Evaluation",
    "LearnConfig",
    "Learnt",
    "Protocol",
    "child",
    "configs_dict",
    "default_threads",
    "evaluate",
    "family_of",
    "gather",
    "learn",
    "memory",
    "parameters",
    "parse_weights",
    "strengths_from_mapping",
    "summary",
    "threads",
    "world_ranges",
]
