"""The full-space methods: `q`, `hierarchical`, `w-learning-full` (the paper's §3, §4, §7) and
`q-table` (beyond the paper). They learn over the 1.2-million-state space, so their values
live in nets (`nets.NetStack`: float32, run by compiled loops on the CPU and by torch on other
devices) or in one 10.8-million-entry table.

    learnt = learn_full(method, strengths[C, 8], world, learning, seeds)  # C collections
    ev = evaluate_full(method, learnt, world, protocol, seed)            # the paper's protocol

`FULL_SPACE` is this family behind the interface of `wlcli.learning.Family`; the experiment
layer calls it through `wlcli.experiment.collection.learn` / `evaluate`, so `wl train`,
`wl evaluate` and `wl evolve` take these methods like the tabular ones. Seeds: collection c's
houses come from child(seed_c, 0, ...), its exploration from child(seed_c, 4), its starting
weights from child(seed_c, 3); the agents' tables (hierarchical, w-learning-full) from the
tabular Q phase, seeded as the tabular methods are.

Learning, per method (choices the paper leaves open are LearnConfig fields, docs/neural.md):
- q: `trials` trials; in each, `trial_steps` interactions in a new house with an
  epsilon-greedy policy on the 9 action nets, remembered, then `sweeps` backward replays.
- hierarchical: the 5 agents A_d, A_p, A_s, A_m, A_f learn their tables with rewards 1/0 in
  the tabular Q phase; then the switch (5 nets, Q(x, i)) learns from the global reward in
  trials as `q` does, while the agents keep learning their tables from what happens.
- w-learning-full: the 8 agents learn their tables (strengths r) in the Q phase; then
  `wfull_steps` steps with uniform random winners, remembered (agents keep learning), then
  `wfull_sweeps` backward replays: every loser's W_i(x) moves toward
  Q_i(x, a_i) - (r_i s_i + gamma max_b Q_i(y, b)), with the tables as they ended.
- q-table: one table Q(x, a) over the full space, `table_steps` steps of uniform random actions
  (off-policy one-step Q-learning on the global reward).
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import replace

import numpy as np
import torch

from wlcli.agents.collection import HIERARCHICAL_AGENTS, N_AGENTS, N_STATES, Q_SIZE
from wlcli.errors import WlError
from wlcli.families.fullspace import kernels as FK
from wlcli.families.fullspace.nets import NetStack, hot_indices
from wlcli.families.loops import Scores
from wlcli.families.tabular import house_memory
from wlcli.learning import MAX_ROUNDS, Learnt, child, gather, root
from wlcli.learning import threads as n_threads
from wlcli.selection.registry import HIERARCHICAL, Q_NET, Q_TABLE, W_FULL, Method
from wlcli.timing import stage
from wlcli.world.engine import N_ACTIONS, STATE_NVEC, HouseBatch, compiled_entry, run_split, world_ranges

FULL_STATES = int(np.prod(STATE_NVEC))  # 1,200,000
HIER = np.array(HIERARCHICAL_AGENTS, dtype=np.int64)
NET_PREFIX = "net_"


def agent_table_values(method: Method) -> int:
    """Values of the agents' Q tables a full-space method reads: 5 agents' (990) or all 8 (1440)."""
    if method.id == HIERARCHICAL:
        return int((N_STATES[HIER] * N_ACTIONS).sum())
    return Q_SIZE if method.uses_q else 0


def n_nets(method: Method) -> int:
    return {Q_NET: N_ACTIONS, HIERARCHICAL: len(HIER), W_FULL: N_AGENTS}[method.id]


def learn_full(
    method: Method,
    strengths: np.ndarray,
    world,
    learning,
    seeds: list,
    *,
    start_q=None,
    checkpoint=None,
    start_nets=None,
):
    """Learn C collections of a full-space method; returns a collection.Learnt with `extra` arrays.

    `start_nets` (a NetStack of the method's shape) replaces the nets' random start: learning goes
    on from them (the switch probe of issue 21 starts hierarchical's switch from an imitation).

    `checkpoint(k, learnt, interactions, updates)`, if given, is called after every trial k of `q`
    and `hierarchical` and after every replay sweep k of `w-learning-full`, with the collections as
    they stand then (a copy), the nets' world steps of experience so far and their replayed updates.
    """
    with stage("learning: full space (acting, targets)"):
        return _learn_full(
            method, strengths, world, learning, seeds, start_q=start_q, checkpoint=checkpoint, start_nets=start_nets
        )


def _learn_full(
    method: Method,
    strengths: np.ndarray,
    world,
    learning,
    seeds: list,
    *,
    start_q=None,
    checkpoint=None,
    start_nets=None,
):
    from wlcli.families import tabular

    C = strengths.shape[0]
    counts = np.zeros((C, 4), np.int64)
    extra: dict[str, np.ndarray] = {}
    if method.id == Q_TABLE:
        extra["table"] = _learn_table(world, learning, seeds)
        counts[:, 0] = counts[:, 1] = learning.table_steps
        return Learnt(method.name, strengths, np.zeros((C, 0)), np.zeros((C, 0)), counts, extra)
    q = np.zeros((C, 0))
    if method.uses_q:  # the agents' tables: the tabular Q phase
        from wlcli.selection.registry import get_method

        r = np.ones_like(strengths) if method.id == HIERARCHICAL else strengths
        r = np.atleast_2d(np.asarray(r, dtype=np.float64))
        tab = tabular.learn(get_method("wq"), r, world, replace(learning, w_steps=0), seeds, start_q=start_q)
        q = tab.q
    if start_nets is not None:
        if (start_nets.collections, start_nets.nets, start_nets.hidden) != (C, n_nets(method), learning.hidden):
            raise WlError(f"{method.name}: start_nets' shape does not match {C} collections of {n_nets(method)} nets")
        nets = start_nets
    else:
        nets = NetStack.create(
            C,
            n_nets(method),
            learning.hidden,
            init=learning.net_init,
            rngs=[np.random.default_rng(child(s, 3)) for s in seeds],
            activation=learning.activation,
            device=learning.device,
        )
    rngs = [np.random.default_rng(child(s, 4)) for s in seeds]  # 0-2 are the tabular phase's
    threads = n_threads(C)
    used = np.ones_like(strengths) if method.id in (Q_NET, HIERARCHICAL) else strengths  # rewards 1/0, or none

    def learnt(replayed, copy: bool) -> Learnt:
        arrays = {**extra, **nets.arrays(NET_PREFIX), "activation": np.array(learning.activation)}
        arrays["replay_updates"] = replayed
        if copy:
            arrays = {k: np.array(v, copy=True) for k, v in arrays.items()}
            return Learnt(method.name, used.copy(), q.copy(), np.zeros((C, 0)), counts.copy(), arrays)
        return Learnt(method.name, used, q, np.zeros((C, 0)), counts, arrays)

    report = None
    if checkpoint is not None:

        def report(k, interactions, replayed):
            checkpoint(k, learnt(replayed, True), interactions, int(replayed.sum() // C))

    if method.id in (Q_NET, HIERARCHICAL):
        replayed = _learn_trials(
            method, nets, q, world, learning, seeds=seeds, rngs=rngs, counts=counts, threads=threads, report=report
        )
    else:
        replayed = _learn_w_full(
            method,
            nets,
            q,
            world,
            learning,
            strengths=strengths,
            seeds=seeds,
            rngs=rngs,
            counts=counts,
            threads=threads,
            report=report,
        )
    return learnt(replayed, False)


def _batch(world, seeds, tag: int, C: int) -> HouseBatch:
    return HouseBatch(world, seeds=[child(s, 0, tag) for s in seeds], threads=1 if C < 512 else None)


def _check(method: Method, status: np.ndarray, T: int, lr: float, where: str) -> None:
    bad = np.flatnonzero(status >= 0)
    if len(bad):
        s = int(status[bad[0]])
        raise WlError(
            f"{method.name}: a value would become NaN or infinite at update {s % T + 1} of replay sweep "
            f"{s // T + 1} ({where}, collection {bad[0]}) with learning rate net_lr={lr}; lower it"
        )


def _learn_trials(method, nets, q, world, learning, *, seeds, rngs, counts, threads, report=None) -> np.ndarray:
    """`q` and the `hierarchical` switch: trials of acting, remembering, replaying backward."""
    C, T, M = nets.collections, learning.trial_steps, nets.nets
    hierarchical = method.id == HIERARCHICAL
    X = np.zeros((C, T, 8), np.int64)
    Y = np.zeros((C, T, 8), np.int64)
    A = np.zeros((C, T), np.int64)
    R = np.zeros((C, T), np.float32)
    writes = np.zeros(C, np.int64)
    kind = FK.HIERARCHICAL if hierarchical else FK.Q_NET
    scratch = (*nets.scratch(C), np.zeros((C, N_AGENTS), np.int64), np.zeros((C, N_AGENTS), np.int64))
    qq = q if q.shape[1] else np.zeros((C, 1))
    memory = None
    for trial in range(learning.trials):
        batch = _batch(world, seeds, trial, C)
        explore = np.stack([g.random(T) < learning.epsilon for g in rngs])
        randoms = np.stack([g.integers(0, M, T) for g in rngs])
        if nets.on_cpu:
            with nets.kernel_arrays() as arrays:
                args = (kind, T, batch.worlds, *arrays, M, nets.relu, explore, randoms, qq, HIER)
                args += (learning.alpha, learning.gamma, scratch, (X, A, R, Y))
                entry = compiled_entry(FK.trial_range, (0, C, *args))
                run_split(entry, batch.ranges, args)
        else:
            _act_in_torch(
                hierarchical, nets, qq, batch, learning, explore=explore, randoms=randoms, memory=(X, A, R, Y)
            )
        counts[:, 0] += T
        counts[:, 1] += T * (2 if hierarchical else 1)  # the switch's Q(x, i) (+ the agent's own Q)
        memory = remember(memory, (X, A, R, Y), learning.memory_trials)
        with stage("replay"):
            w, status = nets.replay_q(
                *memory,
                sweeps=learning.sweeps,
                lr=learning.net_lr,
                gamma=learning.gamma,
                threads=threads,
                frozen=learning.frozen_targets,
            )
        _check(method, status, memory[1].shape[1], learning.net_lr, f"trial {trial + 1}")
        writes += w
        if report is not None:
            report(trial + 1, (trial + 1) * T, writes)
    return writes


def remember(memory, trial: tuple, trials: int) -> tuple:
    """The replay memory after a trial: its experiences (X, A, R, Y, each [C, T, ...]) after those of
    the up to `trials` - 1 trials before it, oldest first, so a backward replay meets the newest first."""
    if trials == 1 or memory is None:
        return tuple(a.copy() for a in trial)
    T = trial[1].shape[1]
    return tuple(np.concatenate([old[:, -(trials - 1) * T :], new], axis=1) for old, new in zip(memory, trial))


def _act_in_torch(hierarchical, nets, q, batch, learning, *, explore, randoms, memory) -> None:
    """`trial_range`'s trial, step by step, with the nets' values from torch (a device other than the CPU);
    its experiences are written into `memory`, the arrays (X, A, R, Y)."""
    X, A, R, Y = memory
    C, T = A.shape
    cid = np.arange(C, dtype=np.int64)
    xs = np.zeros((C, N_AGENTS), np.int64)
    ys = np.zeros((C, N_AGENTS), np.int64)
    sig = np.zeros((C, N_AGENTS))
    suggested = np.zeros((C, N_AGENTS), np.int64)
    ones = np.ones((C, N_AGENTS))
    hot = hot_indices(batch.obs)
    for t in range(T):
        X[:, t] = hot
        greedy = nets.values_hot(hot[:, None, :])[:, 0].argmax(-1).cpu().numpy()
        choice = np.where(explore[:, t], randoms[:, t], greedy)
        action = choice
        if hierarchical:
            FK.agent_states(batch.obs, xs)
            FK.agent_actions(q, cid, xs, suggested)
            action = suggested[cid, HIER[choice]]
        batch.step(action)
        if hierarchical:  # the agents keep learning their own tables (rewards 1/0)
            FK.agents_learn(q, xs, batch.obs, batch.events, action, ones, learning.alpha, learning.gamma, ys, sig)
        A[:, t] = choice
        R[:, t] = batch.reward
        hot = hot_indices(batch.obs)
        Y[:, t] = hot


def _learn_w_full(
    method, nets, q, world, learning, *, strengths, seeds, rngs, counts, threads, report=None
) -> np.ndarray:
    """`w-learning-full`: random winners, remembered; then the losers' W nets replay backward."""
    C, T = nets.collections, learning.wfull_steps
    # small types: a generation of 60 remembers 60 x 30,000 steps of each (hot units < 57, states < 30)
    X = np.zeros((C, T, 8), np.uint8)
    XS = np.zeros((C, T, N_AGENTS), np.uint8)
    YS = np.zeros((C, T, N_AGENTS), np.uint8)
    SIG = np.zeros((C, T, N_AGENTS), np.uint8)
    winners = np.stack([g.integers(0, N_AGENTS, T) for g in rngs]).astype(np.int64)
    batch = HouseBatch(world, seeds=[child(s, 0, 1000) for s in seeds], threads=threads)
    args = (
        T,
        learning.house_steps,
        batch.worlds,
        q,
        np.ascontiguousarray(strengths),
        learning.alpha,
        learning.gamma,
        winners,
        X,
        XS,
        YS,
        SIG,
    )
    entry = compiled_entry(FK.wfull_collect_range, (0, C, *args))
    if run_split(entry, batch.ranges, args) >= 0:
        raise WlError("no connected house found; use fewer or shorter internal walls")
    counts[:, 0] += T
    counts[:, 1] += 2 * T  # a loser writes its Q and its W
    D = np.zeros((C, T, N_AGENTS), np.float32)
    args = (q, XS, YS, SIG, np.ascontiguousarray(strengths), learning.gamma, D)
    run_split(compiled_entry(FK.w_targets_range, (0, C, *args)), world_ranges(C, threads), args)
    writes = np.zeros(C, np.int64)
    for sweep in range(learning.wfull_sweeps):  # one call a sweep: the same updates as one call for all
        with stage("replay"):
            w, status = nets.replay_w(X, winners, D, sweeps=1, lr=learning.net_lr, threads=threads)
        _check(method, np.where(status >= 0, status + sweep * T, -1), T, learning.net_lr, "the W replay")
        writes += w
        if report is not None:
            report(sweep + 1, T, writes)
    return writes


def _learn_table(world, learning, seeds) -> np.ndarray:
    C = len(seeds)
    batch = HouseBatch(world, seeds=[child(s, 0) for s in seeds], threads=n_threads(C))
    table = np.stack(
        [np.random.default_rng(child(s, 3)).uniform(0.0, learning.q_init, FULL_STATES * N_ACTIONS) for s in seeds]
    ).astype(np.float32)
    rng = np.array([child(s, 1).generate_state(1, np.uint64)[0] for s in seeds], dtype=np.uint64)
    args = (
        learning.table_steps,
        learning.house_steps,
        batch.worlds,
        table,
        np.float32(learning.table_alpha),
        np.float32(learning.gamma),
        rng,
    )
    entry = compiled_entry(FK.table_learn_range, (0, C, *args))
    if run_split(entry, batch.ranges, args) >= 0:
        raise WlError("no connected house found; use fewer or shorter internal walls")
    if not np.isfinite(table).all():
        raise WlError(f"q-table: a value became NaN or infinite (table_alpha={learning.table_alpha}); lower it")
    return table


class Policy:
    """Greedy action (and the agent obeyed, or -1) of C learnt collections, for worlds of collection cid[b]."""

    def __init__(self, method: Method, learnt, device: str = "cpu") -> None:
        self.method = method
        self.q = learnt.q
        self.table = learnt.extra.get("table")
        self.nets = None
        if method.id != Q_TABLE:
            self.nets = NetStack.from_arrays(learnt.extra, NET_PREFIX, _activation(learnt), device)

    @property
    def compiled(self) -> bool:
        """Whether the compiled loops can score it (the table, or nets on the CPU)."""
        return self.nets is None or self.nets.on_cpu

    @contextmanager
    def exploit_args(self, steps, batch: HouseBatch, cid, scores):
        """The arguments of `kernels.exploit_range` after (lo, hi)."""
        B = batch.batch
        kind = {Q_NET: FK.Q_NET, HIERARCHICAL: FK.HIERARCHICAL, W_FULL: FK.W_FULL, Q_TABLE: FK.TABLE}[self.method.id]
        table = self.table if self.table is not None else np.zeros((1, 1), np.float32)
        q = self.q if self.q.shape[1] else np.zeros((1, 1))
        agents = HIER if self.method.id == HIERARCHICAL else np.arange(N_AGENTS, dtype=np.int64)
        xs, hot = np.zeros((B, N_AGENTS), np.int64), np.zeros((B, 8), np.int64)
        if self.nets is None:
            nets = tuple(np.zeros((1,) * d, np.float32) for d in (4, 3, 3, 2))
            z, v = np.zeros((B, 1), np.float32), np.zeros((B, 1), np.float32)
            yield (kind, steps, batch.worlds, *nets, 1, False, table, q, agents, cid, (z, v, xs, hot), scores)
            return
        with self.nets.kernel_arrays() as nets:
            scratch = (*self.nets.scratch(B), xs, hot)
            M, relu = self.nets.nets, self.nets.relu
            yield (kind, steps, batch.worlds, *nets, M, relu, table, q, agents, cid, scratch, scores)

    def __call__(self, obs: np.ndarray, cid: np.ndarray, C: int) -> tuple[np.ndarray, np.ndarray]:
        B = obs.shape[0]
        if self.method.id == Q_TABLE:
            out = np.zeros(B, np.int64)
            FK.table_actions(self.table, cid, obs, out)
            return out, np.full(B, -1, np.int64)
        per = B // C  # worlds are grouped by collection, equally many each
        values = self.nets.values_obs(obs.reshape(C, per, 8)).reshape(B, -1).cpu().numpy()
        pick = values.argmax(-1)
        if self.method.id == Q_NET:
            return pick, np.full(B, -1, np.int64)
        xs = np.zeros((B, N_AGENTS), np.int64)
        suggested = np.zeros((B, N_AGENTS), np.int64)
        FK.agent_states(obs, xs)
        FK.agent_actions(self.q, cid, xs, suggested)
        agent = HIER[pick] if self.method.id == HIERARCHICAL else pick
        return suggested[np.arange(B), agent], agent


def _activation(learnt) -> str:
    return str(learnt.extra.get("activation", "tanh"))


def evaluate_full(method: Method, learnt, world, protocol, seed, *, trace_steps: int = 0, device: str = "cpu"):
    """The paper's protocol for full-space collections, on the same houses `evaluate` gives the tabular ones."""
    with stage("scoring"):
        return _evaluate_full(method, learnt, world, protocol, seed, trace_steps=trace_steps, device=device)


def _evaluate_full(method: Method, learnt, world, protocol, seed, *, trace_steps: int = 0, device: str = "cpu"):
    from wlcli.results.stats import split_steps

    C = learnt.strengths.shape[0]
    K_, H = protocol.repeats, protocol.houses
    seq = root(seed)
    house_seeds = [child(seq, 1, j) for j in range(K_ * H)]
    batch = HouseBatch(
        world, seeds=[house_seeds[j] for _c in range(C) for j in range(K_ * H)], threads=n_threads(C * K_ * H)
    )
    B = batch.batch
    cid = np.repeat(np.arange(C, dtype=np.int64), K_ * H)
    steps = np.tile(split_steps(protocol.steps, H), C * K_)
    policy = Policy(method, learnt, device)
    n_trace = min(trace_steps, int(steps.min()))
    scores = Scores(
        np.zeros(B),
        np.zeros((B, N_AGENTS), np.int64),
        np.zeros(B, np.int64),
        np.zeros((B, MAX_ROUNDS), np.int64),
        np.zeros(B, np.int64),
        np.zeros((B, n_trace), np.int64),
        np.zeros((B, n_trace), np.int64),
        np.zeros((B, batch.events.shape[1]), np.int64),
    )
    if policy.compiled:
        with policy.exploit_args(steps, batch, cid, scores) as args:
            entry = compiled_entry(FK.exploit_range, (0, B, *args))
            run_split(entry, batch.ranges, args)
    else:
        _exploit_in_torch(method, policy, batch, cid, C, steps=steps, scores=scores)
    return gather(method, protocol, C, steps, scores)


def _exploit_in_torch(method, policy, batch, cid, C, *, steps, scores) -> None:
    """`exploit_range`'s scoring, step by step, with the nets' values from torch (another device)."""
    B = batch.batch
    prev = np.full(B, -2, np.int64)
    rows = np.arange(B)
    n_trace = scores.trace_winner.shape[1]
    with torch.inference_mode():
        for t in range(int(steps.max())):
            live = t < steps
            action, agent = policy(batch.obs, cid, C)
            batch.step(action)
            scores.totals[:] += np.where(live, batch.reward, 0.0)
            scores.event_totals[:] += np.where(live[:, None], batch.events, 0)
            if method.id in (HIERARCHICAL, W_FULL):
                np.add.at(scores.wins, (rows[live], agent[live]), 1)
                scores.switches[:] += live & (prev >= 0) & (agent != prev)
                prev = agent
            if t < n_trace:
                scores.trace_winner[:, t], scores.trace_action[:, t] = agent, action


class FullSpace:
    """The full-space family: q, hierarchical, w-learning-full (nets) and q-table."""

    name = "full-space"

    def learn(self, method, strengths, world, learning, seeds, *, start_q=None) -> Learnt:
        return learn_full(method, strengths, world, learning, seeds, start_q=start_q)

    def evaluate(self, method, learnt, world, protocol, seed, *, trace_steps=0, device="cpu"):
        return evaluate_full(method, learnt, world, protocol, seed, trace_steps=trace_steps, device=device)

    def memory(self, method, learnt) -> int:
        return house_memory(method)

    def parameters(self, method, learnt) -> int:
        n = agent_table_values(method) if method.uses_q else 0  # hierarchical's switch reads 5 of the 8 tables
        for key in ("table", *(f"{NET_PREFIX}{k}" for k in ("W1", "b1", "w2", "b2"))):
            if key in learnt.extra:
                n += int(np.prod(learnt.extra[key].shape[1:]))
        return n


FULL_SPACE = FullSpace()

__all__ = ["FULL_SPACE", "learn_full", "evaluate_full", "Policy", "FULL_STATES", "world_ranges"]
