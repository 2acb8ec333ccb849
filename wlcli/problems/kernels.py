"""Compiled loops of `wlcli.problems`: q's backward replay over its nets (a trial's thousands of small
sequential updates, too slow as numpy calls one at a time), and w-learning-full's replay of its W.
The nets are `core._Nets`'s arrays."""

from __future__ import annotations

import numpy as np
from numba import njit

from wlcli.agents import tables


@njit(cache=True)
def _value(w1, b1, w2, b2, hot, a):
    """Output a's value at the one-hot inputs `hot`; its hidden units are left in the scratch of the caller."""
    hidden = w1.shape[1]
    v = b2[a]
    for u in range(hidden):
        z = b1[a, u]
        for j in range(hot.size):
            z += w1[a, u, hot[j]]
        v += w2[a, u] * np.tanh(z)
    return v


@njit(cache=True)
def replay(w1, b1, w2, b2, offsets, xs, actions, rewards, ys, conts, sweeps, lr):
    """`sweeps` backward passes over one trial: each remembered step, last first, moves its action's net
    toward reward + cont * max_b Q(y, b), the target from the nets as they stand (Lin's backward replay).
    Returns False if a weight stopped being finite."""
    n_out, hidden = w1.shape[0], w1.shape[1]
    T, C = xs.shape
    hot = np.empty(C, np.int64)
    h = np.empty(hidden)
    for _ in range(sweeps):
        for t in range(T - 1, -1, -1):
            target = rewards[t]
            if conts[t] != 0.0:
                for j in range(C):
                    hot[j] = offsets[j] + ys[t, j]
                best = -np.inf
                for b in range(n_out):
                    v = _value(w1, b1, w2, b2, hot, b)
                    if v > best:
                        best = v
                target += conts[t] * best
            a = actions[t]
            for j in range(C):
                hot[j] = offsets[j] + xs[t, j]
            out = b2[a]
            for u in range(hidden):
                z = b1[a, u]
                for j in range(C):
                    z += w1[a, u, hot[j]]
                h[u] = np.tanh(z)
                out += w2[a, u] * h[u]
            err = out - target
            for u in range(hidden):
                dh = err * w2[a, u] * (1.0 - h[u] * h[u])
                w2[a, u] -= lr * err * h[u]
                for j in range(C):
                    w1[a, u, hot[j]] -= lr * dh
                b1[a, u] -= lr * dh
            b2[a] -= lr * err
            if not np.isfinite(b2[a]):
                return False
    return True


@njit(cache=True)
def values(w1, b1, w2, b2, offsets, x):
    """Every output's value at components x."""
    n_out = w1.shape[0]
    hot = np.empty(x.size, np.int64)
    for j in range(x.size):
        hot[j] = offsets[j] + x[j]
    out = np.empty(n_out)
    for b in range(n_out):
        out[b] = _value(w1, b1, w2, b2, hot, b)
    return out


@njit(cache=True)
def w_full_replay(q, q_off, n_actions, w, fx, winners, xs, ys, signals, conts, r, beta, sweeps):
    """W-learning over the whole observation (the paper's §7): `sweeps` backward passes over the
    remembered steps, each loser's W_i(x) (x the whole observation, fx[t]) moved toward what it lost
    (`tables.loss`, with the agents' tables as they ended); w is [agents, states]."""
    n = xs.shape[1]
    for _ in range(sweeps):
        for t in range(fx.shape[0] - 1, -1, -1):
            for i in range(n):
                if i != winners[t]:
                    lost = tables.loss(
                        q, 0, q_off[i] + xs[t, i] * n_actions, r[i] * signals[t, i], q_off[i] + ys[t, i] * n_actions,
                        conts[t], n_actions,
                    )  # fmt: skip
                    w[i, fx[t]] += beta * (lost - w[i, fx[t]])
