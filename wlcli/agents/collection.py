"""The agents A_d, A_p, A_c, A_w, A_u, A_s, A_m, A_f (SPEC §5; the paper's §4 and §5.1).

Each agent i senses a subspace x_i of the state and learns Q_i(x_i, a) in a lookup table from
its own reward, r_i times an indicator. A collection's tables for a batch of C collections:

    q[C, Q_SIZE]   every agent's Q table, agent i at Q_OFFSET[i], laid out [x_i, a]
    w[C, W_SIZE]   every agent's W table (the W methods), agent i at W_OFFSET[i]
    r[C, N_AGENTS] the strengths r_i in (0, 1]

The agents are one layout (`HOUSE`, a `wlcli.agents.layout.Agents`: the components each senses, the
event each is rewarded for, where its tables lie), which the compiled loops take as an argument;
`agent_state` and `agent_signal` read that layout for the house's other compiled code. The tables'
arithmetic is `wlcli.agents.tables`', for every problem.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wlcli.agents import tables
from wlcli.agents.layout import layout, n_states, signal, sizes_of, state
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
_COMPONENTS = ("d", "i", "p", "w", "h", "c", "f", "w_f")  # the state x of SPEC §3, as obs[b] holds it
HOUSE = layout(
    senses=[[_COMPONENTS.index(c) for c in s] for s in SENSES],
    sizes=K.STATE_NVEC,
    event=[K.E_PICKED_DIRT, K.E_ARRIVED_PLUG, K.E_LOST_SIGHT_OF_WALL, K.E_WALL_SAME_DIRECTION, K.E_MADE_ID,
           K.E_STRANGER_VISIBLE, K.E_FAMILY_HERE, K.E_PUT_OUT_FIRE],
    on_zero=[False, False, False, False, False, False, True, False],
    n_actions=N_ACTIONS,
)  # fmt: skip
"""The house robot's agents as a `wlcli.agents.layout.Agents`: what the compiled loops take."""
WHOLE = layout([tuple(range(len(_COMPONENTS)))], K.STATE_NVEC, n_actions=N_ACTIONS)
"""The whole state x as one agent's (the full-space methods' index, 0..1,199,999)."""
N_STATES = n_states(HOUSE.senses, HOUSE.n_senses, HOUSE.sizes)  # [20, 10, 10, 10, 30, 30, 30, 20]
Q_OFFSET = HOUSE.q_off
W_OFFSET = HOUSE.w_off
Q_SIZE, W_SIZE = sizes_of(HOUSE, N_ACTIONS)  # 1440, 160

HIERARCHICAL_AGENTS = (0, 1, 5, 6, 7)
"""A_d, A_p, A_s, A_m, A_f: the five of Hierarchical Q-learning (the paper's §4), rewards 1/0."""


@njit(cache=True, inline="always")
def agent_state(i, obs, b):
    """Index of agent i's subspace state x_i in world b's state obs[b] (`layout.state` over HOUSE)."""
    return state(HOUSE, i, obs, b)


@njit(cache=True, inline="always")
def agent_signal(i, events, b):
    """1.0 if agent i's reward condition held in world b's last step, else 0.0 (reward = r_i * this)."""
    return signal(HOUSE, i, events, b)


ALL_PRESENT = HOUSE.present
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
