"""The tabular family: collections that learn the agents' Q (and W) tables over subspaces, and the
fixed programs, which learn nothing and are scored by the same compiled loop.

    learnt = TABULAR.learn(method, strengths[C, 8], world, learning, seeds)  # C collections at once
    result = TABULAR.evaluate(method, learnt, world, protocol, seed)         # the paper's §7 protocol
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from wlcli.agents.collection import HIERARCHICAL_AGENTS, N_AGENTS, N_STATES, W_SIZE, init_tables
from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.families import loops
from wlcli.learning import (
    MAX_ROUNDS,
    Evaluation,
    LearnConfig,
    Learnt,
    Protocol,
    child,
    gather,
    root,
    run_kernel,
    threads,
)
from wlcli.results.stats import split_steps
from wlcli.selection.memory import stored_values
from wlcli.selection.registry import Method
from wlcli.world.engine import N_ACTIONS, N_EVENTS, STATE_NVEC, HouseBatch


def learn(
    method: Method,
    strengths: np.ndarray,
    world: WorldConfig,
    learning: LearnConfig,
    seeds: list[np.random.SeedSequence],
    *,
    start_q: np.ndarray | None = None,
) -> Learnt:
    """Learn C collections (strengths [C, 8]) in parallel, collection c in world c of one batch, from seeds[c].

    With `start_q` [C, Q_SIZE] the Q phase is skipped and learning starts from those tables.
    """
    C = strengths.shape[0]
    q, w = init_tables(strengths, [np.random.default_rng(child(s, 2)) for s in seeds], learning.q_init, learning.w_init)
    if start_q is not None:  # tables already learnt (the shared Q phase of the search): W phase only
        q = np.array(start_q, dtype=np.float64, copy=True, order="C")  # one layout: one compiled signature
        learning = replace(learning, q_steps=0)
    counts = np.zeros((C, 4), np.int64)
    if not method.uses_q:
        return Learnt(method.name, strengths, q[:, :0], w[:, :0], counts)
    batch = HouseBatch(world, seeds=[child(s, 0) for s in seeds], threads=threads(C))
    rng = np.array([child(s, 1).generate_state(1, np.uint64)[0] for s in seeds], dtype=np.uint64)
    xs = np.zeros((C, N_AGENTS), np.int64)
    ys = np.zeros((C, N_AGENTS), np.int64)
    signals = np.zeros((C, N_AGENTS), np.float64)
    args = (
        method.id,
        loops.Phases(learning.q_steps, learning.w_steps, learning.house_steps),
        batch.worlds,
        None,  # the house robot's agents (loops.HOUSE, compiled as constants)
        loops.Tables(q, w, strengths),
        loops.Rates(learning.alpha, learning.beta, learning.gamma),
        loops.Scratch(rng, xs, ys, signals),
        counts,
    )
    run_kernel(loops.learn_range, batch, args)
    _check_finite(method, q, w, learning)
    if not method.uses_w:
        w = w[:, :0]
    return Learnt(method.name, strengths, q, w, counts)


def evaluate(
    method: Method,
    learnt: Learnt,
    world: WorldConfig,
    protocol: Protocol,
    seed: int | np.random.SeedSequence,
    *,
    trace_steps: int = 0,
) -> Evaluation:
    """Score every collection of `learnt` by the protocol: K repetitions x houses worlds each.

    World (c, k, h) plays house h of repetition k for collection c; every collection meets the
    same houses (common random numbers, fairer comparisons in the search).
    """
    C = learnt.q.shape[0]
    K_, H = protocol.repeats, protocol.houses
    seq = root(seed)
    house_seeds = [child(seq, 1, j) for j in range(K_ * H)]
    seeds = [house_seeds[j] for _c in range(C) for j in range(K_ * H)]
    batch = HouseBatch(world, seeds=seeds, threads=threads(len(seeds)))
    B = batch.batch
    cid = np.repeat(np.arange(C, dtype=np.int64), K_ * H)
    steps = np.tile(split_steps(protocol.steps, H), C * K_)
    q = np.ascontiguousarray(learnt.q) if learnt.q.shape[1] else np.zeros((C, 1))  # C order, as learn writes it
    w = learnt.w if learnt.w.shape[1] else np.zeros((C, W_SIZE))
    # The methods' own draws (negotiated's first leader, ...) are common to all collections too.
    rng = np.tile([child(h, 0).generate_state(1, np.uint64)[0] for h in house_seeds], C).astype(np.uint64)
    xs = np.zeros((B, N_AGENTS), np.int64)
    totals = np.zeros(B)
    wins = np.zeros((B, N_AGENTS), np.int64)
    switches = np.zeros(B, np.int64)
    comp = np.zeros((B, MAX_ROUNDS), np.int64)
    updates = np.zeros(B, np.int64)
    n_trace = min(trace_steps, int(steps.min()))
    tw = np.zeros((B, n_trace), np.int64)
    ta = np.zeros((B, n_trace), np.int64)
    event_totals = np.zeros((B, N_EVENTS), np.int64)
    scores = loops.Scores(totals, wins, switches, comp, updates, tw, ta, event_totals)
    args = (method.id, steps, batch.worlds, None, q, w, cid, rng, xs, scores)  # None: the house's agents
    run_kernel(loops.exploit_range, batch, args)
    return gather(method, protocol, C, steps, scores)


def _check_finite(method: Method, q: np.ndarray, w: np.ndarray, learning: LearnConfig) -> None:
    if not (np.isfinite(q).all() and np.isfinite(w).all()):
        raise WlError(
            f"{method.name}: a Q or W value became NaN or infinite while learning "
            f"(alpha={learning.alpha}, beta={learning.beta}); lower the rates"
        )


def house_memory(method: Method) -> int:
    """The values `method` stores on the house robot: `selection.memory.stored_values` over its eight
    agents, its 1,200,000 full states and hierarchical's switch over five of them (the families' `memory`)."""
    return stored_values(method.name, states=N_STATES, n_actions=N_ACTIONS, full_states=int(np.prod(STATE_NVEC)),
                         switch=HIERARCHICAL_AGENTS)  # fmt: skip


class Tabular:
    """Subspace tables (the paper's §4-§6 methods) and, learning nothing, the fixed programs."""

    name = "tabular"

    def learn(self, method, strengths, world, learning, seeds, *, start_q=None) -> Learnt:
        return learn(method, strengths, world, learning, seeds, start_q=start_q)

    def evaluate(self, method, learnt, world, protocol, seed, *, trace_steps=0, device="cpu") -> Evaluation:
        return evaluate(method, learnt, world, protocol, seed, trace_steps=trace_steps)

    def memory(self, method, learnt) -> int:
        return house_memory(method)

    def parameters(self, method, learnt) -> int:
        return int(learnt.q.shape[1] if method.uses_q else 0) + int(learnt.w.shape[1] if method.uses_w else 0)


class Fixed(Tabular):
    """The fixed programs (hand-coded, hand-coded-plus, random): nothing to learn, nothing stored."""

    name = "fixed"


TABULAR = Tabular()
FIXED = Fixed()
