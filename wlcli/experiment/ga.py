"""The genetic algorithm's operators over strengths (the paper's §5.1; docs/evolve.md): the ranking
of genotypes by their mean over all draws, and one generation's selection, crossover, mutation
and elitism. Pure functions of genes, fitness and one numpy Generator; `wlcli.experiment.evolve`
runs them generation by generation.

Genes are the strengths r_i in hundredths, GENE_MIN..GENE_MAX (r in [0.01, 1.00] by steps of 0.01),
one per agent: the house robot's eight, or a problem's agents (`wlcli.experiment.problem_search`).
The operators take the number of genes from the genes.
"""

from __future__ import annotations

import numpy as np

from wlcli.settings import GAConfig

GENE_MIN, GENE_MAX = 1, 100


def genotype_means(history: list) -> dict[tuple, tuple[float, int]]:
    """Every genotype's mean fitness over all its draws in `history`, and their number."""
    sums: dict[tuple, list] = {}
    for _g, _i, genes, fit in history:
        entry = sums.setdefault(tuple(genes), [0.0, 0])
        entry[0] += fit
        entry[1] += 1
    return {k: (total / n, n) for k, (total, n) in sums.items()}


def ranked_genotypes(history: list, means: dict | None = None) -> list[tuple[tuple, float, int]]:
    """Genotypes by mean fitness, best first (ties: more draws, then first seen): (genes, mean, draws).

    `means` is `genotype_means(history)` when the caller has it already.
    """
    means = genotype_means(history) if means is None else means
    order = {}
    for _g, _i, genes, _f in history:
        order.setdefault(tuple(genes), len(order))
    return sorted(((k, m, n) for k, (m, n) in means.items()), key=lambda t: (-t[1], -t[2], order[t[0]]))


def next_generation(
    genes: np.ndarray,
    fitness: np.ndarray,
    ga: GAConfig,
    rng: np.random.Generator,
    elite_genes: np.ndarray | None = None,
) -> np.ndarray:
    """Selection, crossover, mutation, elitism: genes [P, n] ints with fitness [P] -> the next [P, n].

    `elite_genes` [E, n] are carried over unchanged (default: the `ga.elites` fittest of `genes`).
    """
    P = genes.shape[0]
    order = np.argsort(-fitness, kind="stable")
    elites = genes[order[: ga.elites]] if elite_genes is None else np.asarray(elite_genes)[: ga.elites]
    children = [g.copy() for g in elites]
    while len(children) < P:
        a, b = (genes[_tournament(fitness, ga.tournament, rng)] for _ in range(2))
        if rng.random() < ga.crossover:
            mask = rng.random(a.size) < 0.5
            a, b = np.where(mask, a, b), np.where(mask, b, a)
        for kid in (a, b):
            if len(children) < P:
                children.append(_mutate(kid.copy(), ga, rng))
    return np.array(children, dtype=np.int64)


def _tournament(fitness: np.ndarray, size: int, rng: np.random.Generator) -> int:
    entrants = rng.integers(0, fitness.size, size=size)
    return int(entrants[np.argmax(fitness[entrants])])


def _mutate(genes: np.ndarray, ga: GAConfig, rng: np.random.Generator) -> np.ndarray:
    hit = rng.random(genes.size) < ga.mutation
    step = np.rint(rng.normal(0.0, ga.mutation_sd, genes.size)).astype(np.int64)
    return np.clip(np.where(hit, genes + step, genes), GENE_MIN, GENE_MAX)
