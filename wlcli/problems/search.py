"""The agents' strengths searched for a problem (the paper's §5.1 genetic search, in small), with the
house robot's noise control (docs/evolve.md): choose on search episodes, report on held-out ones.

    found = search_strengths(ANT, "negotiated", seed=1)
    found["strengths"], found["held_out"]["mean_return"]

[ours] throughout, written before any searched result was seen:

- A genotype is one strength per agent, in 0.01 steps from 0.01 to 1 (the paper's grid).
- One Q phase per seed, learnt at strength 1; a genotype's tables are those times its strengths.
  This is exact: the Q phase's actions do not depend on r, and its updates and starting tables are
  linear in r (the house robot's `share_q`, docs/evolve.md). W-learning then learns its W phase
  from those tables for every genotype.
- Population 12 for 8 generations. Generation 0 is the problem's own strengths plus 11 uniform
  draws. Each generation keeps its best 3 and fills the rest with children: uniform crossover of
  two of the best 3, each gene moved by N(0, 0.1) with chance 1/2, clipped to [0.01, 1].
- Fitness: the mean return over `search_episodes` episodes; every genotype of a generation meets
  the same episode seeds, and each generation meets new ones.
- The pick: the 3 best of all generations are scored on `final_episodes` fresh episodes, and the
  best of them is the pick. Its reported score comes from the held-out episodes (`evaluate` at
  seed 1000 + k), which no choice has seen.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from wlcli.problems.core import Problem, ProblemError, check_scoring, evaluate, learn

SEARCHED = ("wq", "w-learning", "negotiated", "collective-happiness")

MAX_FITNESSES = 10_000
"""The most genotypes one search scores (population x generations): each is a W phase where the
method has one, and `search_episodes` episodes (the default 12 x 8 is 96)."""


def check_search(
    population: int,
    generations: int,
    *,
    search_episodes: int = 5,
    final_episodes: int = 20,
    held_out_episodes: int = 50,
    max_steps: int = 500,
) -> None:
    """Raise ProblemError unless a search of these sizes is in bounds (before any learning)."""
    for name, v, low in (("--population", population, 4), ("--generations", generations, 1)):
        if not isinstance(v, int | np.integer) or isinstance(v, bool) or not low <= v <= MAX_FITNESSES // 4:
            raise ProblemError(f"{name} {v!r}: allowed is a whole number from {low} to {MAX_FITNESSES // 4:,}")
    if population * generations > MAX_FITNESSES:
        raise ProblemError(
            f"--population {population:,} x --generations {generations:,}: {population * generations:,} genotypes "
            f"scored; allowed are up to {MAX_FITNESSES:,} (the default is 12 x 8)"
        )
    for name, episodes in (("search_episodes", search_episodes), ("final_episodes", final_episodes),
                           ("held_out_episodes", held_out_episodes)):  # fmt: skip
        check_scoring(episodes, max_steps, (name, "max_steps"))


def _with(problem: Problem, strengths) -> Problem:
    agents = tuple(dataclasses.replace(a, strength=float(r)) for a, r in zip(problem.agents, strengths, strict=True))
    return dataclasses.replace(problem, agents=agents)


def search_strengths(
    problem: Problem,
    method: str,
    *,
    seed: int = 1,
    population: int = 12,
    generations: int = 8,
    search_episodes: int = 5,
    final_episodes: int = 20,
    held_out_episodes: int = 50,
    max_steps: int = 500,
) -> dict:
    """Search the strengths of `problem`'s agents for `method` at `seed`; the record of the pick."""
    if method not in SEARCHED:
        raise ProblemError(f"method {method!r}: the strengths are searched for {', '.join(SEARCHED)}")
    check_search(population, generations, search_episodes=search_episodes, final_episodes=final_episodes,
                 held_out_episodes=held_out_episodes, max_steps=max_steps)  # fmt: skip
    problem.check()
    n = len(problem.agents)
    seq = np.random.SeedSequence([seed, 71])
    g = np.random.default_rng(seq)
    ones = _with(problem, np.ones(n))
    base = learn(ones, "wq", seed=seed).q  # the Q phase at strength 1

    def tables(genotype):
        return [t * r for t, r in zip(base, genotype, strict=True)]

    def learnt_for(genotype):
        p = _with(problem, genotype)
        return p, learn(p, method, seed=seed, start_q=tables(genotype))

    def fitness(genotype, episode_seed, episodes):
        p, learnt = learnt_for(genotype)
        return evaluate(p, learnt, seed=episode_seed, episodes=episodes, max_steps=max_steps)["mean_return"]

    grid = lambda x: np.clip(np.round(x, 2), 0.01, 1.0)  # noqa: E731
    pop = [grid(np.array([a.strength for a in problem.agents]))] + [
        grid(g.uniform(0.01, 1.0, n)) for _ in range(population - 1)
    ]
    history, seen = [], []
    for gen in range(generations):
        episode_seed = int(g.integers(2**31))
        scores = [fitness(x, episode_seed, search_episodes) for x in pop]
        order = np.argsort(scores)[::-1]
        for rank, i in enumerate(order):
            seen.append((scores[i], gen, pop[i]))
            history.append(
                {
                    "generation": gen,
                    "rank": rank,
                    "score": scores[i],
                    **{a.name: pop[i][j] for j, a in enumerate(problem.agents)},
                }
            )
        elite = [pop[i] for i in order[:3]]
        children = []
        while len(children) < population - len(elite):
            a, b = g.choice(len(elite), size=2, replace=True)
            child = np.where(g.random(n) < 0.5, elite[a], elite[b])
            child = child + np.where(g.random(n) < 0.5, g.normal(0.0, 0.1, n), 0.0)
            children.append(grid(child))
        pop = elite + children
    finalists = [x for _s, _g, x in sorted(seen, key=lambda t: -t[0])[:3]]
    final_seed = int(g.integers(2**31))
    final = [fitness(x, final_seed, final_episodes) for x in finalists]
    pick = finalists[int(np.argmax(final))]
    p, learnt = learnt_for(pick)
    held = evaluate(p, learnt, seed=1000 + seed, episodes=held_out_episodes, max_steps=max_steps)
    return {
        "method": method,
        "seed": seed,
        "strengths": {a.name: float(pick[j]) for j, a in enumerate(problem.agents)},
        "finalists": [{"strengths": x.tolist(), "final_score": s} for x, s in zip(finalists, final, strict=True)],
        "held_out": held,
        "history": history,
    }
