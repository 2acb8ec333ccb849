"""The nets' kernels, in single precision: stacks of small nets over a one-hot code of discrete components,
their values and Lin's backward replays (Q targets and W targets). Written once: the house robot's
full-space methods (`wlcli.families.fullspace`, over its 8 components) and a problem's nets (`q` and
hierarchical's switch, `wlcli.problems.core`, over its own components) call these.

Nets: a stack per collection c of M nets N -> H -> 1 (N one-hot input units), tanh (or relu) hidden units,
linear output, float32, laid out with the nets innermost so that the M nets of one collection are one
vector:

    W1[c, N, H, L]   b1[c, H, L]   w2[c, H, L]   b2[c, L]

A stack of M nets takes L = LANES * ceil(M / LANES) lanes (`lanes.LANES` = 8, one vector), the lanes past
M zero and unread. An input is given as its hot unit indices, one per component (the house's 8 of 57
units, a problem's one per component of its own): the same product as the one-hot vector times W1
without its zeros. The hot units lie in different components, so they are different rows.

Every sum is taken in one fixed order (a hidden unit: its bias, then the hot rows in input order; an
output: its bias, then the hidden units in order), every operation is a float32 IEEE operation (no fused
multiply-add, no fast-math, `tanh32` instead of the C library), and the vector loops run across nets,
never across the terms of a sum. So the same inputs give the same bits on any x86-64 CPU, whatever its
vector width (tests/test_fullspace_bits.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wlcli.agents.lanes import LANES, lane_dot, lane_errors, lane_rows_sum, lane_step
from wlcli.agents.tanh32 import tanh32

F32 = np.float32
ZERO, ONE = F32(0.0), F32(1.0)
LARGE = F32(1e12)


def hot32(fn):
    """A kernel of this module: cached, GIL released, no reference counting (it allocates nothing),
    and IEEE division without Python's zero check, which would keep LLVM from vectorising."""
    return njit(cache=True, nogil=True, _nrt=False, error_model="numpy")(fn)


def inline32(fn):
    return njit(cache=True, inline="always", error_model="numpy")(fn)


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
def q_replay_range(lo, hi, W1, b1, w2, b2, M, X, A, R, Y, sweeps, lr, G, relu, z, v, za, frozen, writes, status):
    """Collections lo..hi-1: `sweeps` backward passes over their experiences (x, a, r, y).

    Net A[c, t] moves toward R[c, t] + G[c, t] max_m net_m(Y[c, t]), last experience first, so
    Q(y) is updated before the Q(x) that led to it (Lin 1992, the paper's §3.2). One SGD step on
    0.5 err^2 an update. G[c, t] is experience t's discount: gamma, or 0 where its episode ended there
    (the house's never do). M of the L lanes are nets (L a multiple of LANES; the rest are never read).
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
                err = R[c, t] + G[c, t] * best - _forward_one(W1, b1, w2, b2, c, a, X[c, t], za[c], relu)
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


@njit(cache=True, error_model="numpy")
def net_values(W1, b1, w2, b2, cid, hot, relu, z, v, out):
    """out[b, m] = net m of collection cid[b] at hot[b], m < out.shape[1] (the values `wl watch` and
    the tests read)."""
    for b in range(hot.shape[0]):
        forward_all(W1, b1, w2, b2, cid[b], hot[b], z, v, relu)
        for m in range(out.shape[1]):
            out[b, m] = v[m]
