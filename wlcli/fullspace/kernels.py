"""Compiled inner loops of the full-space methods: the sequential replay chains and table helpers.

Backward replay (Lin 1992, the paper's §3.2) is one long chain of dependent updates: each
update's target reads the nets the previous update changed. A chain of 4.2 million single-sample
updates costs 140-370 us each as torch calls on this CPU (docs/neural.md), 10-25 minutes a run,
so on the CPU the chain runs here, in place on the very arrays that back the torch tensors
(`torch.from_numpy` shares memory). `wlcli.fullspace.nets` holds the torch reference of the
same arithmetic, used on other devices and tested equal to this one.

Nets: a stack per collection c of M nets 57 -> H -> 1, tanh (or relu) hidden units, linear output:
    W1t[c, 57, M, H], b1[c, m, H], w2[c, m, H], b2[c, m]
W1t is the first layer laid out by input unit (torch's W1[c, m, 57, H] transposed, copied in and
out by `nets.NetStack`), so that one hot input's row of all M nets is one contiguous block the
loops read and write as vectors. Inputs are given as the 8 hot unit indices of the one-hot code
(X[c, t, 8]), the same product as the 57-vector times W1 without the 49 zeros.

Every sum is taken in the same order as the plain reading (tests/test_replay_order.py keeps it:
bias first, then the hot rows in input order, then the hidden units in order), so the layout
changes the speed and not one bit of the weights.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wlcli.agents.collection import N_AGENTS, agent_signal, agent_state, best_action, q_update
from wlcli.fullspace.tanh import tanh
from wlcli.world import kernels as K

N_HOT = 8


@njit(cache=True, inline="always")
def _inputs(W1t, b1, c, i, X, t, z):
    """z[c, i, :] = b1 + the hot rows of net i's first layer at input X[c, t], added in input order."""
    H = W1t.shape[3]
    for j in range(H):
        z[c, i, j] = b1[c, i, j]
    for k in range(N_HOT):
        row = X[c, t, k]
        for j in range(H):
            z[c, i, j] += W1t[c, row, i, j]


@njit(cache=True, inline="always")
def _inputs_all(W1t, b1, c, X, t, z):
    """_inputs for every net at once: a hot row of all M nets is one contiguous block of W1t."""
    M, H = W1t.shape[2], W1t.shape[3]
    for i in range(M):
        for j in range(H):
            z[c, i, j] = b1[c, i, j]
    for k in range(N_HOT):
        row = X[c, t, k]
        for i in range(M):
            for j in range(H):
                z[c, i, j] += W1t[c, row, i, j]


@njit(cache=True, inline="always")
def _activate(z, c, lo, hi, relu):
    """z[c, lo:hi, :] from the hidden units' inputs to their values, in place.

    A pass of its own so that the loop vectorises (the tanh of `wlcli.fullspace.tanh` has no
    branch and no call); the output's ordered sum below could not be vectorised with it.
    """
    H = z.shape[2]
    zc = z[c].reshape(z.shape[1] * H)
    if relu:
        for f in range(lo * H, hi * H):
            zf = zc[f]
            zc[f] = zf if zf > 0.0 else 0.0  # not max(): -0.0 and nan give 0.0, as before
    else:
        for f in range(lo * H, hi * H):
            zc[f] = tanh(zc[f])


@njit(cache=True, inline="always")
def _output(z, w2, b2, c, i):
    """Net i's output from its hidden units z[c, i, :] (after `_activate`), summed in order."""
    v = b2[c, i]
    for j in range(z.shape[2]):
        v += w2[c, i, j] * z[c, i, j]
    return v


@njit(cache=True, inline="always")
def _gradient(z, b1, w2, b2, c, i, err, lr, relu, lg):
    """One gradient step on 0.5 * err^2 for net i's second layer and biases; lg[c, i, :] gets
    the step of every hot first-layer weight (lr times the hidden unit's gradient)."""
    for j in range(z.shape[2]):
        hj = z[c, i, j]
        slope = (1.0 if hj > 0.0 else 0.0) if relu else 1.0 - hj * hj
        g = err * w2[c, i, j] * slope
        w2[c, i, j] += lr * err * hj
        b1[c, i, j] += lr * g
        lg[c, i, j] = lr * g
    b2[c, i] += lr * err


@njit(cache=True, inline="always")
def _bad(err):
    return not math.isfinite(err) or abs(err) > 1e12


