"""What every method family shares: the learning and scoring configs, the scales, the learnt
collections and their scores, seeding, and the runner of the compiled loops.

This is the layer both families (`wlcli.families.tabular`, `wlcli.families.fullspace`) import and the
experiment layer builds on; it imports neither (docs/layers.md).

Seeds: `SeedSequence(seed)` spawns one child for learning and one for scoring; learning spawns
one child per collection (its houses, its exploration, its starting tables), scoring one per
world (K repetitions x houses per collection). Nothing reads a global generator.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Protocol as Interface

import numpy as np

from wlcli import defaults as D
from wlcli.agents.collection import AGENT_KEYS, N_AGENTS
from wlcli.config import WorldConfig
from wlcli.errors import ConfigError, WlError
from wlcli.selection.registry import Method
from wlcli.timing import stage
from wlcli.world.engine import HouseBatch, compiled_entry, cores, run_split

MAX_ROUNDS = N_AGENTS + 2  # competition-length histogram bins 0..n+1


def _range(name, value, low, high, allowed, *, lower_open=False, upper_open=False):
    ok = (value > low if lower_open else value >= low) and (value < high if upper_open else value <= high)
    if not ok:
        raise ConfigError(f"learn.{name} = {value!r} is out of range: allowed is {allowed}")


LEARN_BOUNDS = (
    ("q_steps", 10**9, "a billion steps is about ten minutes of one core"),
    ("w_steps", 10**9, "a billion steps is about ten minutes of one core"),
    ("table_steps", 10**10, "ten billion steps is hours of one core"),
    ("house_steps", 10**9, "a new house every billion steps"),
    ("wfull_steps", 10**7, "each is remembered: ten million steps hold about 2 GB"),
    ("trial_steps", 10**6, "each is remembered and replayed"),
    ("trials", 10**5, "a hundred thousand trials is days of replay"),
    ("sweeps", 10**4, "ten thousand replays of every trial"),
    ("wfull_sweeps", 10**4, "ten thousand replays"),
    ("memory_trials", 10**4, "each is remembered"),
    ("hidden", 10**4, "ten thousand hidden units a net"),
)
"""Upper bounds of LearnConfig's sizes, checked before anything is allocated: (field, most, why)."""


@dataclass(frozen=True)
class LearnConfig:
    """How a collection learns. The paper leaves all but gamma open; defaults measured in docs/methods.md."""

    gamma: float = D.GAMMA
    """Discount (the paper's §3.2)."""
    alpha: float = D.ALPHA
    """Q-learning rate [ours]."""
    q_steps: int = 200_000
    """Steps of the Q phase: uniform random actions, every agent learns its Q [ours]."""
    w_steps: int = 50_000
    """Steps of the W phase, for the methods that learn W tables [ours]."""
    beta: float = D.BETA
    """W-learning's own rate [ours]."""
    house_steps: int = 1000
    """A new house every this many learning steps [ours]."""
    q_init: float = D.Q_INIT
    """Q tables start uniform in [0, q_init) times r_i [ours]."""
    w_init: float = D.W_INIT
    """W tables start uniform in (-w_init, 0] [ours]."""
    # -- the full-space methods (q, hierarchical, w-learning-full, q-table; docs/neural.md) --
    hidden: int = D.HIDDEN
    """Hidden units per net (the paper's §3.2: 10)."""
    activation: str = "relu"
    """Hidden units' activation, tanh or relu [ours]; outputs are linear."""
    net_init: float = 0.3
    """Net weights start uniform in [-net_init, net_init] [ours]."""
    net_lr: float = D.NET_LR
    """SGD step of every replayed update [ours]."""
    epsilon: float = D.EPSILON
    """Exploration while a net acts in its trials: a random action (or agent) with this chance [ours]."""
    trials: int = 100
    """Trials of `q` and of the `hierarchical` switch (the paper's §3.2: 100)."""
    trial_steps: int = D.TRIAL_STEPS
    """Interactions per trial, remembered then replayed (the paper: 1400)."""
    sweeps: int = D.SWEEPS
    """Backward replays of each trial's experiences (the paper: 30)."""
    memory_trials: int = 1
    """`q`, `hierarchical`: the trials whose experiences each replay goes over, the last one and those
    before it (the paper: 1, the trial just made) [ours; a probe of issue 21]."""
    frozen_targets: bool = False
    """`q`, `hierarchical`: targets from the nets as they stood at the start of each sweep, not as they
    are at each update (the paper: not frozen) [ours; a probe of issue 21]."""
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
        names = (
            "hidden",
            "trial_steps",
            "trials",
            "sweeps",
            "memory_trials",
            "wfull_steps",
            "wfull_sweeps",
            "table_steps",
        )
        for name in names:
            if getattr(self, name) < 1:
                raise ConfigError(f"learn.{name} = {getattr(self, name)} is out of range: allowed is at least 1")
        _range("w_init", self.w_init, 0.0, 1e6, "0 or more")
        for name, most, why in LEARN_BOUNDS:
            if getattr(self, name) > most:
                raise ConfigError(f"learn.{name} = {getattr(self, name):,} is out of range: at most {most:,} ({why})")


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
        for name, most, why in (
            ("steps", 10**8, "5,000 times the paper's 20,000"),
            ("houses", 10**5, "each house is drawn and held"),
            ("repeats", 10**4, "each repetition is a whole protocol"),
        ):
            if getattr(self, name) > most:
                raise ConfigError(
                    f"evaluate.{name} = {getattr(self, name):,} is out of range: at most {most:,} ({why})"
                )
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
            q_steps=50_000,
            w_steps=5_000,
            trials=40,
            trial_steps=500,
            sweeps=20,
            wfull_steps=5_000,
            wfull_sweeps=5,
            table_steps=300_000,
        ),
        Protocol(steps=2_000, houses=10, repeats=3),
    ),
}
"""`--scale`: paper = SPEC §7's sizes; quick = the same pipeline in seconds, for tests and smoke runs.

quick's amounts were raised (Q phase 5,000 -> 50,000 steps, nets 20 -> 40 trials and 10 -> 20
replays) when the tuned settings came in: with the smaller ones W=Q and monolithic Q stayed
below random at quick scale (docs/tune.md). A tabular Q phase of 50,000 steps still takes
milliseconds."""


