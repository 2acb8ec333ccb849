"""A problem's strengths searched by the house robot's genetic search (issue 36; docs/antworld.md).

    state = start(folder, ANT, "ant", "negotiated", seed=1, ga=search_config(ANT, "negotiated"))
    found = finish(folder, evolve.run(folder, state, Executor(ANT)), ANT)
    found["strengths"], found["held_out"]["mean_return"]

The search is `wlcli.experiment.evolve`'s, all of it: its State and run folder (config.json,
generations.csv, checkpoint.json after every generation, `--resume`), its operators (tournament
selection, uniform crossover, creep mutation, elitism; `experiment/ga.py`), its noise control
(genotypes ranked by their mean over all their draws, the final round of `finalists` re-scored on
`final_repeats` repetitions, the pick's confirmation estimate with its interval). What is a
problem's own is the `Executor` below, which scores genotypes on the problem as
`evolve.Executor` scores them on the house robot, with the same call, and maps the house's seeds
to the problem's:

    [seed, 14, g]       the Q phase of generation g, learnt once at strength 1; individual i's
                        tables are those times its strengths (exact: the Q phase's actions do not
                        depend on r, and its updates and starting tables are linear in r)
    [seed, 10, g, i]    individual i's own learning from those tables (W-learning's W phase)
    [seed, 11, h, k]    repetition k of the episodes of generation h: `search_episodes` episodes,
                        common to the generation's individuals
    (g, h = evolve.FINAL and FINAL + 1 in the final round, as the house's)

A problem's genes are its agents' strengths in hundredths (its world names the agents,
`evolve.gene_names`), one per agent, so mutation is 1/n for n agents (the paper's 1/8 for the
house robot's eight). The pick is re-learnt from its own seeds and scored on the problem's held-out
episodes (`core.evaluate` at seed 1000 + seed), which no choice has seen.
"""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

import numpy as np

from wlcli.errors import WlError
from wlcli.experiment import evolve
from wlcli.problems.core import Problem, ProblemError, check_scoring, evaluate, learn, play
from wlcli.settings import GAConfig

SEARCHED = ("wq", "w-learning", "negotiated", "collective-happiness")
"""The arbiters whose strengths a problem's search searches."""
SEARCH_EPISODES = 5
"""Episodes in one repetition of a problem's search protocol."""
HELD_OUT_EPISODES = 50
"""The pick's held-out episodes (those `wl evaluate --problem` and `make ant` score)."""
PAPER_SIZE, SMALL_SIZE = (60, 30), (12, 8)
"""Population and generations by default: the paper's where the problem's compiled driver runs the
method, else a small search (the Python loops run some 50 times slower)."""
STEPS_PER_SECOND = {True: 2e6, False: 1.6e4}
"""About what the compiled driver (True) and the Python loops (False) run of Ant World on this machine,
learning and scoring, for the time a refused size would take."""
RESULT = "result.json"


def compiled(problem: Problem, method: str) -> bool:
    """Whether the problem's compiled driver runs `method` (else the Python loops do)."""
    from wlcli.problems.core import _compiled

    return _compiled(problem, method, "auto")


def search_config(problem: Problem, method: str, **overrides) -> GAConfig:
    """A problem's search settings: the house's GAConfig, mutation 1/n for its n agents, the Q phase
    shared (exact), the paper's size or a small one (`PAPER_SIZE`); then `overrides` (None ignored)."""
    population, generations = PAPER_SIZE if compiled(problem, method) else SMALL_SIZE
    base = {"population": population, "generations": generations, "mutation": 1.0 / len(problem.agents),
            "share_q": True}  # fmt: skip
    return GAConfig(**{**base, **{k: v for k, v in overrides.items() if v is not None}})


def settings(problem: Problem) -> tuple[dict, dict]:
    """(world, learn): what of `problem` a search depends on and its records name (a resume checks them).
    The world names the agents, which makes a State a problem's (`evolve.gene_names`)."""
    world = {"problem": problem.name, "agents": [a.name for a in problem.agents],
             "senses": [list(map(int, a.senses)) for a in problem.agents],
             "components": [int(n) for n in problem.components]}  # fmt: skip
    learning = {k: getattr(problem, k) for k in ("q_steps", "w_steps", "gamma", "alpha", "beta", "q_init", "w_init")}
    return world, learning


def is_problem(state: evolve.State) -> bool:
    """Whether `state` is a problem's search: its world names its agents (`settings`), the house's does not."""
    return "agents" in state.world


def check_size(problem: Problem, method: str, ga: GAConfig, protocol: dict) -> None:
    """Refuse a search too large to run before any work: one WlError saying what it would take."""
    if ga.population > evolve.MAX_POPULATION:
        raise WlError(f"--population {ga.population:,} is out of range: allowed is 2 to {evolve.MAX_POPULATION:,}")
    if ga.generations > evolve.MAX_GENERATIONS:
        raise WlError(f"--generations {ga.generations:,} is out of range: allowed is 1 to {evolve.MAX_GENERATIONS:,}")
    for name in ("episodes", "held_out_episodes"):
        check_scoring(protocol[name], protocol["max_steps"], (name, "max_steps"))
    evolve.check_steps(cost(problem, method, ga, protocol), ga, STEPS_PER_SECOND[compiled(problem, method)])


