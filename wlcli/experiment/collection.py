"""Learning and scoring collections of agents, batched: the core of `wl train` and `wl evaluate`.

    learnt = learn(method, strengths[C, 8], world, learning, seed)   # C collections at once
    result = evaluate(method, learnt, world, protocol, seed)         # the paper's §7 protocol

Seeds: `SeedSequence(seed)` spawns one child for learning and one for scoring; learning spawns
one child per collection (its houses, its exploration, its starting tables), scoring one per
world (K repetitions x houses per collection). Nothing reads a global generator.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from wlcli.agents.collection import AGENT_KEYS, AGENT_NAMES, N_AGENTS, W_SIZE, init_tables
from wlcli.config import WorldConfig
from wlcli.errors import ConfigError, WlError
from wlcli.experiment import loops
from wlcli.results.stats import bootstrap_ci, split_steps
from wlcli.selection.registry import Method
from wlcli.world.engine import N_EVENTS, HouseBatch, breakdown, compiled_entry, default_threads, run_split, world_ranges

MAX_ROUNDS = N_AGENTS + 2  # competition-length histogram bins 0..n+1


def _range(name, value, low, high, allowed, lower_open=False, upper_open=False):
    ok = (value > low if lower_open else value >= low) and (value < high if upper_open else value <= high)
    if not ok:
        raise ConfigError(f"learn.{name} = {value!r} is out of range: allowed is {allowed}")


@dataclass(frozen=True)
class LearnConfig:
    """How a collection learns. The paper leaves all but gamma open; defaults measured in docs/methods.md."""

    gamma: float = 0.6
    """Discount (the paper's §3.2)."""
    alpha: float = 0.05
    """Q-learning rate [ours]."""
    q_steps: int = 200_000
    """Steps of the Q phase: uniform random actions, every agent learns its Q [ours]."""
    w_steps: int = 50_000
    """Steps of the W phase, for the methods that learn W tables [ours]."""
    beta: float = 0.05
    """W-learning's own rate [ours]."""
    house_steps: int = 1000
    """A new house every this many learning steps [ours]."""
    q_init: float = 0.1
    """Q tables start uniform in [0, q_init) times r_i [ours]."""
    w_init: float = 0.1
    """W tables start uniform in (-w_init, 0] [ours]."""
    # -- the full-space methods (q, hierarchical, w-learning-full, q-table; docs/neural.md) --
    hidden: int = 10
    """Hidden units per net (the paper's §3.2: 10)."""
    activation: str = "relu"
    """Hidden units' activation, tanh or relu [ours]; outputs are linear."""
    net_init: float = 0.3
    """Net weights start uniform in [-net_init, net_init] [ours]."""
    net_lr: float = 0.005
    """SGD step of every replayed update [ours]."""
    epsilon: float = 0.5
    """Exploration while a net acts in its trials: a random action (or agent) with this chance [ours]."""
    trials: int = 100
    """Trials of `q` and of the `hierarchical` switch (the paper's §3.2: 100)."""
    trial_steps: int = 1400
    """Interactions per trial, remembered then replayed (the paper: 1400)."""
    sweeps: int = 30
    """Backward replays of each trial's experiences (the paper: 30)."""
    wfull_steps: int = 30_000
    """`w-learning-full`: steps with random winners, remembered (the paper's §7: 30,000)."""
    wfull_sweeps: int = 10
    """`w-learning-full`: replays of those steps (the paper: 10)."""
    table_steps: int = 20_000_000
    """`q-table`: steps of uniform random experience for the full-space table [ours]."""
    table_alpha: float = 0.1
    """`q-table`: its learning rate [ours]."""
    device: str = "cpu"
    """torch device of the nets; the replay chain runs compiled on the CPU, in torch elsewhere."""

    def __post_init__(self) -> None:
        _range("gamma", self.gamma, 0.0, 1.0, "in [0, 1)", upper_open=True)
        _range("alpha", self.alpha, 0.0, 1.0, "in (0, 1]", lower_open=True)
        _range("beta", self.beta, 0.0, 1.0, "in (0, 1]", lower_open=True)
        for name in ("q_steps", "w_steps"):
            if getattr(self, name) < 0:
                raise ConfigError(f"learn.{name} = {getattr(self, name)} is out of range: allowed is 0 or more")
        if self.house_steps < 1:
            raise ConfigError(f"learn.house_steps = {self.house_steps} is out of range: allowed is at least 1")
        _range("q_init", self.q_init, 0.0, 1e6, "0 or more")
        _range("net_lr", self.net_lr, 0.0, 1e6, "more than 0", lower_open=True)
        _range("net_init", self.net_init, 0.0, 1e6, "0 or more")
        _range("epsilon", self.epsilon, 0.0, 1.0, "in [0, 1]")
        _range("table_alpha", self.table_alpha, 0.0, 1.0, "in (0, 1]", lower_open=True)
        if self.activation not in ("tanh", "relu"):
            raise ConfigError(f"learn.activation = {self.activation!r} is not allowed: allowed are tanh, relu")
        for name in ("hidden", "trial_steps", "trials", "sweeps", "wfull_steps", "wfull_sweeps", "table_steps"):
            if getattr(self, name) < 1:
                raise ConfigError(f"learn.{name} = {getattr(self, name)} is out of range: allowed is at least 1")
        _range("w_init", self.w_init, 0.0, 1e6, "0 or more")


@dataclass(frozen=True)
class Protocol:
    """The paper's evaluation protocol (§3.2, SPEC §7), repeated K times on independent houses."""

    steps: int = 20_000
    """Steps per repetition, spread over the houses."""
    houses: int = 30
    """Different randomised houses per repetition."""
    repeats: int = 5
    """K: independent repetitions (fresh houses each), for the interval."""

    def __post_init__(self) -> None:
        if self.houses < 1:
            raise ConfigError(f"evaluate.houses = {self.houses} is out of range: allowed is at least 1")
        if self.steps < self.houses:
            raise ConfigError(
                f"evaluate.steps = {self.steps} is out of range: allowed is at least houses ({self.houses})"
            )
        if self.repeats < 1:
            raise ConfigError(f"evaluate.repeats = {self.repeats} is out of range: allowed is at least 1")


SCALES: dict[str, tuple[LearnConfig, Protocol]] = {
    "paper": (LearnConfig(), Protocol()),
    "quick": (
        LearnConfig(
            q_steps=5_000,
            w_steps=5_000,
            trials=20,
            trial_steps=500,
            sweeps=10,
            wfull_steps=5_000,
            wfull_sweeps=5,
            table_steps=300_000,
        ),
        Protocol(steps=2_000, houses=10, repeats=3),
    ),
}
"""`--scale`: paper = SPEC §7's sizes; quick = the same pipeline in seconds, for tests and smoke runs."""


@dataclass
class Learnt:
    """C learnt collections."""

    method: str
    strengths: np.ndarray  # [C, 8]
    q: np.ndarray  # [C, Q_SIZE]
    w: np.ndarray  # [C, W_SIZE]; zero columns if the method keeps no W
    counts: np.ndarray  # [C, 4] (see loops)
    extra: dict = field(default_factory=dict)
    """The full-space methods' arrays: net weights (net_W1, ...) or the full table; [C, ...] each."""

    def memory(self, method: Method) -> int:
        """The paper's measure: values stored (tabular), or the state-action space covered (full space)."""
        if method.full_space:
            from wlcli.fullspace.methods import paper_memory

            return paper_memory(method)
        return self.parameters(method)

    def parameters(self, method: Method) -> int:
        """Floats one collection really stores, counted from its own arrays (tables plus net weights)."""
        n = int(self.q.shape[1] if method.uses_q else 0) + int(self.w.shape[1] if method.uses_w else 0)
        if method.full_space and method.uses_q:
            from wlcli.fullspace.methods import agent_table_values

            n = agent_table_values(method)  # hierarchical's switch reads 5 of the 8 tables
        for key, value in self.extra.items():
            if key.startswith("net_") or key == "table":
                n += int(np.prod(value.shape[1:]))
        return n


@dataclass
class Evaluation:
    """Scores of C collections under the protocol; per-repetition arrays are [C, K]."""

    method: str
    protocol: Protocol
    scores: np.ndarray  # [C, K] score per 100 steps
    wins: np.ndarray  # [C, 8] steps each agent was obeyed
    switches: np.ndarray  # [C]
    steps_run: np.ndarray  # [C]
    comp_hist: np.ndarray  # [C, MAX_ROUNDS]
    updates: np.ndarray  # [C] per-agent updates while exploiting
    events: np.ndarray  # [C, N_EVENTS] events summed over the protocol (columns: EVENT_NAMES)
    trace: dict = field(default_factory=dict)


def parse_weights(text: str) -> np.ndarray:
    """'d=0.87,p=0.01,...' -> strengths [8]; every agent must be named once, r in (0, 1]."""
    values: dict[str, float] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        key, sep, raw = part.partition("=")
        key = key.strip().removeprefix("r_")
        if not sep or key not in AGENT_KEYS:
            raise WlError(f"--weights: {part!r} is not KEY=VALUE with KEY one of {', '.join(AGENT_KEYS)}")
        try:
            values[key] = float(raw)
        except ValueError:
            raise WlError(f"--weights: {raw!r} for {key} is not a number") from None
    return strengths_from_mapping(values, "--weights")


def strengths_from_mapping(values: dict, where: str) -> np.ndarray:
    """A mapping agent key -> r (all eight) as strengths [8], each checked to lie in (0, 1]."""
    missing = [k for k in AGENT_KEYS if k not in values]
    unknown = [k for k in values if k not in AGENT_KEYS]
    if unknown:
        raise WlError(f"{where}: unknown agent {unknown[0]!r}; agents are {', '.join(AGENT_KEYS)}")
    if missing:
        raise WlError(f"{where}: no strength for {', '.join(missing)}; give all of {', '.join(AGENT_KEYS)}")
    out = np.array([float(values[k]) for k in AGENT_KEYS])
    for key, value in zip(AGENT_KEYS, out):
        if not 0.0 < value <= 1.0:
            raise WlError(f"{where}: strength {key}={value} is out of range: allowed is (0, 1]")
    return out


def child(seq: np.random.SeedSequence, *path: int) -> np.random.SeedSequence:
    """The SeedSequence at `path` below `seq`, without mutating it (spawn() counts its calls)."""
    return np.random.SeedSequence(seq.entropy, spawn_key=tuple(seq.spawn_key) + tuple(path))


def learn(
    method: Method,
    strengths: np.ndarray,
    world: WorldConfig,
    learning: LearnConfig,
    seed: int | np.random.SeedSequence | list[np.random.SeedSequence],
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
        seeds = [child(_root(seed), 0, c) for c in range(C)]
    if method.full_space:
        from wlcli.fullspace.methods import learn_full

        return learn_full(method, strengths, world, learning, seeds, start_q=start_q)
    q, w = init_tables(strengths, [np.random.default_rng(child(s, 2)) for s in seeds], learning.q_init, learning.w_init)
    if start_q is not None:  # tables already learnt (the shared Q phase of the search): W phase only
        q = np.array(start_q, dtype=np.float64, copy=True)
        learning = replace(learning, q_steps=0)
    counts = np.zeros((C, 4), np.int64)
    if not method.uses_q:
        return Learnt(method.name, strengths, q[:, :0], w[:, :0], counts)
    batch = HouseBatch(world, seeds=[child(s, 0) for s in seeds], threads=_threads(C))
    rng = np.array([child(s, 1).generate_state(1, np.uint64)[0] for s in seeds], dtype=np.uint64)
    xs = np.zeros((C, N_AGENTS), np.int64)
    ys = np.zeros((C, N_AGENTS), np.int64)
    signals = np.zeros((C, N_AGENTS), np.float64)
    args = (
        method.id,
        learning.q_steps,
        learning.w_steps,
        learning.house_steps,
        *batch.kernel_args,
        batch.obs,
        batch.events,
        batch.points,
        q,
        w,
        strengths,
        learning.alpha,
        learning.beta,
        learning.gamma,
        rng,
        xs,
        ys,
        signals,
        counts,
    )
    _run(loops.learn_range, batch, args)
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
    trace_steps: int = 0,
    device: str = "cpu",
) -> Evaluation:
    """Score every collection of `learnt` by the protocol: K repetitions x houses worlds each.

    World (c, k, h) plays house h of repetition k for collection c; every collection meets the
    same houses (common random numbers, fairer comparisons in the search). `device` is where
    the full-space methods' nets run.
    """
    if method.full_space:
        from wlcli.fullspace.methods import evaluate_full

        return evaluate_full(method, learnt, world, protocol, seed, trace_steps, device)
    C = learnt.q.shape[0]
    K_, H = protocol.repeats, protocol.houses
    root = _root(seed)
    house_seeds = [child(root, 1, j) for j in range(K_ * H)]
    seeds = [house_seeds[j] for _c in range(C) for j in range(K_ * H)]
    batch = HouseBatch(world, seeds=seeds, threads=_threads(len(seeds)))
    B = batch.batch
    cid = np.repeat(np.arange(C, dtype=np.int64), K_ * H)
    steps = np.tile(split_steps(protocol.steps, H), C * K_)
    q = learnt.q if learnt.q.shape[1] else np.zeros((C, 1))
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
    args = (
        method.id,
        steps,
        *batch.kernel_args,
        batch.obs,
        batch.events,
        batch.points,
        q,
        w,
        cid,
        rng,
        xs,
        totals,
        wins,
        switches,
        comp,
        updates,
        tw,
        ta,
        event_totals,
    )
    _run(loops.exploit_range, batch, args)
    return gather(method, protocol, C, totals, steps, wins, switches, comp, updates, tw, ta, event_totals)


def gather(
    method: Method, protocol: Protocol, C: int, totals, steps, wins, switches, comp, updates, tw, ta, event_totals
):
    """Per-world counters of C x K x H protocol worlds -> one Evaluation (sums per collection)."""
    K_, H = protocol.repeats, protocol.houses
    per_rep = totals.reshape(C, K_, H).sum(axis=2) / steps.reshape(C, K_, H).sum(axis=2) * 100.0
    by_c = lambda a: a.reshape((C, K_ * H) + a.shape[1:]).sum(axis=1)  # noqa: E731
    traced = tw.shape[1] > 0
    return Evaluation(
        method=method.name,
        protocol=protocol,
        scores=per_rep,
        wins=by_c(wins),
        switches=by_c(switches),
        steps_run=by_c(steps),
        comp_hist=by_c(comp),
        updates=by_c(updates),
        events=by_c(event_totals),
        trace={"winner": tw[:: K_ * H] if traced else None, "action": ta[:: K_ * H] if traced else None},
    )


def summary(
    method: Method, learnt: Learnt, ev: Evaluation, c: int, seed: int, world: WorldConfig | None = None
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
        "memory": learnt.memory(method),
        "parameters": learnt.parameters(method),
        "updates_learning": float(upd_learn),
        "updates_exploiting": float(ev.updates[c] / steps),
        "win_share": {name: float(ev.wins[c, i] / steps) for i, name in enumerate(AGENT_NAMES)},
        "leader_switch_rate": float(ev.switches[c] / max(1, steps - ev.protocol.houses * ev.protocol.repeats)),
        **breakdown(ev.events[c], steps, (world or WorldConfig()).reward),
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


def configs_dict(world: WorldConfig, learning: LearnConfig, protocol: Protocol) -> dict:
    """Resolved configs, for saving beside a result."""
    return {"world": world.to_dict(), "learn": asdict(learning), "evaluate": asdict(protocol)}


def _root(seed) -> np.random.SeedSequence:
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)


def _threads(worlds: int) -> int:
    """Long compiled loops pay the thread hand-off once, so every core helps from two worlds up."""
    return max(1, min(os.cpu_count() or 1, worlds))


def _run(kernel, batch: HouseBatch, args: tuple) -> None:
    entry = compiled_entry(kernel, (0, batch.batch, *args))
    failed = run_split(entry, batch.ranges, args)
    if failed >= 0:
        raise WlError(f"world {failed}: no connected house found; use fewer or shorter internal walls")


def _check_finite(method: Method, q: np.ndarray, w: np.ndarray, learning: LearnConfig) -> None:
    if not (np.isfinite(q).all() and np.isfinite(w).all()):
        raise WlError(
            f"{method.name}: a Q or W value became NaN or infinite while learning "
            f"(alpha={learning.alpha}, beta={learning.beta}); lower the rates"
        )


__all__ = [
    "LearnConfig",
    "Protocol",
    "SCALES",
    "learn",
    "evaluate",
    "summary",
    "parse_weights",
    "default_threads",
    "world_ranges",
]
