"""Compiled loops of the full-space methods, in single precision: the replay chains, acting in the
trials, scoring, and the full table.

Nets: a stack per collection c of M nets 57 -> H -> 1, tanh (or relu) hidden units, linear output,
float32, laid out with the nets innermost so that the M nets of one collection are one vector:

    W1[c, 57, H, M]   b1[c, H, M]   w2[c, H, M]   b2[c, M]

A stack of M nets takes L = LANES * ceil(M / LANES) lanes (`lanes.LANES` = 8, one vector), the
lanes past M zero and unread. An input is given as its 8 hot unit indices of the one-hot code
(hot[8]), the same product as the 57-vector times W1 without the 49 zeros. The 8 hot units lie
in 8 different components, so they are 8 different rows. The replays and `net_values` take any
number of hot units (one per component, each in its own rows): a problem's nets over its own
components run the same kernels (the house's 8 are written out, another number loops; the same
operations in the same order).

Every sum is taken in one fixed order (a hidden unit: its bias, then the hot rows in input
order; an output: its bias, then the hidden units in order), every operation is a float32 IEEE
operation (no fused multiply-add, no fast-math, `tanh32` instead of the C library), and the
vector loops run across nets, never across the terms of a sum. So the same inputs give the same
bits on any x86-64 CPU, whatever its vector width (tests/test_fullspace_bits.py checks a CPU
without AVX or FMA against this one). The torch code in `wlcli.families.fullspace.nets` does the same
arithmetic on other devices, equal to these loops within float32 rounding.
"""

from __future__ import annotations

import math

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
from wlcli.agents.layout import state
from wlcli.families.fullspace.lanes import LANES, lane_dot, lane_errors, lane_rows_sum, lane_step
from wlcli.families.fullspace.tanh32 import tanh32
from wlcli.families.loops import exploited_step
from wlcli.world import kernels as K

N_HOT = 8
F32 = np.float32
ZERO, ONE = F32(0.0), F32(1.0)
LARGE = F32(1e12)
HOT_OFFSETS = np.concatenate([[0], np.cumsum(K.STATE_NVEC)[:-1]]).astype(np.int64)
Q_NET, HIERARCHICAL, W_FULL, TABLE = 0, 1, 2, 3
"""What `exploit_range` and `trial_range` run: the action nets, the switch, the W nets, the table."""


def hot32(fn):
    """A kernel of this module: cached, GIL released, no reference counting (it allocates nothing),
    and IEEE division without Python's zero check, which would keep LLVM from vectorising."""
    return njit(cache=True, nogil=True, _nrt=False, error_model="numpy")(fn)


def inline32(fn):
    return njit(cache=True, inline="always", error_model="numpy")(fn)


@inline32
def _hot_of(obs, b, hot):
    """hot[k] = the k-th hot unit of world b's state."""
    for k in range(N_HOT):
        hot[k] = obs[b, k] + HOT_OFFSETS[k]


@inline32
def _activate(z, relu):
    """z from the hidden units' inputs to their values, in place (one flat, vectorised pass)."""
    if relu:
        for f in range(z.size):
            u = z[f]
            z[f] = u if u > ZERO else ZERO
    else:
        for f in range(z.size):
            z[f] = tanh32(z[f])


