"""Compiled loops of the house robot's full-space methods, in single precision: acting in the trials,
the targets, scoring, and the full table. The nets themselves (their values, Lin's backward replays)
are `wlcli.agents.nets`, written once for the house and every problem, and re-exported here; their
layout and arithmetic are described there. The house's nets are 57 -> H -> 1 over its 8 components
(hot[8], `_hot_of`): W1[c, 57, H, L].

The torch code in `wlcli.families.fullspace.nets` does the same arithmetic on other devices, equal to
these loops within float32 rounding.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wlcli.agents import tables
from wlcli.agents.collection import (
    N_ACTIONS,
    N_AGENTS,
    Q_OFFSET,
    WHOLE,
    agent_signal,
    agent_state,
    best_action,
    q_update,
)
from wlcli.agents.lanes import LANES  # noqa: F401  (re-exported: NetStack's lanes)
from wlcli.agents.layout import state
from wlcli.agents.nets import (  # noqa: F401  (re-exported: the nets' kernels, written once for every problem)
    F32,
    LARGE,
    ONE,
    ZERO,
    _activate,
    _argmax,
    _forward_one,
    forward_all,
    hot32,
    inline32,
    net_values,
    q_replay_range,
    w_replay_range,
)
from wlcli.families.loops import exploited_step
from wlcli.world import kernels as K

N_HOT = 8
HOT_OFFSETS = np.concatenate([[0], np.cumsum(K.STATE_NVEC)[:-1]]).astype(np.int64)
Q_NET, HIERARCHICAL, W_FULL, TABLE = 0, 1, 2, 3
"""What `exploit_range` and `trial_range` run: the action nets, the switch, the W nets, the table."""


@inline32
def _hot_of(obs, b, hot):
    """hot[k] = the k-th hot unit of world b's state."""
    for k in range(N_HOT):
        hot[k] = obs[b, k] + HOT_OFFSETS[k]


