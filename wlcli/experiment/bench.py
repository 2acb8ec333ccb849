"""Throughput benchmarks: world-steps per second, as `wl bench` prints them.

Figures are medians over repeats on fresh worlds (a long random walk fills the house with dirt
and makes sensing cheaper, so every repeat starts from new houses).
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass

import numpy as np

from wlcli.config import WorldConfig
from wlcli.world.engine import N_ACTIONS, HouseBatch

DEFAULT_BATCHES = (1, 64, 1024)


@dataclass
class BenchRow:
    """One measurement: `steps_per_s` world-steps per second at batch size `batch`.

    `loop_steps_per_s`: the same worlds stepped inside one compiled loop (`HouseBatch.run_random`),
    with no Python between steps: what the learning loops build on."""

    batch: int
    steps_per_s: float
    threads: int
    repeats: int
    loop_steps_per_s: float = 0.0


def _steps_for(batch: int, budget: int) -> int:
    """Time steps per repeat so each repeat does about `budget` world-steps."""
    return max(50, budget // batch)


def bench_world(
    batches: tuple[int, ...] = DEFAULT_BATCHES,
    budget: int = 200_000,
    repeats: int = 5,
    *,
    seed: int = 0,
    config: WorldConfig | None = None,
    threads: int | None = None,
) -> list[BenchRow]:
    """World-steps/s of `HouseBatch.step` with uniform random actions, sensing and rewards included.

    Each repeat builds fresh houses (not timed), then times `steps` calls of `step`, each with
    a new actions array [B] drawn beforehand. Returns one row per batch size. `threads`: the
    threads that step a batch (default: the engine's own choice for its size).
    """
    config = config or WorldConfig()
    rng = np.random.default_rng(seed)
    rows = []
    for batch in batches:
        steps = _steps_for(batch, budget)
        world = HouseBatch(config, batch=batch, seed=seed, threads=threads)
        world.step(np.zeros(batch, np.int64))  # compile or load the kernels outside the timing
        rates = []
        for r in range(repeats):
            world = HouseBatch(config, batch=batch, seed=seed + 1 + r, threads=threads)
            actions = rng.integers(0, N_ACTIONS, size=(steps, batch))
            start = time.perf_counter()
            for t in range(steps):
                world.step(actions[t])
            rates.append(steps * batch / (time.perf_counter() - start))
        loop = []
        world.run_random(2)  # compile or load outside the timing
        for r in range(repeats):
            world = HouseBatch(config, batch=batch, seed=seed + 1 + r, threads=threads)
            start = time.perf_counter()
            world.run_random(steps, seed=r)
            loop.append(steps * batch / (time.perf_counter() - start))
        rows.append(BenchRow(batch, statistics.median(rates), len(world.ranges), repeats, statistics.median(loop)))
    return rows


@dataclass
class HouseRow:
    """Houses drawn and checked per second: layout, connectivity, door distances, sight tables."""

    batch: int
    houses_per_s: float
    threads: int


def bench_houses(batch: int = 1800, repeats: int = 5, seed: int = 0, config: WorldConfig | None = None) -> HouseRow:
    """Houses of `HouseBatch(config, batch)` per second, drawn on every core (`house_threads`):
    what a search pays per generation for its fitness houses (60 collections x 30 houses)."""
    config = config or WorldConfig()
    HouseBatch(config, batch=2, seed=seed, threads=1)  # compile or load the kernels outside the timing
    rates = []
    for r in range(repeats):
        start = time.perf_counter()
        houses = HouseBatch(config, batch=batch, seed=seed + 1 + r, threads=1)
        rates.append(batch / (time.perf_counter() - start))
    return HouseRow(batch, statistics.median(rates), houses.house_threads)


def machine() -> dict:
    """What the figures were measured on."""
    return {
        "cpus": os.cpu_count(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


METHOD_ROWS = ("wq", "negotiated", "w-learning")


@dataclass
class MethodRow:
    """World-steps/s of a method's learning loop at batch `batch` (one collection per world)."""

    method: str
    batch: int
    steps_per_s: float


def bench_methods(
    methods: tuple[str, ...] = METHOD_ROWS, batch: int = 1024, steps: int = 5000, repeats: int = 3, seed: int = 0
) -> list[MethodRow]:
    """Learning-loop throughput: `batch` collections learn at once, Q phase and (W methods) W phase."""
    from wlcli.experiment.collection import LearnConfig, learn
    from wlcli.selection.registry import get_method

    config = WorldConfig()
    rows = []
    for name in methods:
        m = get_method(name)
        learning = LearnConfig(q_steps=steps, w_steps=steps, house_steps=10 * steps)
        r = np.full((batch, 8), 0.5)
        learn(m, r[:2], config, LearnConfig(q_steps=10, w_steps=10), seed)  # compile outside the timing
        rates = []
        for rep in range(repeats):
            start = time.perf_counter()
            out = learn(m, r, config, learning, seed + 1 + rep)
            rates.append(out.counts[:, [0, 2]].sum() / (time.perf_counter() - start))
        rows.append(MethodRow(name, batch, statistics.median(rates)))
    return rows


@dataclass
class ReplayRow:
    chain: str  # "q": q's 9 action nets; "w": w-learning-full's 8 W nets
    impl: str
    hidden: int
    activation: str
    updates_per_s: float


REPLAY_CASES = (
    # chain, implementation, hidden units, activation, sweeps, experiences
    ("q", "compiled (cpu)", 10, "relu", 10, 1400),  # the paper's nets (§3.2), as issue 4 measured them
    ("w", "compiled (cpu)", 20, "tanh", 2, 30_000),  # w-learning-full's tuned nets (its recipe's [learn])
    ("q", "torch reference", 10, "relu", 1, 200),
)


def bench_replay(repeats: int = 3, seed: int = 0, cases=REPLAY_CASES) -> list[ReplayRow]:
    """Backward-replay throughput in single-sample updates per second: q's chain of 9 action nets
    and w-learning-full's chain of 8 W nets (docs/neural.md), compiled as the CPU runs them, and
    q's chain in the torch reference other devices use."""
    from wlcli.families.fullspace.nets import NetStack, hot_indices
    from wlcli.world.engine import STATE_NVEC

    rng = np.random.default_rng(seed)
    rows = []
    for chain, impl, hidden, activation, sweeps, T in cases:
        X, Y = (hot_indices(rng.integers(0, STATE_NVEC, (1, T, 8))) for _ in range(2))
        A, R = rng.integers(0, 9, (1, T)), rng.normal(size=(1, T))
        KW, D = rng.integers(0, 8, (1, T)), rng.normal(scale=0.3, size=(1, T, 8))
        M = 9 if chain == "q" else 8
        rates = []
        for rep in range(repeats + 1):  # the first run compiles (or loads) the kernel: not counted
            nets = NetStack.create(1, M, hidden, init=0.1, rngs=[np.random.default_rng(rep)], activation=activation)
            n = sweeps if rep else 1
            start = time.perf_counter()
            if chain == "w":
                writes, _ = nets.replay_w(X, KW, D, sweeps=n, lr=0.002)
            elif impl.startswith("compiled"):
                writes, _ = nets.replay_q(X, A, R, Y, sweeps=n, lr=0.005, gamma=0.6)
            else:
                writes, _ = nets._replay_q_torch(
                    X, A, R, Y, sweeps=n, lr=0.005, gamma=0.6, writes=np.zeros(1, np.int64), status=np.full(1, -1)
                )
            if rep:
                rates.append(float(writes[0]) / (time.perf_counter() - start))
        rows.append(ReplayRow(chain, impl, hidden, activation, statistics.median(rates)))
    return rows


@dataclass
class GenerationRow:
    method: str
    population: int
    seconds: float
    stages: dict


def bench_generation(recipe: str, population: int = 60, seed: int = 0) -> GenerationRow:
    """Wall time of one search generation at the paper's scale: learning and fitness of
    `population` collections with the recipe's [learn] and [search] settings, as `wl evolve` runs
    them (in process). The seconds of each stage (docs/engine.md) come beside it, whether or not
    WL_PROFILE is set; the first call compiles (or loads) every kernel and is not counted.
    """
    from dataclasses import replace

    from wlcli import timing
    from wlcli.experiment.evolve import Executor, GAConfig, initial_state
    from wlcli.experiment.plan import resolve

    plan = resolve(None, recipe=recipe, seed=seed, scale="paper")
    ga = GAConfig(**{**(plan.recipe.search if plan.recipe else {}), "population": population})
    state = initial_state(plan.method.name, seed, ga, world=plan.world, learning=plan.learn, protocol=plan.protocol)
    warm = replace(plan.learn, q_steps=100, wfull_steps=50, wfull_sweeps=1, trials=1, trial_steps=50)
    warm_state = initial_state(
        plan.method.name,
        seed,
        replace(ga, population=ga.elites + 1),
        world=plan.world,
        learning=warm,
        protocol=plan.protocol,
    )
    run = Executor()
    run(warm_state, np.asarray(warm_state.genes))
    was, timing.ENABLED = timing.ENABLED, True
    before = timing.totals()
    start = time.perf_counter()
    try:
        run(state, np.asarray(state.genes))
    finally:
        timing.ENABLED = was
    seconds = time.perf_counter() - start
    after = timing.totals()
    stages = {k: round(v - before.get(k, 0.0), 3) for k, v in after.items() if v - before.get(k, 0.0) > 0}
    return GenerationRow(plan.method.name, population, seconds, stages)


def read_profile(path) -> dict:
    """Sum the per-process lines that `WL_PROFILE` appended: seconds per stage, and 'other'.

    Returns {"commands": n, "wall_s": total, "stages": [{"stage", "seconds", "share"}, ...]}, the
    largest stage first; 'other' is wall time outside every stage (start-up, world resets, the
    search's own bookkeeping, numba's compiling of functions that no stage times).
    """
    import json
    from pathlib import Path

    from wlcli.errors import WlError

    file = Path(path)
    if not file.is_file():
        raise WlError(f"--profile {path}: no such file (run with WL_PROFILE={path} first)")
    totals: dict[str, float] = {}
    wall, n = 0.0, 0
    for number, line in enumerate(file.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            stages, spent = rec["stages"], float(rec["wall_s"])
        except (ValueError, KeyError, TypeError):
            raise WlError(f"--profile {path}: line {number} is not a profile line") from None
        n += 1
        wall += spent
        for name, seconds in stages.items():
            totals[name] = totals.get(name, 0.0) + float(seconds)
    totals["other"] = max(0.0, wall - sum(totals.values()))
    rows = [
        {"stage": k, "seconds": round(v, 2), "share": round(v / wall, 4) if wall else 0.0}
        for k, v in sorted(totals.items(), key=lambda kv: -kv[1])
    ]
    return {"commands": n, "wall_s": round(wall, 2), "stages": rows}
