"""The compiled replay kernels equal, to the bit, the plain reading of backward replay.

`wlcli.families.fullspace.kernels` lays the nets out in lanes and steps all W nets of a collection as one
vector (issue 19, speed). Here is the plain reading, one net at a time, scalar, in float32 with
the same order of every sum and the same `tanh32`: the kernels must give exactly its weights,
update counts and failure positions. So a lane is a net, and vectorising across nets moves no bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from wlcli.agents.tanh32 import tanh32
from wlcli.families.fullspace.nets import NetStack, hot_indices
from wlcli.world.engine import STATE_NVEC

F32 = np.float32
ZERO, ONE, LARGE = F32(0.0), F32(1.0), F32(1e12)


@njit(error_model="numpy")
def _value(W1, b1, w2, b2, c, m, x, h, relu):
    """Net m of collection c at hot input x; h[j] its hidden units' values."""
    for j in range(W1.shape[2]):
        z = b1[c, j, m]
        for k in range(8):
            z += W1[c, x[k], j, m]
        h[j] = (z if z > ZERO else ZERO) if relu else tanh32(z)
    v = b2[c, m]
    for j in range(W1.shape[2]):
        v += w2[c, j, m] * h[j]
    return v


@njit(error_model="numpy")
def _sgd(W1, b1, w2, b2, c, m, x, h, step, relu):
    """One step of lr * err (`step`) for net m, as the kernels take it."""
    for j in range(W1.shape[2]):
        slope = (ONE if h[j] > ZERO else ZERO) if relu else ONE - h[j] * h[j]
        g = step * w2[c, j, m] * slope
        w2[c, j, m] += step * h[j]
        b1[c, j, m] += g
        for k in range(8):
            W1[c, x[k], j, m] += g
    b2[c, m] += step


@njit(error_model="numpy")
def plain_q(W1, b1, w2, b2, X, A, R, Y, sweeps, lr, gamma, relu, writes, status):
    C, T, M = X.shape[0], X.shape[1], W1.shape[3]
    h = np.zeros(W1.shape[2], np.float32)
    for c in range(C):
        status[c] = -1
        for s in range(sweeps):
            for n in range(T):
                t = T - 1 - n
                best = _value(W1, b1, w2, b2, c, 0, Y[c, t], h, relu)
                for m in range(1, M):
                    v = _value(W1, b1, w2, b2, c, m, Y[c, t], h, relu)
                    best = v if v > best else best
                a = A[c, t]
                err = R[c, t] + gamma * best - _value(W1, b1, w2, b2, c, a, X[c, t], h, relu)
                if not np.isfinite(err) or abs(err) > LARGE:
                    status[c] = s * T + n
                    break
                _sgd(W1, b1, w2, b2, c, a, X[c, t], h, lr * err, relu)
                writes[c] += 1
            if status[c] >= 0:
                break


@njit(error_model="numpy")
def plain_w(W1, b1, w2, b2, X, KW, D, sweeps, lr, relu, writes, status):
    C, T, M = X.shape[0], X.shape[1], W1.shape[3]
    h = np.zeros(W1.shape[2], np.float32)
    for c in range(C):
        status[c] = -1
        for s in range(sweeps):
            for n in range(T):
                t = T - 1 - n
                for i in range(M):  # a failure anywhere stops the collection before any step
                    e = D[c, t, i] - _value(W1, b1, w2, b2, c, i, X[c, t], h, relu)
                    if not abs(e) <= LARGE:
                        status[c] = s * T + n
                if status[c] >= 0:
                    break
                steps = np.zeros(M, np.float32)
                for i in range(M):  # every net's error from the weights before this experience
                    steps[i] = lr * (D[c, t, i] - _value(W1, b1, w2, b2, c, i, X[c, t], h, relu))
                for i in range(M):
                    if i == KW[c, t]:
                        continue
                    _value(W1, b1, w2, b2, c, i, X[c, t], h, relu)
                    _sgd(W1, b1, w2, b2, c, i, X[c, t], h, steps[i], relu)
                    writes[c] += 1
            if status[c] >= 0:
                break


