"""The agents A_d, A_p, A_c, A_w, A_u, A_s, A_m, A_f (SPEC §5; the paper's §4 and §5.1).

Each agent i senses a subspace x_i of the state and learns Q_i(x_i, a) in a lookup table from
its own reward, r_i times an indicator. A collection's tables for a batch of C collections:

    q[C, Q_SIZE]   every agent's Q table, agent i at Q_OFFSET[i], laid out [x_i, a]
    w[C, W_SIZE]   every agent's W table (the W methods), agent i at W_OFFSET[i]
    r[C, N_AGENTS] the strengths r_i in (0, 1]

`agent_state` and `agent_signal` are numba functions the learning loops call inside their
compiled code; they are written as one switch so that a loop can run over agents. The tables'
arithmetic is `wlcli.agents.tables`', for every problem; this module gives it the house's layout.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wlcli.agents import tables
from wlcli.world import kernels as K

AGENT_NAMES = ("A_d", "A_p", "A_c", "A_w", "A_u", "A_s", "A_m", "A_f")
AGENT_KEYS = ("d", "p", "c", "w", "u", "s", "m", "f")
"""Short names, as in `--weights d=0.87,p=0.01,...` and the paper's r_d, r_p, ..."""
SENSES = (("d", "i"), ("p",), ("w",), ("w",), ("h", "c"), ("h", "c"), ("h", "c"), ("f", "w_f"))
REWARDED_FOR = (
    "picked up dirt",
    "arrived at plug",
    "lost sight of wall",
    "wall in the same direction as last step",
    "made an identification",
    "nearest visible human is an identified stranger",
    "no identified family member within distance 1",
    "put out fire",
)
N_AGENTS = 8
N_ACTIONS = K.N_ACTIONS
N_STATES = np.array([20, 10, 10, 10, 30, 30, 30, 20], dtype=np.int64)
Q_OFFSET = np.concatenate([[0], np.cumsum(N_STATES * N_ACTIONS)[:-1]]).astype(np.int64)
W_OFFSET = np.concatenate([[0], np.cumsum(N_STATES)[:-1]]).astype(np.int64)
Q_SIZE = int((N_STATES * N_ACTIONS).sum())  # 1440
W_SIZE = int(N_STATES.sum())  # 160

HIERARCHICAL_AGENTS = (0, 1, 5, 6, 7)
"""A_d, A_p, A_s, A_m, A_f: the five of Hierarchical Q-learning (the paper's §4), rewards 1/0."""


@njit(cache=True, inline="always")
def agent_state(i, obs, b):
    """Index of agent i's subspace state x_i in world b's state obs[b]."""
    if i == 0:
        return obs[b, K.S_D] * 2 + obs[b, K.S_I]
    if i == 1:
        return obs[b, K.S_P]
    if i == 2 or i == 3:
        return obs[b, K.S_W]
    if i <= 6:
        return obs[b, K.S_H] * 3 + obs[b, K.S_C]
    return obs[b, K.S_F] * 2 + obs[b, K.S_WF]


@njit(cache=True, inline="always")
def agent_signal(i, events, b):
    """1.0 if agent i's reward condition held in world b's last step, else 0.0 (reward = r_i * this)."""
    if i == 0:
        return 1.0 if events[b, K.E_PICKED_DIRT] > 0 else 0.0
    if i == 1:
        return 1.0 if events[b, K.E_ARRIVED_PLUG] > 0 else 0.0
    if i == 2:
        return 1.0 if events[b, K.E_LOST_SIGHT_OF_WALL] > 0 else 0.0
    if i == 3:
        return 1.0 if events[b, K.E_WALL_SAME_DIRECTION] > 0 else 0.0
    if i == 4:
        return 1.0 if events[b, K.E_MADE_ID] > 0 else 0.0
    if i == 5:
        return 1.0 if events[b, K.E_STRANGER_VISIBLE] > 0 else 0.0
    if i == 6:
        return 1.0 if events[b, K.E_FAMILY_HERE] == 0 else 0.0
    return 1.0 if events[b, K.E_PUT_OUT_FIRE] > 0 else 0.0


ALL_PRESENT = np.ones(N_AGENTS, dtype=np.bool_)
"""Every agent takes part (the arbiters' `present`, `wlcli.selection.arbiters`)."""


@njit(cache=True, inline="always")
def best_action(q, c, i, x):
    """argmax_a Q_i(x, a) of collection c (ties: lowest action) and its value."""
    return tables.best(q, c, Q_OFFSET[i] + x * N_ACTIONS, N_ACTIONS)


@njit(cache=True, inline="always")
def q_value(q, c, i, x, a):
    """Q_i(x, a) of collection c."""
    return q[c, Q_OFFSET[i] + x * N_ACTIONS + a]


@njit(cache=True, inline="always")
def q_update(q, c, i, x, a, reward, y, alpha, gamma):
    """Agent i's one-step Q update (`wlcli.agents.tables.update`, in the house robot's layout)."""
    tables.update(q, c, Q_OFFSET[i] + x * N_ACTIONS, a, reward, Q_OFFSET[i] + y * N_ACTIONS, alpha, gamma, N_ACTIONS)


def init_tables(r: np.ndarray, rngs: list[np.random.Generator], q_init: float, w_init: float):
    """Random starting tables for C collections with strengths r[C, 8], collection c from rngs[c].

    Q_i starts uniform in [0, q_init) times r_i, so a table learnt for strength r_i is r_i times
    the one learnt for strength 1 under the same behaviour (SPEC §6: tables start randomised;
    the scale is ours). W starts uniform in (-w_init, 0] (the paper's §5: zero or random negative).
    Returns q [C, Q_SIZE], w [C, W_SIZE] float64.
    """
    per_entry = np.repeat(np.arange(N_AGENTS), N_STATES * N_ACTIONS)
    q = np.stack([g.uniform(0.0, q_init, size=Q_SIZE) for g in rngs]) * r[:, per_entry]
    w = -np.stack([g.uniform(0.0, w_init, size=W_SIZE) for g in rngs])
    return q, w
