"""Prints a digest of the full-space kernels' results on fixed inputs: tanh32 over a grid, a Q
replay, a W replay and the nets' values. tests/test_fullspace_bits.py runs it on this machine's
CPU and as code for a plain x86-64 (SSE2 only: no AVX, no FMA), and compares the digests."""

from __future__ import annotations

import hashlib

import numpy as np

from wlcli.agents.tanh32 import tanh32_array
from wlcli.families.fullspace.nets import NetStack, hot_indices
from wlcli.world.engine import STATE_NVEC


def digest() -> str:
    h = hashlib.sha256()
    x = np.linspace(-12, 12, 200_001).astype(np.float32)
    y = np.empty_like(x)
    tanh32_array(x, y)
    h.update(y.tobytes())
    rng = np.random.default_rng(0)
    C, T = 2, 500
    X, Y = (hot_indices(rng.integers(0, STATE_NVEC, (C, T, 8))) for _ in range(2))
    for activation in ("tanh", "relu"):
        q = NetStack.create(
            C, 9, 20, init=0.2, rngs=[np.random.default_rng(c) for c in range(C)], activation=activation
        )
        q.replay_q(X, rng.integers(0, 9, (C, T)), rng.normal(size=(C, T)), Y, sweeps=3, lr=0.01, gamma=0.6, threads=2)
        w = NetStack.create(
            C, 8, 20, init=0.2, rngs=[np.random.default_rng(9 + c) for c in range(C)], activation=activation
        )
        w.replay_w(X, rng.integers(0, 8, (C, T)), rng.normal(size=(C, T, 8)), sweeps=3, lr=0.01, threads=2)
        for nets in (q, w):
            for t in (nets.W1, nets.b1, nets.w2, nets.b2):
                h.update(t.numpy().tobytes())
            h.update(nets.values_hot(X[:, :50]).numpy().tobytes())
    return h.hexdigest()


if __name__ == "__main__":
    print(digest())