def cost(problem: Problem, method: str, ga: GAConfig, protocol: dict) -> int:
    """World steps a whole search takes at most (learning, and episodes run to max_steps), its final round in."""
    own = problem.w_steps if method == "w-learning" else 0
    episode = protocol["episodes"] * protocol["max_steps"]
    steps = ga.generations * (problem.q_steps + ga.population * (own + ga.fitness_repeats * episode))
    if ga.finalists > 0:  # each finalist, and the pick again: a Q phase, its own learning, the repetitions
        steps += (ga.finalists + 1) * (problem.q_steps + own + ga.final_repeats * episode)
    return int(steps + protocol["held_out_episodes"] * protocol["max_steps"])


def initial_state(
    problem: Problem,
    spec: str,
    method: str,
    seed: int,
    ga: GAConfig,
    *,
    episodes: int = SEARCH_EPISODES,
    held_out_episodes: int = HELD_OUT_EPISODES,
    max_steps: int | None = None,
) -> evolve.State:
    """Generation 0 of a search of `problem`'s strengths for `method` (`spec`: how `--problem` names it,
    what a resume resolves), every bound checked first."""
    if method not in SEARCHED:
        raise ProblemError(f"--method {method}: on problem {problem.name} the strengths are searched for "
                           f"{', '.join(SEARCHED)}")  # fmt: skip
    problem.check()
    protocol = {"episodes": episodes, "max_steps": problem.episode_steps if max_steps is None else max_steps,
                "held_out_episodes": held_out_episodes}  # fmt: skip
    check_size(problem, method, ga, protocol)
    world, learning = settings(problem)
    return evolve.generation_zero(
        method, seed, ga, len(problem.agents), world=world, learn=learning, protocol=protocol, world_name=spec
    )


def config_of(state: evolve.State) -> dict:
    """config.json of a problem's search: the settings a resume must match (`evolve.SETTINGS`)."""
    from wlcli.results.store import provenance

    return {**evolve.state_settings(state), "problem": state.world["problem"], "provenance": provenance()}


def start(folder, problem, spec, method, *, seed, ga, resume=False, **protocol) -> evolve.State:
    """A new search's run folder (config.json, then generation 0's checkpoint), or with `resume` the one
    there if it was made by the same settings (`evolve.begin`)."""
    state = initial_state(problem, spec, method, seed, ga, **protocol)
    return evolve.begin(Path(folder), state, config_of(state), resume)


def check_problem(state: evolve.State, problem: Problem, folder) -> None:
    """Refuse to go on with a search whose problem has changed since (its agents, their senses, the
    learning settings): one WlError naming the first difference."""
    from wlcli.results.store import refuse_other_settings

    world, learning = settings(problem)
    refuse_other_settings(Path(folder) / evolve.CHECKPOINT, {"world": state.world, "learn": state.learn},
                          {"world": world, "learn": learning}, f"problem {state.world_name} now has",
                          "the search cannot go on with another problem")  # fmt: skip


def with_strengths(problem: Problem, strengths) -> Problem:
    """`problem` with its agents' strengths set to `strengths` (one per agent)."""
    agents = tuple(dataclasses.replace(a, strength=float(r)) for a, r in zip(problem.agents, strengths, strict=True))
    return dataclasses.replace(problem, agents=agents)


class Scorer:
    """Scores a problem's genotypes as `evolve.fitness_of` scores the house robot's, the house's seeds
    mapped to the problem's (the module's docstring). Each individual's score depends only on (seed,
    generation, individual, its genes), so any split of a generation gives the same scores."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self._unit: tuple | None = None  # (seed, generation, the Q phase at strength 1): the last one learnt

    def unit_q(self, seed: int, generation: int) -> list[np.ndarray]:
        """Generation `generation`'s Q phase at strength 1, from [seed, 14, generation]."""
        if self._unit is None or self._unit[:2] != (seed, generation):
            ones = with_strengths(self.problem, np.ones(len(self.problem.agents)))
            self._unit = (seed, generation, learn(ones, "wq", seed=[seed, 14, generation]).q)
        return self._unit[2]

    def learnt(self, method: str, seed: int, genes, generation: int, individual: int):
        """(the problem at these strengths, what individual `individual` of `generation` learnt)."""
        strengths = np.asarray(genes, dtype=np.float64) / 100.0
        p = with_strengths(self.problem, strengths)
        start_q = [t * r for t, r in zip(self.unit_q(seed, generation), strengths, strict=True)]
        return p, learn(p, method, seed=[seed, 10, generation, individual], start_q=start_q)

    def score(self, method: str, genes, individuals: list[int], *, seed: int, generation: int, houses: int,
              repeats: int, protocol: dict, per_repeat: bool) -> np.ndarray:  # fmt: skip
        """The mean return of each genotype over `repeats` repetitions of the episodes of generation
        `houses` ([seed, 11, houses, k]); with `per_repeat`, each repetition's."""
        scores = np.empty((len(individuals), repeats))
        for row, (i, genotype) in enumerate(zip(individuals, np.asarray(genes), strict=True)):
            p, learnt = self.learnt(method, seed, genotype, generation, i)
            for k in range(repeats):
                returns = play(p, learnt, [seed, 11, houses, k], episodes=protocol["episodes"],
                               max_steps=protocol["max_steps"])[0]  # fmt: skip
                scores[row, k] = np.mean(returns)
        return scores if per_repeat else scores.mean(axis=1)