@inline32
def forward_all(W1, b1, w2, b2, c, hot, z, v, relu):
    """v[m] = net m's output at the input `hot`, for every lane m of collection c; z[H * L] keeps the
    hidden units' values (unit j of lane m at j * L + m)."""
    L = v.shape[0]
    HL = z.shape[0]
    lane_rows_sum(W1[c], b1[c], z, hot, HL)  # the bias, then the 8 hot rows in input order
    w2f = w2[c].reshape(HL)
    _activate(z, relu)
    for block in range(0, L, LANES):  # LANES outputs at once, each summed in unit order
        lane_dot(w2f, z, b2[c], v, block, HL // L, L)


@inline32
def _argmax(v, M):
    """The first index of the largest of v[:M] (ties: the lowest)."""
    best = 0
    for m in range(1, M):
        if v[m] > v[best]:
            best = m
    return best


@inline32
def _forward_one(W1, b1, w2, b2, c, a, hot, za, relu):
    """Net a of collection c at `hot`: its output; za[H] keeps its hidden units' values."""
    H = W1.shape[2]
    for j in range(H):
        za[j] = b1[c, j, a]
    for k in range(hot.shape[0]):
        row = hot[k]
        for j in range(H):
            za[j] += W1[c, row, j, a]
    _activate(za, relu)
    out = b2[c, a]
    for j in range(H):
        out += w2[c, j, a] * za[j]
    return out


@inline32
def _copy(dst, src):
    for i in range(src.shape[0]):
        dst[i] = src[i]


@inline32
def _bad(err):
    return not math.isfinite(err) or abs(err) > LARGE


@hot32
def q_replay_range(lo, hi, W1, b1, w2, b2, M, X, A, R, Y, sweeps, lr, gamma, relu, z, v, za, frozen, writes, status):
    """Collections lo..hi-1: `sweeps` backward passes over their experiences (x, a, r, y).

    Net A[c, t] moves toward R[c, t] + gamma max_m net_m(Y[c, t]), last experience first, so
    Q(y) is updated before the Q(x) that led to it (Lin 1992, the paper's §3.2). One SGD step on
    0.5 err^2 an update. M of the L lanes are nets (L a multiple of LANES; the rest are never read).
    status[c] = -1, or the index of the first update (sweep * T + position) whose error was not
    finite; that collection then stops. Scratch per collection: z[c, H * L], v[c, L], za[c, H].

    frozen = (W1t, b1t, w2t, b2t), arrays shaped as the nets, with `frozen_targets`: each sweep's
    targets come from the nets as they stood at the sweep's start (copied there), not as they are
    at each update (pass arrays with a first axis of 0 for the paper's live targets).
    """
    T = X.shape[1]
    H = W1.shape[2]
    W1t, b1t, w2t, b2t = frozen
    live = W1t.shape[0] == 0
    for c in range(lo, hi):
        status[c] = -1
        for s in range(sweeps):
            if not live:
                _copy(W1t[c].reshape(W1t[c].size), W1[c].reshape(W1[c].size))
                _copy(b1t[c].reshape(b1t[c].size), b1[c].reshape(b1[c].size))
                _copy(w2t[c].reshape(w2t[c].size), w2[c].reshape(w2[c].size))
                _copy(b2t[c], b2[c])
            for n in range(T):
                t = T - 1 - n
                if live:
                    forward_all(W1, b1, w2, b2, c, Y[c, t], z[c], v[c], relu)
                else:
                    forward_all(W1t, b1t, w2t, b2t, c, Y[c, t], z[c], v[c], relu)
                best = v[c, 0]
                for m in range(1, M):
                    best = v[c, m] if v[c, m] > best else best
                a = A[c, t]
                err = R[c, t] + gamma * best - _forward_one(W1, b1, w2, b2, c, a, X[c, t], za[c], relu)
                if _bad(err):
                    status[c] = s * T + n
                    break
                step = lr * err
                for j in range(H):
                    h = za[c, j]
                    slope = (ONE if h > ZERO else ZERO) if relu else ONE - h * h
                    g = step * w2[c, j, a] * slope
                    w2[c, j, a] += step * h
                    b1[c, j, a] += g
                    za[c, j] = g  # from here on, the step of every hot first-layer weight
                b2[c, a] += step
                for k in range(X.shape[2]):
                    row = X[c, t, k]
                    for j in range(H):
                        W1[c, row, j, a] += za[c, j]
                writes[c] += 1
            if status[c] >= 0:
                break
    return -1


@hot32
def w_replay_range(lo, hi, W1, b1, w2, b2, M, X, KW, D, sweeps, lr, relu, z, v, err, writes, status):
    """Collections lo..hi-1: `sweeps` backward passes; every net i but the winner KW[c, t] moves
    toward D[c, t, i] at X[c, t] (W-learning with full space, the paper's §7); D[c, t] has L columns.

    A W net's target never reads a net, so the nets step together, lane by lane: one pass over
    the 8 hot rows gives every net's inputs, one gives every net's step. The winner's error (and
    that of the lanes past M, which are no nets) is set to 0, so its step is 0 and its weights stay
    as they were. Scratch per collection: z[c, H * L], v[c, L], err[c, L].
    """
    T = X.shape[1]
    L = W1.shape[3]
    HL = W1.shape[2] * L
    for c in range(lo, hi):
        status[c] = -1
        zc, vc, ec = z[c], v[c], err[c]
        b1f, w2f = b1[c].reshape(HL), w2[c].reshape(HL)
        for s in range(sweeps):
            for n in range(T):
                t = T - 1 - n
                kw = KW[c, t]
                forward_all(W1, b1, w2, b2, c, X[c, t], zc, vc, relu)
                bad = False
                for block in range(0, L, LANES):  # ec = lr * (D - v), 0 for the winner and past M
                    bad |= lane_errors(D[c, t, block:], vc[block:], ec[block:], kw - block, M - block, lr, LARGE)
                if bad:
                    status[c] = s * T + n
                    break
                lane_step(zc, w2f, b1f, ec, W1[c], X[c, t], HL, L, relu)
                for m in range(L):
                    b2[c, m] += ec[m]
                writes[c] += M - 1
            if status[c] >= 0:
                break
    return -1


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


@njit(cache=True, error_model="numpy")
def net_values(W1, b1, w2, b2, cid, hot, relu, z, v, out):
    """out[b, m] = net m of collection cid[b] at hot[b], m < out.shape[1] (the values `wl watch` and
    the tests read)."""
    for b in range(hot.shape[0]):
        forward_all(W1, b1, w2, b2, cid[b], hot[b], z, v, relu)
        for m in range(out.shape[1]):
            out[b, m] = v[m]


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