def _pair(C, M, H, activation, seed):
    def make():
        return NetStack.create(
            C, M, H, init=0.2, rngs=[np.random.default_rng(seed + c) for c in range(C)], activation=activation
        )

    return make(), make()


def _arrays(nets):
    return tuple(t.numpy() for t in (nets.W1, nets.b1, nets.w2, nets.b2))


def _same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(_arrays(a), _arrays(b)))


@pytest.mark.parametrize("activation", ["tanh", "relu"])
@pytest.mark.parametrize("M, H", [(9, 10), (5, 20), (8, 20)])
def test_q_replay_is_the_plain_reading_to_the_bit(activation, M, H):
    rng = np.random.default_rng(H + M)
    C, T = 3, 300
    X, Y = (hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8))) for _ in range(2))
    A, R = rng.integers(0, M, (C, T)), rng.normal(size=(C, T)).astype(np.float32)
    fast, plain = _pair(C, M, H, activation, 7)
    writes, status = fast.replay_q(X, A, R, Y, sweeps=3, lr=0.01, gamma=0.6, threads=2)
    pw, ps = np.zeros(C, np.int64), np.full(C, -1, np.int64)
    plain_q(*_arrays(plain), X, A, R, Y, 3, F32(0.01), F32(0.6), activation == "relu", pw, ps)
    assert _same(fast, plain) and (writes == pw).all() and (status == ps).all()


@pytest.mark.parametrize("activation", ["tanh", "relu"])
@pytest.mark.parametrize("M, H", [(8, 10), (8, 20), (5, 20), (11, 10)])
def test_w_replay_is_the_plain_reading_to_the_bit(activation, M, H):
    # M = 8 and 5: one lane block of 8 (5 with unused lanes); 11: two blocks, E read at o % L
    rng = np.random.default_rng(H + M)
    C, T = 3, 400
    X = hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8))).astype(np.uint8)
    KW, D = rng.integers(0, M, (C, T)), rng.normal(size=(C, T, M)).astype(np.float32)
    fast, plain = _pair(C, M, H, activation, 3)
    writes, status = fast.replay_w(X, KW, D, sweeps=3, lr=0.01, threads=2)
    pw, ps = np.zeros(C, np.int64), np.full(C, -1, np.int64)
    plain_w(*_arrays(plain), X, KW, D, 3, F32(0.01), activation == "relu", pw, ps)
    assert _same(fast, plain) and (writes == pw).all() and (writes == 3 * T * (M - 1)).all() and (status == -1).all()


@pytest.mark.parametrize("activation, M", [("relu", 8), ("tanh", 8), ("relu", 11)])
def test_a_diverging_replay_stops_where_the_plain_reading_does(activation, M):
    rng = np.random.default_rng(0)
    C, T = 2, 200
    X = hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8)))
    KW, D = rng.integers(0, M, (C, T)), (rng.normal(size=(C, T, M)) * 1e3).astype(np.float32)
    fast, plain = _pair(C, M, 20, activation, 1)
    writes, status = fast.replay_w(X, KW, D, sweeps=2, lr=0.5 if activation == "relu" else 50.0)
    pw, ps = np.zeros(C, np.int64), np.full(C, -1, np.int64)
    plain_w(*_arrays(plain), X, KW, D, 2, F32(0.5 if activation == "relu" else 50.0), activation == "relu", pw, ps)
    assert (status >= 0).all() and (status == ps).all() and (writes == pw).all() and _same(fast, plain)


def test_sweeps_one_call_at_a_time_are_the_sweeps_of_one_call():
    rng = np.random.default_rng(3)
    C, T = 2, 300
    X = hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8))).astype(np.uint8)
    KW, D = rng.integers(0, 8, (C, T)), rng.normal(size=(C, T, 8)).astype(np.float32)
    once, stepped = _pair(C, 8, 20, "tanh", 5)
    writes, _ = once.replay_w(X, KW, D, sweeps=3, lr=0.01)
    total = sum(stepped.replay_w(X, KW, D, sweeps=1, lr=0.01)[0] for _ in range(3))
    assert _same(once, stepped) and (writes == total).all()