@functools.lru_cache(maxsize=4)
def _scorer(spec: str) -> Scorer:
    """This process's Scorer of the problem `--problem` names `spec` (resolved once a process)."""
    from wlcli.problems.registry import resolve

    return Scorer(resolve(spec))


def problem_fitness(method: str, genes, individuals: list[int], *, spec: str, **rest) -> np.ndarray:
    """A chunk of a problem's generation in a worker process or a Ray task (`Executor.fitness`): the
    problem resolved from `spec` in that process, then scored as in-process (`Scorer.score`)."""
    return _scorer(spec).score(method, genes, individuals, **rest)


class Executor(evolve.Executor):
    """Scores a problem's generations with the house robot's executor: in-process, over `workers`
    spawned processes, or as Ray tasks (kind "ray"), the same scores for every split. Workers and
    tasks resolve the problem again from `spec`, how `--problem` names it (a problem file must lie
    at that path on every node of a cluster); in-process, `problem` itself is scored."""

    fitness = staticmethod(problem_fitness)

    def __init__(self, problem: Problem, workers: int = 0, kind: str = "local", ray_address: str | None = None,
                 *, spec: str | None = None) -> None:  # fmt: skip
        if (workers > 1 or kind == "ray") and spec is None:
            raise ValueError("a problem's search on workers needs the problem's spec (how --problem names it)")
        self.spec = spec
        self.scorer = Scorer(problem)
        super().__init__(workers, kind, ray_address)

    @property
    def problem(self) -> Problem:
        return self.scorer.problem

    def fixed(self, state: evolve.State, *, generation: int | None, repeats: int | None, houses: int | None,
              per_repeat: bool) -> dict:  # fmt: skip
        g = state.generation if generation is None else generation
        return dict(spec=self.spec, seed=state.seed, generation=g, houses=g if houses is None else houses,
                    repeats=repeats or state.ga.get("fitness_repeats", 1), protocol=state.protocol,
                    per_repeat=per_repeat)  # fmt: skip

    def in_process(self, method: str, genes, individuals: list[int], *, spec: str | None, **rest) -> np.ndarray:
        return self.scorer.score(method, genes, individuals, **rest)

    def learnt(self, method: str, seed: int, genes, generation: int, individual: int):
        """(the problem at these strengths, what individual `individual` of `generation` learnt)."""
        return self.scorer.learnt(method, seed, genes, generation, individual)


def finish(folder, state: evolve.State, problem: Problem, executor: Executor | None = None) -> dict:
    """After the search (and its final round): the pick re-learnt from its own seeds and scored on the
    held-out episodes; folder/result.json (written last, atomically). Returns its record."""
    from wlcli.paths import write_json_atomic

    best = evolve.best_of(state)
    executor = executor or Executor(problem)
    p, learnt = executor.learnt(state.method, state.seed, best["genes"], best["generation"], best["individual"])
    protocol = state.protocol
    held = evaluate(p, learnt, seed=1000 + state.seed, episodes=protocol["held_out_episodes"],
                    max_steps=protocol["max_steps"])  # fmt: skip
    record = {
        "problem": state.world["problem"],
        "method": state.method,
        "seed": state.seed,
        "strengths": best["weights"],
        "best": best,
        "held_out_seed": 1000 + state.seed,
        "held_out": held,
        "seconds_per_generation": state.seconds,
        "wall_s": sum(state.seconds),
    }
    record = json.loads(json.dumps(record, default=float))  # numpy numbers -> JSON's
    write_json_atomic(Path(folder) / RESULT, record)
    return record


def search(folder, problem: Problem, spec: str, method: str, *, seed: int = 1, ga: GAConfig | None = None,
           resume: bool = False, on_generation=None, workers: int = 0, executor: str = "local",
           ray_address: str | None = None, **protocol) -> dict:  # fmt: skip
    """A whole search into `folder` (or, with `resume`, the one there carried on): result.json's record.
    `workers` processes (or Ray tasks, `executor` "ray") score each generation; the record is the same."""
    ga = search_config(problem, method) if ga is None else ga
    state = start(folder, problem, spec, method, seed=seed, ga=ga, resume=resume, **protocol)
    scorer = Executor(problem, workers, executor, ray_address, spec=spec)
    try:
        state = evolve.run(Path(folder), state, scorer, on_generation)
        return finish(folder, state, problem, scorer)
    finally:
        scorer.close()
