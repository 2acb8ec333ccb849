"""The compiled replay kernels equal, to the bit, the plain reading of backward replay.

`wlcli.fullspace.kernels` lays the first layer out by input unit and steps all W nets together
(issue 11, speed). Speed work must not move a result, so here is the plain reading, one net at
a time on torch's own layout W1[c, m, 57, H], with the same order of every sum: the kernels
must give exactly its weights, update counts and failure positions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from wlcli.fullspace.nets import NetStack, hot_indices
from wlcli.world.engine import STATE_NVEC


@njit
def _value(W1, b1, w2, b2, c, m, X, t, h, relu):
    for j in range(W1.shape[3]):
        z = b1[c, m, j]
        for k in range(8):
            z += W1[c, m, X[c, t, k], j]
        h[j] = (z if z > 0.0 else 0.0) if relu else math.tanh(z)
    v = b2[c, m]
    for j in range(W1.shape[3]):
        v += w2[c, m, j] * h[j]
    return v


@njit
def _sgd(W1, b1, w2, b2, c, m, X, t, h, err, lr, relu):
    for j in range(W1.shape[3]):
        slope = (1.0 if h[j] > 0.0 else 0.0) if relu else 1.0 - h[j] * h[j]
        g = err * w2[c, m, j] * slope
        w2[c, m, j] += lr * err * h[j]
        b1[c, m, j] += lr * g
        for k in range(8):
            W1[c, m, X[c, t, k], j] += lr * g
    b2[c, m] += lr * err


@njit
def plain_q(W1, b1, w2, b2, X, A, R, Y, sweeps, lr, gamma, relu, writes, status):
    C, T, M = X.shape[0], X.shape[1], W1.shape[1]
    h = np.zeros(W1.shape[3])
    for c in range(C):
        status[c] = -1
        for s in range(sweeps):
            for n in range(T):
                t = T - 1 - n
                best = -np.inf
                for m in range(M):
                    best = max(best, _value(W1, b1, w2, b2, c, m, Y, t, h, relu))
                a = A[c, t]
                err = R[c, t] + gamma * best - _value(W1, b1, w2, b2, c, a, X, t, h, relu)
                if not math.isfinite(err) or abs(err) > 1e12:
                    status[c] = s * T + n
                    break
                _sgd(W1, b1, w2, b2, c, a, X, t, h, err, lr, relu)
                writes[c] += 1
            if status[c] >= 0:
                break


@njit
def plain_w(W1, b1, w2, b2, X, KW, D, sweeps, lr, relu, writes, status):
    C, T, M = X.shape[0], X.shape[1], W1.shape[1]
    h = np.zeros(W1.shape[3])
    for c in range(C):
        status[c] = -1
        for s in range(sweeps):
            for n in range(T):
                t = T - 1 - n
                for i in range(M):
                    if i == KW[c, t]:
                        continue
                    err = D[c, t, i] - _value(W1, b1, w2, b2, c, i, X, t, h, relu)
                    if not math.isfinite(err) or abs(err) > 1e12:
                        status[c] = s * T + n
                        break
                    _sgd(W1, b1, w2, b2, c, i, X, t, h, err, lr, relu)
                    writes[c] += 1
                if status[c] >= 0:
                    break
            if status[c] >= 0:
                break


def _pair(C, M, H, activation, seed):
    make = lambda: NetStack.create(C, M, H, 0.2, [np.random.default_rng(seed + c) for c in range(C)], activation)  # noqa: E731
    return make(), make()


def _plain_arrays(nets):
    return tuple(t.numpy() for t in (nets.W1, nets.b1, nets.w2, nets.b2))


def _same(a, b):
    return all(np.array_equal(x.numpy(), y.numpy()) for x, y in zip((a.W1, a.b1, a.w2, a.b2), (b.W1, b.b1, b.w2, b.b2)))


@pytest.mark.parametrize("activation", ["tanh", "relu"])
@pytest.mark.parametrize("H", [10, 20])
def test_q_replay_is_the_plain_reading_to_the_bit(activation, H):
    rng = np.random.default_rng(H)
    C, T = 3, 400
    X, Y = (hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8))) for _ in range(2))
    A, R = rng.integers(0, 9, (C, T)), rng.normal(size=(C, T))
    fast, plain = _pair(C, 9, H, activation, 7)
    writes, status = fast.replay_q(X, A, R, Y, 3, 0.01, 0.6, threads=2)
    w0, s0 = np.zeros(C, np.int64), np.full(C, -1, np.int64)
    plain_q(*_plain_arrays(plain), X, A, R, Y, 3, 0.01, 0.6, activation == "relu", w0, s0)
    assert _same(fast, plain)
    assert (writes == w0).all() and (writes == 3 * T).all() and (status == s0).all()


@pytest.mark.parametrize("activation", ["tanh", "relu"])
@pytest.mark.parametrize("H", [10, 20])
def test_w_replay_is_the_plain_reading_to_the_bit(activation, H):
    rng = np.random.default_rng(100 + H)
    C, T = 3, 400
    X = hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8)))
    KW, D = rng.integers(0, 8, (C, T)), rng.normal(size=(C, T, 8))
    fast, plain = _pair(C, 8, H, activation, 11)
    writes, status = fast.replay_w(X, KW, D, 3, 0.01, threads=2)
    w0, s0 = np.zeros(C, np.int64), np.full(C, -1, np.int64)
    plain_w(*_plain_arrays(plain), X, KW, D, 3, 0.01, activation == "relu", w0, s0)
    assert _same(fast, plain)
    assert (writes == w0).all() and (writes == 3 * T * 7).all() and (status == s0).all()


def test_a_diverging_replay_stops_where_the_plain_reading_does():
    rng = np.random.default_rng(5)
    C, T = 2, 300
    X = hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8)))
    KW, D = rng.integers(0, 8, (C, T)), rng.normal(size=(C, T, 8)) * 1e3
    D[1, 100, :] = np.nan  # collection 1 meets a bad target 200 steps into the first backward sweep
    fast, plain = _pair(C, 8, 10, "relu", 3)
    writes, status = fast.replay_w(X, KW, D, 2, 0.5)
    w0, s0 = np.zeros(C, np.int64), np.full(C, -1, np.int64)
    plain_w(*_plain_arrays(plain), X, KW, D, 2, 0.5, True, w0, s0)
    assert (status == s0).all() and status[1] >= 0
    assert (writes == w0).all()
