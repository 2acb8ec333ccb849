"""Competition in a single-goal problem (issue 24, experiment 3; the paper's §12.1): a crowd of agents
all after one goal, putting out fire, with different reward functions and senses.

    spec = crowd_spec(16, np.random.default_rng(1))          # 16 agents: kinds and strengths
    learnt = learn_crowd("w-learning", spec, world, learning, seed)
    ev = evaluate_crowd("w-learning", spec, learnt, world, protocol, seed=seed, present=present)

Every agent is a tabular Q-learner over its own subspace, as the house robot's agents are (SPEC
§5), and the collection is arbitrated by W-learning (W tables learnt as in §5) or negotiated
W-learning (§8). Its kinds [ours]: one of four senses times one of two rewards.

- Senses: (f, w_f) as A_f (20 states); (f) alone (10); (f, w_f, w), the smoke and the nearest wall
  (200); (f, w_f, p), the smoke and the plug (200, the plug a sense with nothing to say).
- Rewards, times the agent's strength r_j: *put out fire* (A_f's), or *no large fire* (r_j every
  step the fire is not large, 0 when it is; A_m's form).

Agent j of a crowd of n has kind j mod 8 and a strength uniform in [0.2, 1] from the run's
generator. The goal's score [ours] is the fire's share of the global reward: put out fire (+5 a
cell), fire exists (-0.1 a step), fire is large (-0.5 a step), per 100 steps. "One Q-learner on the
same goal" is a crowd of one: the (f, w_f) agent with the put-out reward, strength 1, obeyed always
(the paper's A_f on its own).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wlcli.agents.layout import Agents, layout
from wlcli.errors import WlError
from wlcli.families import loops
from wlcli.learning import LearnConfig, Protocol, child, root, run_kernel, threads
from wlcli.results.stats import split_steps
from wlcli.selection.registry import NEGOTIATED, W_LEARNING
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch

SENSES = ("(f, w_f)", "(f)", "(f, w_f, w)", "(f, w_f, p)")
SENSED = ((K.S_F, K.S_WF), (K.S_F,), (K.S_F, K.S_WF, K.S_W), (K.S_F, K.S_WF, K.S_P))
"""The components each sense reads, in the order of its states (mixed radix, `wlcli.agents.layout`)."""
SENSE_STATES = np.array([int(np.prod(K.STATE_NVEC[list(c)])) for c in SENSED], dtype=np.int64)  # 20, 10, 200, 200
REWARDS = ("put out fire", "no large fire")
REWARDED = ((K.E_PUT_OUT_FIRE, False), (K.E_FIRE_LARGE, True))
"""Each reward's event, and whether it is paid when the event did not happen (`layout.Agents.on_zero`)."""
KINDS = len(SENSES) * len(REWARDS)
METHODS = ("w-learning", "negotiated")
_ID = {"w-learning": W_LEARNING, "negotiated": NEGOTIATED}


@dataclass(frozen=True)
class CrowdSpec:
    """n agents: sense[j] (index of SENSES), reward[j] (of REWARDS), strength r[j] in (0, 1]."""

    sense: np.ndarray
    reward: np.ndarray
    r: np.ndarray

    @property
    def n(self) -> int:
        return int(self.sense.size)

    @property
    def q_size(self) -> int:
        return int((SENSE_STATES[self.sense] * K.N_ACTIONS).sum())

    @property
    def w_size(self) -> int:
        return int(SENSE_STATES[self.sense].sum())

    def kind(self, j: int) -> str:
        return f"{SENSES[self.sense[j]]}, {REWARDS[self.reward[j]]}"

    def agents(self, present: np.ndarray | None = None) -> Agents:
        """The crowd as a layout the compiled loops run (`wlcli.families.loops`), over the agents
        `present` (default: all; checked: a mask of n with one present at least)."""
        mask = np.ones(self.n, np.bool_) if present is None else np.asarray(present, np.bool_)
        if mask.shape != (self.n,) or not mask.any():
            raise WlError(f"present: a mask of {self.n} agents with at least one present is needed")
        return layout(
            senses=[SENSED[s] for s in self.sense],
            sizes=K.STATE_NVEC,
            event=[REWARDED[r][0] for r in self.reward],
            on_zero=[REWARDED[r][1] for r in self.reward],
            n_actions=K.N_ACTIONS,
            present=mask,
        )


MAX_CROWD = 10_000
"""The most agents in a crowd: `wl probe crowd --size 10000` takes about 4 minutes and 0.4 GB (2 cores)."""

_HOUSES = 150
"""The protocol's worlds a crowd is scored in at once (K 5 x 30 houses): each keeps every agent's state."""


