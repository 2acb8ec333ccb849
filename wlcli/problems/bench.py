"""How fast the problem interface's Python loops run on a problem (`wl bench --problem NAME`): its
env's own step, the Q phase (every agent updating its table each step) and held-out greedy steps,
each as steps per second, the median of `repeats` timings."""

from __future__ import annotations

import dataclasses
import statistics
import time

import numpy as np

from wlcli.problems.core import Problem, _Env, evaluate, learn


def bench_problem(problem: Problem, steps: int = 20_000, repeats: int = 3) -> dict:
    """{"env": .., "q_phase": .., "held_out": ..} steps per second (medians), the ratios of the two
    loops to the bare env, and what was timed."""
    problem.check()
    small = dataclasses.replace(problem, q_steps=steps, w_steps=0)
    env_rates, learn_rates, eval_rates = [], [], []
    for r in range(repeats):
        env = _Env(problem, r)
        g = np.random.default_rng(r)
        start = time.perf_counter()
        for _ in range(steps):
            env.step(int(g.integers(env.n_actions)))
        env_rates.append(steps / (time.perf_counter() - start))
        start = time.perf_counter()
        learnt = learn(small, "wq", seed=r)
        learn_rates.append(steps / (time.perf_counter() - start))
        start = time.perf_counter()
        episodes = max(1, steps // problem.episode_steps)
        ev = evaluate(small, learnt, seed=1000 + r, episodes=episodes, max_steps=problem.episode_steps)
        eval_rates.append(ev["steps"] / (time.perf_counter() - start))
    env_s, learn_s, eval_s = (statistics.median(x) for x in (env_rates, learn_rates, eval_rates))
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
    }
