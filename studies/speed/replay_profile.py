"""Where a W replay step's time goes (docs/engine.md, fifth round): the whole step, and its parts alone.

    .venv/bin/python studies/speed/replay_profile.py [--repeats 5]

One collection of w-learning-full's recipe nets (8 W nets, 20 tanh units: 160 floats a layer, 20
vectors of 8) on one core, remembered steps with random hot units and targets. `step` is
`kernels.w_replay_range` per remembered step. The parts, each in a loop of its own over the same
inputs: `rows sum` (the first layer at the 8 hot rows, `lane_rows_sum`), `tanh` (tanh32 over the
160 values, in place, as the kernels take it), `outputs` (`lane_dot`: the 8 nets' outputs), `step
alone` (`lane_step`: the W step with the 8 rows' update, with a zero error so the weights stay
put). Medians and minima of the repeats, ns a call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from wlcli.families.fullspace import kernels as FK
from wlcli.agents.lanes import lane_dot, lane_rows_sum, lane_step
from wlcli.families.fullspace.nets import NetStack, hot_indices
from wlcli.world.engine import STATE_NVEC


@FK.hot32
def parts(which, W1, b1, w2, b2, X, z, v, e):
    """`which` of the step's parts, once per remembered step of collection 0."""
    HL = z.shape[0]
    total = np.float32(0.0)
    for t in range(X.shape[1]):
        if which == 0:
            lane_rows_sum(W1[0], b1[0], z, X[0, t], HL)
        elif which == 1:
            FK._activate(z, False)
        elif which == 2:
            lane_dot(w2[0].reshape(HL), z, b2[0], v, 0, HL // 8, 8)
        else:
            lane_step(z, w2[0].reshape(HL), b1[0].reshape(HL), e, W1[0], X[0, t], HL, 8, False)
        total += z[t % HL]
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    T = 30_000
    X = hot_indices(rng.integers(0, STATE_NVEC, (1, T, 8))).astype(np.uint8)
    KW, D = rng.integers(0, 8, (1, T)), rng.normal(scale=0.3, size=(1, T, 8))
    rows: dict[str, list[float]] = {"step": [], "rows sum": [], "tanh": [], "outputs": [], "step alone": []}
    for rep in range(args.repeats + 1):  # the first round compiles (or loads) the kernels: not counted
        nets = NetStack.create(1, 8, 20, init=0.1, rngs=[np.random.default_rng(rep)], activation="tanh")
        t = time.perf_counter()
        nets.replay_w(X, KW, D, sweeps=1, lr=0.002)
        whole = (time.perf_counter() - t) / T
        W1, b1, w2, b2 = (a.numpy() for a in (nets.W1, nets.b1, nets.w2, nets.b2))
        z, v = nets.scratch(1)
        z, v, e = z[0], v[0], np.zeros(8, np.float32)
        z[:] = rng.normal(size=z.size).astype(np.float32)
        times = []
        for which in range(4):
            t = time.perf_counter()
            parts(which, W1, b1, w2, b2, X, z, v, e)
            times.append((time.perf_counter() - t) / T)
        if rep:
            for name, value in zip(rows, [whole, *times]):
                rows[name].append(value)
    for name, values in rows.items():
        ns = np.array(values) * 1e9
        print(f"{name:12s} median {np.median(ns):6.0f} ns   min {ns.min():6.0f} ns")
    parts_sum = sum(np.median(rows[k]) for k in list(rows)[1:]) * 1e9
    print(f"{'parts, sum':12s} median {parts_sum:6.0f} ns")


if __name__ == "__main__":
    main()