def crowd_bytes(n: int) -> int:
    """About the memory a crowd of n takes at its peak: its Q and W tables (each drawn with a
    temporary as large), and every agent's state and wins in each of the protocol's worlds, and the
    competitions' lengths (negotiated's, up to n + 1 rounds) in each."""
    per_sense = [(n + 3 - s) // 4 for s in range(len(SENSES))]  # agent j senses j mod 4
    states = sum(c * int(m) for c, m in zip(per_sense, SENSE_STATES, strict=True))
    return states * K.N_ACTIONS * 8 * 3 + states * 8 * 2 + n * _HOUSES * 24


def crowd_spec(n: int, rng: np.random.Generator) -> CrowdSpec:
    """A crowd of n: agent j of kind j mod 8 (sense j mod 4, reward (j // 4) mod 2), strength U[0.2, 1].
    n is checked (1 to MAX_CROWD) before anything is allocated."""
    if not 1 <= n <= MAX_CROWD:
        b = crowd_bytes(n)
        need = f" would take about {b / 1e12:,.1f} TB;" if b >= 1e12 else f" would take about {b / 1e9:.1f} GB;"
        need = need if n > MAX_CROWD else ":"
        raise WlError(
            f"crowd size {n:,}{need} allowed is 1 or more agents, at most {MAX_CROWD:,} (about "
            f"{crowd_bytes(MAX_CROWD) / 1e9:.1f} GB and 4 minutes)"
        )
    j = np.arange(n)
    return CrowdSpec((j % 4).astype(np.int64), ((j // 4) % 2).astype(np.int64), rng.uniform(0.2, 1.0, size=n))


def single_spec() -> CrowdSpec:
    """One Q-learner on the goal: A_f's sense and reward, strength 1."""
    return CrowdSpec(np.zeros(1, np.int64), np.zeros(1, np.int64), np.ones(1))


@dataclass
class CrowdLearnt:
    q: np.ndarray  # [1, q_size]
    w: np.ndarray  # [1, w_size]


def learn_crowd(method: str, spec: CrowdSpec, world, learning: LearnConfig, seed) -> CrowdLearnt:
    """Learn one crowd: the tables start as the house robot's agents' do (Q uniform in [0, q_init)
    times r_j, W uniform in (-w_init, 0]), then the Q phase, then W-learning's W phase."""
    if method not in METHODS:
        raise WlError(f"method {method!r}: a crowd is arbitrated by {' or '.join(METHODS)}")
    seq = root(seed)
    g = np.random.default_rng(child(seq, 2))
    per_entry = np.repeat(np.arange(spec.n), SENSE_STATES[spec.sense] * K.N_ACTIONS)
    q = (g.uniform(0.0, learning.q_init, size=spec.q_size) * spec.r[per_entry])[None].copy()
    w = (-g.uniform(0.0, learning.w_init, size=spec.w_size))[None].copy()
    batch = HouseBatch(world, seeds=[child(seq, 0)], threads=1)
    rng = np.array([child(seq, 1).generate_state(1, np.uint64)[0]], dtype=np.uint64)
    xs = np.zeros((1, spec.n), np.int64)
    args = (
        _ID[method],
        loops.Phases(learning.q_steps, learning.w_steps, learning.house_steps),
        batch.worlds,
        spec.agents(),
        loops.Tables(q, w, spec.r.astype(np.float64)[None].copy()),
        loops.Rates(learning.alpha, learning.beta, learning.gamma),
        loops.Scratch(rng, xs, np.zeros_like(xs), np.zeros((1, spec.n))),
        np.zeros((1, 4), np.int64),
    )
    run_kernel(loops.learn_range, batch, args)
    if not (np.isfinite(q).all() and np.isfinite(w).all()):
        raise WlError("a crowd's Q or W became NaN or infinite while learning; lower the rates")
    return CrowdLearnt(q, w)


def evaluate_crowd(method: str, spec: CrowdSpec, learnt: CrowdLearnt, world, protocol: Protocol, *, seed, present=None):
    """The paper's protocol (K repetitions x houses) for one crowd over its present agents.
    Returns per-repetition global and fire scores per 100 steps [K], and each agent's share of steps won."""
    if method not in METHODS:
        raise WlError(f"method {method!r}: a crowd is arbitrated by {' or '.join(METHODS)}")
    agents = spec.agents(present)  # the mask checked before any work
    K_, H = protocol.repeats, protocol.houses
    seq = root(seed)
    house_seeds = [child(seq, 1, j) for j in range(K_ * H)]
    batch = HouseBatch(world, seeds=house_seeds, threads=threads(len(house_seeds)))
    B = batch.batch
    steps = np.tile(split_steps(protocol.steps, H), K_)
    rng = np.array([child(h, 0).generate_state(1, np.uint64)[0] for h in house_seeds], dtype=np.uint64)
    xs = np.zeros((B, spec.n), np.int64)
    wins = np.zeros((B, spec.n), np.int64)
    events = np.zeros((B, K.N_EVENTS), np.int64)
    none = np.zeros((B, 0), np.int64)  # no trace
    rounds = np.zeros((B, spec.n + 2), np.int64)  # negotiated's competitions: 1 to n + 1 rounds
    scores = loops.Scores(np.zeros(B), wins, np.zeros(B, np.int64), rounds, np.zeros(B, np.int64), none, none, events)
    args = (_ID[method], steps, batch.worlds, agents, learnt.q, learnt.w, np.zeros(B, np.int64), rng, xs, scores)
    run_kernel(loops.exploit_range, batch, args)
    gr = batch.worlds.points
    fire = gr[2] * events[:, K.E_PUT_OUT_FIRE] + gr[5] * events[:, K.E_FIRE_EXISTS] + gr[6] * events[:, K.E_FIRE_LARGE]
    per_rep = steps.reshape(K_, H).sum(axis=1)
    return {
        "score": scores.totals.reshape(K_, H).sum(axis=1) / per_rep * 100.0,
        "fire_score": fire.reshape(K_, H).sum(axis=1) / per_rep * 100.0,
        "win_share": wins.sum(axis=0) / steps.sum(),
    }
