"""How fast the problem interface's loops run on a problem (`wl bench --problem NAME`): its env's own
step, the Q phase (every agent updating its table each step) and held-out greedy steps, each as steps
per second, the median of `repeats` timings; in the Python loops, and in the compiled driver
(`wlcli.problems.compiled`) where the problem gives kernels."""

from __future__ import annotations

import dataclasses
import statistics
import time

import numpy as np

from wlcli.problems.core import Problem, _Env, learn, play

COMPILED_FACTOR = 50
"""The compiled loops are timed over this many times the Python loops' steps (a timing of 20,000
compiled steps would be a few milliseconds)."""


def _rates(problem: Problem, steps: int, seed: int, driver: str) -> tuple[float, float]:
    """(Q phase, held-out) steps per second of W=Q's learning and scoring (its episodes, not their
    statistics), `steps` of each, by `driver`."""
    small = dataclasses.replace(problem, q_steps=steps, w_steps=0)
    start = time.perf_counter()
    learnt = learn(small, "wq", seed=seed, driver=driver)
    q_phase = steps / (time.perf_counter() - start)
    episodes = max(1, steps // problem.episode_steps)
    start = time.perf_counter()
    _, _, done, _ = play(small, learnt, 1000 + seed, episodes=episodes, max_steps=problem.episode_steps, driver=driver)
    return q_phase, done / (time.perf_counter() - start)


def bench_problem(problem: Problem, steps: int = 20_000, repeats: int = 3) -> dict:
    """{"env": .., "q_phase": .., "held_out": ..} steps per second (medians), the ratios of the two
    loops to the bare env, and what was timed; with kernels, the compiled loops' rates over
    COMPILED_FACTOR x steps (else None) and their ratios to the Python loops'."""
    from wlcli.problems import core

    problem.check()
    compiled = problem.kernels is not None and core._compiled(problem, "wq", "auto")
    if compiled:
        _rates(problem, 1000, 0, "compiled")  # the compiled loops loaded (or compiled) before any timing
    env_rates, learn_rates, eval_rates, fast_learn, fast_eval = [], [], [], [], []
    for r in range(repeats):
        env = _Env(problem, r)
        g = np.random.default_rng(r)
        start = time.perf_counter()
        for _ in range(steps):
            env.step(int(g.integers(env.n_actions)))
        env_rates.append(steps / (time.perf_counter() - start))
        q_phase, held_out = _rates(problem, steps, r, "python")
        learn_rates.append(q_phase)
        eval_rates.append(held_out)
        if compiled:
            q_phase, held_out = _rates(problem, steps * COMPILED_FACTOR, r, "compiled")
            fast_learn.append(q_phase)
            fast_eval.append(held_out)
    env_s, learn_s, eval_s = (statistics.median(x) for x in (env_rates, learn_rates, eval_rates))
    fast_learn_s, fast_eval_s = (statistics.median(x) if compiled else None for x in (fast_learn, fast_eval))
    return {
        "problem": problem.name,
        "steps": steps,
        "repeats": repeats,
        "agents": len(problem.agents),
        "env_steps_per_s": env_s,
        "q_phase_steps_per_s": learn_s,
        "held_out_steps_per_s": eval_s,
        "q_phase_over_env": learn_s / env_s,
        "held_out_over_env": eval_s / env_s,
        "compiled_steps": steps * COMPILED_FACTOR if compiled else None,
        "compiled_q_phase_steps_per_s": fast_learn_s,
        "compiled_held_out_steps_per_s": fast_eval_s,
        "compiled_q_phase_over_python": fast_learn_s / learn_s if compiled else None,
        "compiled_held_out_over_python": fast_eval_s / eval_s if compiled else None,
    }
