"""One learnt collection acting in one house, a step at a time: for `wl watch` and the figures.

    s = Stepper(method, learnt, world, seed)
    t = s.step()     # Transition(step, state, action, winner, rounds, reward, next_state)

Tabular methods run the same compiled exploit loop as `evaluate`, one step per call, so what
is watched is what is scored; full-space methods use their torch policy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wlcli.agents.collection import AGENT_NAMES, N_AGENTS, W_SIZE
from wlcli.families import loops
from wlcli.learning import MAX_ROUNDS, Learnt, child
from wlcli.learning import root as _root
from wlcli.selection.registry import Method
from wlcli.world.engine import N_EVENTS, HouseBatch, compiled_entry


@dataclass
class Transition:
    step: int
    state: np.ndarray
    action: int
    winner: str | None
    rounds: int | None
    reward: float
    next_state: np.ndarray
    events: np.ndarray
    """[N_EVENTS] this step's events (columns EVENT_NAMES)."""


class Stepper:
    def __init__(self, method: Method, learnt: Learnt, world, seed: int, device: str = "cpu") -> None:
        self.method = method
        root = _root(seed)
        self.batch = HouseBatch(world, seeds=[child(root, 1, 0)], threads=1)
        self.t = 0
        self.policy = None
        if method.full_space:
            from wlcli.families.fullspace.methods import Policy

            self.policy = Policy(method, learnt, device)
            return
        self.q = learnt.q if learnt.q.shape[1] else np.zeros((1, 1))
        self.w = learnt.w if learnt.w.shape[1] else np.zeros((1, W_SIZE))
        self.rng = np.array([child(root, 1, 0, 0).generate_state(1, np.uint64)[0]], dtype=np.uint64)
        self.totals = np.zeros(1)
        self.wins = np.zeros((1, N_AGENTS), np.int64)
        self.comp = np.zeros((1, MAX_ROUNDS), np.int64)
        self.tw = np.zeros((1, 1), np.int64)
        self.ta = np.zeros((1, 1), np.int64)
        self.event_totals = np.zeros((1, N_EVENTS), np.int64)
        scores = loops.Scores(
            self.totals,
            self.wins,
            np.zeros(1, np.int64),
            self.comp,
            np.zeros(1, np.int64),
            self.tw,
            self.ta,
            self.event_totals,
        )
        cid = np.zeros(1, np.int64)
        xs = np.zeros((1, N_AGENTS), np.int64)
        self.args = (
            method.id,
            np.ones(1, np.int64),
            self.batch.worlds,
            None,  # the house robot's agents
            self.q[:1],
            self.w[:1],
            cid,
            self.rng,
            xs,
            scores,
        )
        self.entry = compiled_entry(loops.exploit_range, (0, 1, *self.args))

    @property
    def obs(self) -> np.ndarray:
        return self.batch.obs[0].copy()

    def step(self) -> Transition:
        state = self.obs
        rounds = None
        if self.policy is not None:
            action, agent = self.policy(self.batch.obs, np.zeros(1, np.int64), 1)
            self.batch.step(action)
            action, k, reward = int(action[0]), int(agent[0]), float(self.batch.reward[0])
        else:
            before = self.comp.sum(axis=1).copy()
            hist = self.comp.copy()
            self.entry(0, 1, *self.args)
            action, k, reward = int(self.ta[0, 0]), int(self.tw[0, 0]), float(self.totals[0])
            if self.comp.sum() > before.sum():
                rounds = int(np.flatnonzero(self.comp[0] - hist[0])[0])
        events = self.batch.events[0].copy()
        t = Transition(self.t, state, action, AGENT_NAMES[k] if k >= 0 else None, rounds, reward, self.obs, events)
        self.t += 1
        return t