@K.hot
def q_replay_range(lo, hi, W1t, b1, w2, b2, X, A, R, Y, sweeps, lr, gamma, relu, z, lg, writes, status):
    """Collections lo..hi-1: `sweeps` backward passes over their experiences (x, a, r, y).

    Net A[c, t] moves toward R[c, t] + gamma max_m net_m(Y[c, t]), last experience first, so
    Q(y) is updated before the Q(x) that led to it. status[c] = -1, or the index of the first
    update (sweep * T + position) whose error was not finite; that collection then stops.
    """
    T = X.shape[1]
    M, H = W1t.shape[2], W1t.shape[3]
    for c in range(lo, hi):
        status[c] = -1
        for s in range(sweeps):
            for n in range(T):
                t = T - 1 - n
                _inputs_all(W1t, b1, c, Y, t, z)
                _activate(z, c, 0, M, relu)
                best = -np.inf
                for m in range(M):
                    v = _output(z, w2, b2, c, m)
                    if v > best:
                        best = v
                a = A[c, t]
                _inputs(W1t, b1, c, a, X, t, z)
                _activate(z, c, a, a + 1, relu)
                err = R[c, t] + gamma * best - _output(z, w2, b2, c, a)
                if _bad(err):
                    status[c] = s * T + n
                    break
                _gradient(z, b1, w2, b2, c, a, err, lr, relu, lg)
                for k in range(N_HOT):
                    row = X[c, t, k]
                    for j in range(H):
                        W1t[c, row, a, j] += lg[c, a, j]
                writes[c] += 1
            if status[c] >= 0:
                break
    return -1


@K.hot
def w_replay_range(lo, hi, W1t, b1, w2, b2, X, KW, D, sweeps, lr, relu, z, lg, writes, status):
    """Collections lo..hi-1: `sweeps` backward passes; every net i but the winner KW[c, t]
    moves toward D[c, t, i] at X[c, t] (W-learning with full space, the paper's §7).

    A net's target never reads another net, so all M nets step together at each experience:
    one pass over the 8 hot rows of W1t computes their inputs and one applies their steps. The
    winner's step is -0.0, which leaves every weight as it was, to the bit.
    """
    T = X.shape[1]
    M, H = W1t.shape[2], W1t.shape[3]
    for c in range(lo, hi):
        status[c] = -1
        for s in range(sweeps):
            for n in range(T):
                t = T - 1 - n
                kw = KW[c, t]
                _inputs_all(W1t, b1, c, X, t, z)
                _activate(z, c, 0, M, relu)  # the winner's too: one loop, and it is never read
                for i in range(M):
                    if i == kw:
                        for j in range(H):
                            lg[c, i, j] = -0.0
                        continue
                    err = D[c, t, i] - _output(z, w2, b2, c, i)
                    if _bad(err):
                        status[c] = s * T + n
                        break
                    _gradient(z, b1, w2, b2, c, i, err, lr, relu, lg)
                    writes[c] += 1
                if status[c] >= 0:
                    break
                for k in range(N_HOT):
                    row = X[c, t, k]
                    for i in range(M):
                        for j in range(H):
                            W1t[c, row, i, j] += lg[c, i, j]
            if status[c] >= 0:
                break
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


@njit(cache=True)
def w_targets(q, XS, YS, SIG, r, gamma, D):
    """D[c, t, i] = Q_i(x_i, a_i) - (r_i s_i + gamma max_b Q_i(y_i, b)): what agent i lost at step t."""
    C, T = XS.shape[0], XS.shape[1]
    for c in range(C):
        for t in range(T):
            for i in range(N_AGENTS):
                _, predicted = best_action(q, c, i, XS[c, t, i])
                _, nxt = best_action(q, c, i, YS[c, t, i])
                D[c, t, i] = predicted - (r[c, i] * SIG[c, t, i] + gamma * nxt)


@njit(cache=True, inline="always")
def full_index(obs, b):
    """Index of world b's full state x in 0..1,199,999 (mixed radix over the 8 components)."""
    x = 0
    for j in range(8):
        x = x * K.STATE_NVEC[j] + obs[b, j]
    return x


@njit(cache=True, inline="always")
def _row_best(table, c, base):
    """(argmax, max) over the 9 actions of table[c, base:base + 9] (ties: lowest action)."""
    best = 0
    value = table[c, base]
    for a in range(1, K.N_ACTIONS):
        if table[c, base + a] > value:
            value = table[c, base + a]
            best = a
    return best, value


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
            _, best = _row_best(table, b, full_index(obs, b) * A)
            k = x * A + a
            table[b, k] += alpha * (reward + gamma * best - table[b, k])
    return -1


@njit(cache=True)
def table_actions(table, cid, obs, out):
    """out[b] = argmax_a table[cid[b]][x_b, a] (ties: lowest action)."""
    for b in range(obs.shape[0]):
        out[b], _ = _row_best(table, cid[b], full_index(obs, b) * K.N_ACTIONS)


@K.hot
def wfull_collect_range(
    lo,
    hi,
    T,
    house_steps,
    world,
    q,
    r,
    alpha,
    gamma,
    winners,
    X,
    XS,
    YS,
    SIG,
    offsets,
):
    """`w-learning-full`'s remembered run: world b obeys winners[b, t] for T steps, a new house
    every house_steps; every agent keeps learning its table. Records the hot inputs X[b, t],
    the agents' states XS, next states YS and reward indicators SIG. Returns -1 or a failed world."""
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    for b in range(lo, hi):
        for t in range(T):
            if t > 0 and t % house_steps == 0:
                if not K.reset_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs):
                    return b
            for j in range(N_HOT):
                X[b, t, j] = obs[b, j] + offsets[j]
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
