"""Where a world step's time goes (docs/engine.md, fourth round): the step, and sensing alone.

    .venv/bin/python studies/speed/step_profile.py [--repeats 3]

One world of the default preset at B = 1 in compiled loops, on one core. `step` is a step with
uniform random actions (the `wl bench` world). `sense` is `sense_world` alone, at the state those
steps reached, with the animat put on a different free cell each call (so no call repeats the
last), less the same loop without the sensing. `greedy` is a step under a fire-first greedy
policy, whose world burns little, as a learnt policy's does. Medians and minima of the repeats,
ns a call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from wlcli.recipe import load_world
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch


@K.hot
def random_steps(steps, world, act_rng):
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    total = 0.0
    for _ in range(steps):
        total += K.step_world(
            0, K.rand_int(act_rng, 0, 9), w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr
        )
    return total


@K.hot
def greedy_steps(steps, world, act_rng):
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    total = 0.0
    for _ in range(steps):
        if obs[0, K.S_F] < 8:
            a = obs[0, K.S_F]
        elif obs[0, K.S_I] == 1 and obs[0, K.S_P] < 8:
            a = obs[0, K.S_P]
        elif obs[0, K.S_D] < 8:
            a = obs[0, K.S_D]
        else:
            a = K.rand_int(act_rng, 0, 9)
        total += K.step_world(0, a, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
    return total


@K.hot
def sense_calls(calls, world, cells, sense):
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    keep = w.ws[0, K.WS_ANIMAT]
    total = 0
    for i in range(calls):
        w.ws[0, K.WS_ANIMAT] = cells[(i * 7919) % cells.shape[0]]
        if sense:
            K.sense_world(0, w, prm, off_dr, off_dc, off_index, dir_code, obs)
            total += obs[0, K.S_D] + obs[0, K.S_F]
        else:
            total += w.ws[0, K.WS_ANIMAT] & 1
    w.ws[0, K.WS_ANIMAT] = keep
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    config = load_world("default").config
    batch = HouseBatch(config, batch=1, seed=3, threads=1)
    world, act = batch.worlds, np.array([12345], np.uint64)
    free = np.flatnonzero((batch.arrays.cells[0] & K.WALL) == 0).astype(np.int64)
    random_steps(1000, world, act), greedy_steps(10, world, act), sense_calls(10, world, free, True)
    sense_calls(10, world, free, False)
    rows: dict[str, list[float]] = {"step (random actions)": [], "sense": [], "step (fire-first greedy)": []}
    n = 1_000_000
    for _ in range(args.repeats):
        t = time.perf_counter()
        random_steps(n, world, act)
        rows["step (random actions)"].append((time.perf_counter() - t) / n)
        with_sense = without = 0.0
        for _j in range(100):
            random_steps(100, world, act)  # sense at states the random steps reach
            t = time.perf_counter()
            sense_calls(10_000, world, free, True)
            with_sense += time.perf_counter() - t
            t = time.perf_counter()
            sense_calls(10_000, world, free, False)
            without += time.perf_counter() - t
        rows["sense"].append((with_sense - without) / 1_000_000)
        t = time.perf_counter()
        greedy_steps(n, world, act)
        rows["step (fire-first greedy)"].append((time.perf_counter() - t) / n)
    for name, values in rows.items():
        ns = np.array(values) * 1e9
        print(f"{name:26s} median {np.median(ns):6.0f} ns   min {ns.min():6.0f} ns")


if __name__ == "__main__":
    main()