@hot32
def trial_range(
    lo, hi, kind, T, world, W1, b1, w2, b2, M, relu, explore, randoms, q, agents, alpha, gamma, scratch, memory
):
    """One trial of `q` (kind Q_NET) or of the hierarchical switch (HIERARCHICAL) for collections
    lo..hi-1, collection b in world b: T interactions, remembered.

    At each step the nets choose greedily (ties: the lowest), or randoms[b, t] where explore[b, t];
    the switch's choice i obeys agent agents[i], whose table gives the action. The hierarchical
    agents keep learning their tables (rewards 1/0) from every step. Remembers memory = (X, A, R,
    Y): hot inputs before and after, the choice (action or agent index), the global reward.
    """
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    X, A, R, Y = memory
    z, v, xs, ys = scratch
    hierarchical = kind == HIERARCHICAL
    for b in range(lo, hi):
        for t in range(T):
            _hot_of(obs, b, X[b, t])
            if explore[b, t]:
                choice = randoms[b, t]
            else:
                forward_all(W1, b1, w2, b2, b, X[b, t], z[b], v[b], relu)
                choice = _argmax(v[b], M)
            action = choice
            if hierarchical:
                for i in range(N_AGENTS):
                    xs[b, i] = agent_state(i, obs, b)
                agent = agents[choice]
                action, _ = best_action(q, b, agent, xs[b, agent])
            reward = K.step_world(b, action, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
            if hierarchical:
                for i in range(N_AGENTS):
                    ys[b, i] = agent_state(i, obs, b)
                    s = agent_signal(i, events, b)
                    q_update(q, b, i, xs[b, i], action, 1.0 * s, ys[b, i], alpha, gamma)
            A[b, t] = choice
            R[b, t] = reward
            _hot_of(obs, b, Y[b, t])
    return -1


@hot32
def exploit_range(lo, hi, kind, steps, world, W1, b1, w2, b2, M, relu, table, q, agents, cid, scratch, scores):
    """Worlds lo..hi-1 run collection cid[b], greedily and learning nothing, for steps[b] steps:
    the action nets (Q_NET), the switch obeying agents[i] (HIERARCHICAL), the W nets' winner
    (W_FULL) or the full table (TABLE). `scores` as the tabular `exploit_range` fills them.
    """
    obs = world[6]
    z, v, xs, hot = scratch
    for b in range(lo, hi):
        c = cid[b]
        prev = -2
        total = 0.0
        for t in range(steps[b]):
            k = -1
            if kind == TABLE:
                action, _ = tables.best(table, c, full_index(obs, b) * K.N_ACTIONS, K.N_ACTIONS)
            else:
                _hot_of(obs, b, hot[b])
                forward_all(W1, b1, w2, b2, c, hot[b], z[b], v[b], relu)
                pick = _argmax(v[b], M)
                action = pick
                if kind != Q_NET:
                    k = agents[pick]
                    action, _ = best_action(q, c, k, agent_state(k, obs, b))
            total += exploited_step(b, t, k, prev, action, world, scores)
            prev = k
        scores.totals[b] = total
    return -1


@njit(cache=True)
def agent_states(obs, xs):
    """xs[b, i] = agent i's subspace state in world b."""
    for b in range(obs.shape[0]):
        for i in range(N_AGENTS):
            xs[b, i] = agent_state(i, obs, b)


@njit(cache=True)
def agent_actions(q, cid, xs, out):
    """out[b, i] = argmax_a Q_i(x_i, a) of collection cid[b] (ties: lowest action)."""
    for b in range(xs.shape[0]):
        for i in range(N_AGENTS):
            a, _ = best_action(q, cid[b], i, xs[b, i])
            out[b, i] = a


@njit(cache=True)
def agents_learn(q, xs, obs, events, actions, r, alpha, gamma, ys, signals):
    """Every agent of collection b (world b) updates Q_i(x_i, action) from the step just made.

    Fills ys[b, i] (the new subspace states) and signals[b, i] (the reward indicators).
    """
    for b in range(xs.shape[0]):
        for i in range(N_AGENTS):
            ys[b, i] = agent_state(i, obs, b)
            signals[b, i] = agent_signal(i, events, b)
            q_update(q, b, i, xs[b, i], actions[b], r[b, i] * signals[b, i], ys[b, i], alpha, gamma)


@K.hot
def w_targets_range(lo, hi, q, XS, YS, SIG, r, gamma, D):
    """D[c, t, i] = Q_i(x_i, a_i) - (r_i s_i + gamma max_b Q_i(y_i, b)): what agent i lost at step t,
    for collections lo..hi-1 (computed in float64, stored in D's type)."""
    T = XS.shape[1]
    for c in range(lo, hi):
        for t in range(T):
            for i in range(N_AGENTS):
                base, next_base = Q_OFFSET[i] + XS[c, t, i] * N_ACTIONS, Q_OFFSET[i] + YS[c, t, i] * N_ACTIONS
                D[c, t, i] = tables.loss(q, c, base, r[c, i] * SIG[c, t, i], next_base, gamma, N_ACTIONS)
    return -1


@njit(cache=True, inline="always")
def full_index(obs, b):
    """Index of world b's full state x in 0..1,199,999 (mixed radix over the 8 components: `WHOLE`)."""
    return state(WHOLE, 0, obs, b)


@K.hot
def table_learn_range(lo, hi, steps, house_steps, world, table, alpha, gamma, rng):
    """`q-table`: world b learns table[b] (full state x action) by one-step Q-learning on the
    global reward, for `steps` steps of uniform random actions, a new house every house_steps."""
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    A = K.N_ACTIONS
    for b in range(lo, hi):
        for t in range(steps):
            if t > 0 and t % house_steps == 0:
                if not K.reset_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs):
                    return b
            x = full_index(obs, b)
            a = K.rand_int(rng, b, A)
            reward = K.step_world(b, a, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
            tables.update(table, b, x * A, a, reward, full_index(obs, b) * A, alpha, gamma, A)
    return -1


@njit(cache=True)
def table_actions(table, cid, obs, out):
    """out[b] = argmax_a table[cid[b]][x_b, a] (ties: lowest action)."""
    for b in range(obs.shape[0]):
        out[b], _ = tables.best(table, cid[b], full_index(obs, b) * K.N_ACTIONS, K.N_ACTIONS)


@K.hot
def wfull_collect_range(lo, hi, T, house_steps, world, q, r, alpha, gamma, winners, X, XS, YS, SIG):
    """`w-learning-full`'s remembered run: world b obeys winners[b, t] for T steps, a new house
    every house_steps; every agent keeps learning its table. Records the hot inputs X[b, t],
    the agents' states XS, next states YS and reward indicators SIG. Returns -1 or a failed world."""
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    for b in range(lo, hi):
        for t in range(T):
            if t > 0 and t % house_steps == 0:
                if not K.reset_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs):
                    return b
            _hot_of(obs, b, X[b, t])
            for i in range(N_AGENTS):
                XS[b, t, i] = agent_state(i, obs, b)
            k = winners[b, t]
            action, _ = best_action(q, b, k, XS[b, t, k])
            K.step_world(b, action, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
            for i in range(N_AGENTS):
                y = agent_state(i, obs, b)
                s = agent_signal(i, events, b)
                YS[b, t, i] = y
                SIG[b, t, i] = s
                q_update(q, b, i, XS[b, t, i], action, r[b, i] * s, y, alpha, gamma)
    return -1
