"""A collection's layout over a world of integer components and counted events: which components each
agent senses, which event rewards it, and where its tables lie (issue 36: the compiled loops take
their sizes from this, not from constants fixed to the house robot's eight agents).

    agents = layout(senses=[(0, 1), (2,)], sizes=STATE_NVEC, event=[E_PICKED_DIRT, E_ARRIVED_PLUG],
                    on_zero=[False, False])
    x_0 = state(agents, 0, obs, b)            # agent 0's subspace state in world b
    s_0 = signal(agents, 0, events, b)        # 1.0 where its reward condition held in the last step

Agent i's subspace state is the mixed-radix number of the components it senses, in the order given
(senses (d, i) with sizes (10, 2): d * 2 + i); its reward condition is "event e happened" (a count
above 0), or with `on_zero` "event e did not happen" (the house robot's A_m: no family member near).
Its Q table lies at q_off[i] in a collection's flat row, laid out [x_i, a], its W table at w_off[i]
(`wlcli.agents.tables`). `present` says which agents take part in the arbiters' competitions (a
crowd's subset, `wlcli.selection.arbiters`). The house robot's agents are one layout
(`wlcli.agents.collection.HOUSE`), a crowd of fire-fighters another (`wlcli.experiment.crowd`); the
compiled loops (`wlcli.families.loops`) run either.
"""

from __future__ import annotations

import math
from collections import namedtuple
from collections.abc import Sequence

import numpy as np
from numba import njit

Agents = namedtuple("Agents", "senses n_senses sizes strides event on_zero q_off w_off present")
"""senses [n, most senses] (padded with component 0), n_senses [n], sizes [components] (each
component's number of values), strides [n, most senses] (each sensed component's place value in the
agent's state, 0 in the padding), event [n], on_zero [n] (bool), q_off [n], w_off [n], present [n]
(bool): see the module."""


def layout(
    senses: Sequence[Sequence[int]],
    sizes: Sequence[int],
    event: Sequence[int] | None = None,
    on_zero: Sequence[bool] | None = None,
    *,
    n_actions: int,
    present: Sequence[bool] | None = None,
) -> Agents:
    """The layout of n agents, agent i sensing the components senses[i] (of sizes `sizes`), rewarded
    for event[i] (its absence where on_zero[i]), its Q table n_states_i x n_actions after agent i-1's.
    Without events (a problem's agents, rewarded by its own functions or kernels) event is -1 for
    every agent, and `signal` is not for them."""
    n = len(senses)
    event = [-1] * n if event is None else event
    on_zero = [False] * n if on_zero is None else on_zero
    if n < 1 or len(event) != n or len(on_zero) != n or min(len(s) for s in senses) < 1:
        raise ValueError(f"a layout needs n >= 1 agents, each sensing a component, with an event each; got {n}")
    sizes = np.asarray(sizes, np.int64)
    n_senses = np.array([len(s) for s in senses], np.int64)
    padded = np.zeros((n, int(n_senses.max())), np.int64)
    for i, s in enumerate(senses):
        padded[i, : len(s)] = s
    states = n_states(padded, n_senses, sizes)
    q_off, w_off = offsets(states, n_actions)
    strides = np.zeros_like(padded)
    for i, k in enumerate(n_senses):
        for s in range(k):  # Python's integers: a place value too large for int64 is an OverflowError
            strides[i, s] = math.prod(int(v) for v in sizes[padded[i, s + 1 : k]])
    return Agents(
        senses=padded,
        n_senses=n_senses,
        sizes=sizes,
        strides=strides,
        event=np.asarray(event, np.int64),
        on_zero=np.asarray(on_zero, np.bool_),
        q_off=q_off,
        w_off=w_off,
        present=np.ones(n, np.bool_) if present is None else np.asarray(present, np.bool_),
    )


def offsets(states: np.ndarray, n_actions: int) -> tuple[np.ndarray, np.ndarray]:
    """(q_off, w_off): where each agent's Q table (states_i x n_actions) and W table (states_i) start in a
    collection's flat rows, agent after agent. Every layout's offsets, the house's, a crowd's and a
    problem's, are these."""
    states = np.asarray(states, np.int64)
    return (
        np.concatenate([[0], np.cumsum(states * n_actions)[:-1]]).astype(np.int64),
        np.concatenate([[0], np.cumsum(states)[:-1]]).astype(np.int64),
    )


def n_states(senses: np.ndarray, n_senses: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Each agent's number of subspace states: the product of the sizes of the components it senses."""
    return np.array([math.prod(int(v) for v in sizes[senses[i, :k]]) for i, k in enumerate(n_senses)], np.int64)


def sizes_of(agents: Agents, n_actions: int) -> tuple[int, int]:
    """(Q entries, W entries) of one collection of this layout."""
    states = n_states(agents.senses, agents.n_senses, agents.sizes)
    return int(states.sum() * n_actions), int(states.sum())


def places(agents: Agents) -> tuple[tuple[tuple[int, int], ...], ...]:
    """Each agent's (component, place value) pairs as Python integers, read once from the layout: what
    `state` sums, for a Python loop (`states_of`)."""
    pairs = zip(agents.senses.tolist(), agents.strides.tolist(), agents.n_senses.tolist(), strict=True)
    return tuple(tuple(zip(senses[:k], strides[:k], strict=True)) for senses, strides, k in pairs)


def states_of(place_values: tuple[tuple[tuple[int, int], ...], ...], x) -> list[int]:
    """Every agent's subspace state for one observation's components x, from `places(agents)`: what
    `state` gives each agent, a step of the Python loops at a time (plain integers: a numpy call per
    step would cost the Python driver about a third of its speed)."""
    out = []
    for pairs in place_values:  # plain loops: faster than sum() over a comprehension at these sizes
        v = 0
        for j, s in pairs:
            v += x[j] * s
        out.append(v)
    return out


def flat(tables: Sequence[np.ndarray]) -> np.ndarray:
    """The agents' tables (one array each, agent after agent) as one row [1, total], copied: the row
    q_off and w_off point into."""
    return np.concatenate([np.asarray(t).ravel() for t in tables])[None, :].copy()


@njit(cache=True, inline="always")
def state(agents, i, obs, b):
    """Agent i's subspace state in world b's components obs[b]: mixed radix over the ones it senses
    (the sum of each sensed value times its place value; the padding adds 0)."""
    v = 0
    for s in range(agents.senses.shape[1]):
        v += obs[b, agents.senses[i, s]] * agents.strides[i, s]
    return v


@njit(cache=True, inline="always")
def signal(agents, i, events, b):
    """1.0 if agent i's reward condition held in world b's last step (events[b]), else 0.0."""
    happened = events[b, agents.event[i]] > 0
    return 1.0 if happened != agents.on_zero[i] else 0.0