SIZE_KEYS = ("q_steps", "w_steps", "trials", "trial_steps", "sweeps", "wfull_steps", "wfull_sweeps", "table_steps")
"""LearnConfig's amounts of experience: at a scale other than paper the scale's values beat a recipe's."""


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


class Family(Interface):
    """One family of methods (fixed programs, tabular, full space): what the experiment layer calls.

    `wlcli.experiment.collection.family_of(method)` picks a method's family by the registry's
    `Method.family`; `learn` and `evaluate` there are these, dispatched.
    """

    name: str

    def learn(
        self,
        method: Method,
        strengths: np.ndarray,
        world: WorldConfig,
        learning: LearnConfig,
        seeds: list,
        *,
        start_q: np.ndarray | None = None,
    ) -> Learnt:
        """C collections (strengths [C, 8]), collection c learning from seeds[c] alone."""
        ...

    def evaluate(
        self,
        method: Method,
        learnt: Learnt,
        world: WorldConfig,
        protocol: Protocol,
        seed: np.random.SeedSequence,
        *,
        trace_steps: int = 0,
        device: str = "cpu",
    ) -> Evaluation:
        """The paper's protocol for every collection of `learnt`, on houses common to all."""
        ...

    def memory(self, method: Method, learnt: Learnt) -> int:
        """The paper's measure of memory."""
        ...

    def parameters(self, method: Method, learnt: Learnt) -> int:
        """Floats one collection really stores, counted from its arrays."""
        ...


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


def root(seed) -> np.random.SeedSequence:
    """A root seed as a SeedSequence (an int, or a SeedSequence as it is)."""
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)


_root = root


def threads(worlds: int) -> int:
    """Long compiled loops pay the thread hand-off once, so every core helps from two worlds up."""
    return max(1, min(cores(), worlds))


_threads = threads


KERNEL_STAGES = {"learn_range": "learning: tabular Q and W phases", "exploit_range": "scoring"}
"""The profile's stage of each compiled loop that `run_kernel` runs."""


def run_kernel(kernel, batch: HouseBatch, args: tuple) -> None:
    """Run a compiled loop over the batch's worlds, split across its threads."""
    entry = compiled_entry(kernel, (0, batch.batch, *args))
    with stage(KERNEL_STAGES.get(kernel.__name__, kernel.__name__)):
        failed = run_split(entry, batch.ranges, args)
    if failed >= 0:
        raise WlError(f"world {failed}: no connected house found; use fewer or shorter internal walls")


def gather(method: Method, protocol: Protocol, C: int, steps: np.ndarray, scores) -> Evaluation:
    """Per-world counters of C x K x H protocol worlds -> one Evaluation (sums per collection).

    `steps` [B]: steps each world ran; `scores`: a `wlcli.families.loops.Scores` of per-world
    counters, B = C x K x H (totals [B], wins [B, n], switches [B], comp_hist [B, rounds], updates
    [B], trace_winner and trace_action [B, T], event_totals [B, events]).
    """
    K_, H = protocol.repeats, protocol.houses
    per_rep = scores.totals.reshape(C, K_, H).sum(axis=2) / steps.reshape(C, K_, H).sum(axis=2) * 100.0
    by_c = lambda a: a.reshape((C, K_ * H) + a.shape[1:]).sum(axis=1)  # noqa: E731
    tw, ta = scores.trace_winner, scores.trace_action
    traced = tw.shape[1] > 0
    return Evaluation(
        method=method.name,
        protocol=protocol,
        scores=per_rep,
        wins=by_c(scores.wins),
        switches=by_c(scores.switches),
        steps_run=by_c(steps),
        comp_hist=by_c(scores.comp_hist),
        updates=by_c(scores.updates),
        events=by_c(scores.event_totals),
        trace={"winner": tw[:: K_ * H] if traced else None, "action": ta[:: K_ * H] if traced else None},
    )


def configs_dict(world: WorldConfig, learning: LearnConfig, protocol: Protocol) -> dict:
    """Resolved configs, for saving beside a result."""
    return {"world": world.to_dict(), "learn": asdict(learning), "evaluate": asdict(protocol)}
