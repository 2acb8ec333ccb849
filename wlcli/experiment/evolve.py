"""`wl evolve`: the genetic search over the agents' strengths (the paper's §5.1, SPEC §7).

Genes are the eight r_i in hundredths, 1..100 (r in [0.01, 1.00] by steps of 0.01, as the
paper's). Fitness is the score of the collection those strengths learn, under the protocol
with `fitness_repeats` repetitions; the agents never see it. Each generation is evaluated as one
batch: all P collections learn side by side (one per world), then play the same houses.

Noise control (docs/evolve.md): one repetition's score has a standard deviation of about 3,
so the best single draw of a search is mostly luck. Three things keep the reported figure
honest and the pick good:
    - a genotype's fitness is its mean over every draw it has had (each appearance is a new
      learning and new houses), and selection and elitism rank by that mean, so elites that
      survive pile up draws and a lucky one regresses;
    - at the end the `finalists` best single draws (each the collection as the search learnt
      it, from its own seeds; or, with final_pool "genotypes", the best genotypes by mean,
      learnt afresh) are scored on `final_repeats` repetitions of selection houses; the best of
      them is the pick;
    - the pick's reported estimate is its score on as many repetitions of confirmation houses,
      never seen by any choice, with a 95% interval; the held-out re-score is a third set.

Seeds, all below one root `SeedSequence(seed)` and independent of how a generation is split
into batches or processes:
    (10, g, i)  the learning of individual i of generation g
    (11, g)     the houses of generation g (common to its individuals)
    (12,)       the held-out houses of the final re-score, never used by the search
    (10, FINAL, f), (14, FINAL)   final_pool "genotypes": the finalists' fresh learning (FINAL = 100000)
    (11, FINAL), (11, FINAL + 1)  the finalists' selection houses, the pick's confirmation houses
    the GA's own draws: one numpy Generator, its state saved in every checkpoint.

Operators (`experiment/ga.py`, our own; docs/evolve.md says why no library): tournament selection of size 3,
uniform crossover with probability 0.9 per pair, creep mutation (each gene with probability
1/8 moves by a rounded Normal(0, 15) hundredths, clipped to 1..100), elitism 2.

The run folder, written in an order a kill at any moment cannot break (`start`, `save_state`):
config.json (the search's settings) first, then generations.csv and checkpoint.json after every
generation (the checkpoint last: it is what a resume continues from). A folder holding only
config.json resumes from generation 0, rebuilt from it; every resume checks the checkpoint
against config.json and, where the caller asks for settings, both against those (`begin`).
Sizes are bounded before anything is allocated (`check_size`).

A problem's search (`wl evolve --problem`, `wlcli.experiment.problem_search`) is this search over its
own agents' strengths with an executor of its own: the State, the loop, the final round and the run
folder are these, and the number of genes is the genes' (`gene_names`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from wlcli.agents.collection import AGENT_KEYS, N_ACTIONS, N_AGENTS, N_STATES
from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.experiment.collection import LearnConfig, Protocol, child, evaluate, learn, summary
from wlcli.experiment.ga import GENE_MAX, GENE_MIN, genotype_means, next_generation, ranked_genotypes  # noqa: F401
from wlcli.paths import json_text
from wlcli.results import store
from wlcli.results.stats import bootstrap_ci
from wlcli.selection.registry import get_method
from wlcli.settings import GAConfig

CHECKPOINT = "checkpoint.json"
CONFIG = "config.json"
GENERATIONS = "generations.csv"
Q_AGENT = np.repeat(np.arange(N_AGENTS), N_STATES * N_ACTIONS)  # the agent of each Q entry
FORMAT = 2  # 2: rank, finalists and the final round; worlds with movement noise
FINAL = 100_000
"""The generation number of the final round's seeds (no search reaches it)."""


@dataclass
class State:
    """Everything a resumed search needs: written after every generation."""

    method: str
    seed: int
    ga: dict
    world: dict
    learn: dict
    protocol: dict
    generation: int  # generations finished
    genes: list  # the population to evaluate next, [P][n] ints
    rng_state: dict
    history: list = field(default_factory=list)  # [generation, individual, genes[n], fitness]
    seconds: list = field(default_factory=list)  # wall time per finished generation
    format: int = FORMAT
    world_name: str = "default"  # the world preset's name or the world file's path
    final: dict | None = None  # the final round, once run: finalists, their scores, the pick, its estimate


def initial_state(
    method: str,
    seed: int,
    ga: GAConfig,
    *,
    world: WorldConfig,
    learning: LearnConfig,
    protocol: Protocol,
    world_name: str = "default",
) -> State:
    """Generation 0: a uniformly random population."""
    method_ = get_method(method)
    if not method_.searched:
        raise WlError(
            f"--method {method}: its collection has no strengths to search; searched methods: "
            + ", ".join(n for n in _searched())
        )
    check_size(method_, ga, learning, protocol)
    return generation_zero(
        method, seed, ga, N_AGENTS, world=world.to_dict(), learn=asdict(learning), protocol=asdict(protocol),
        world_name=world_name,
    )  # fmt: skip


def generation_zero(
    method: str, seed: int, ga: GAConfig, genes: int, *, world: dict, learn: dict, protocol: dict, world_name: str
) -> State:
    """A search's first State: `ga.population` uniformly random genotypes of `genes` genes, drawn by the
    GA's Generator (13,), whose state the checkpoints carry on. The settings are the caller's, checked."""
    rng = np.random.default_rng(child(np.random.SeedSequence(seed), 13))
    population = rng.integers(GENE_MIN, GENE_MAX + 1, size=(ga.population, genes))
    return State(
        method,
        seed,
        asdict(ga),
        world,
        learn,
        protocol,
        0,
        population.tolist(),
        rng.bit_generator.state,
        world_name=world_name,
    )


def gene_names(state: State) -> list[str]:
    """The agent each gene is the strength of: the house robot's eight, or those a problem's world names."""
    return list(state.world.get("agents", AGENT_KEYS))


MAX_POPULATION = 10_000
"""Individuals per generation: a generation learns them side by side (the paper: 60)."""
MAX_GENERATIONS = 10_000
"""Generations (the paper: 30)."""
MAX_SEARCH_STEPS = 10**11
"""World steps of a whole search, learning and scoring (the paper-scale searches: 4e7 to 1.1e8)."""
STEPS_PER_SECOND = 3e6
"""About what this machine's engine runs (docs/engine.md), for the time a refused size would take."""
TABLE_BYTES = 8 * (1440 + 160)
"""One collection's Q and W tables in float64, the least a learning collection holds."""


def _duration(steps: float, rate: float = STEPS_PER_SECOND) -> str:
    hours = steps / rate / 3600
    return f"about {hours / 24:,.0f} days" if hours >= 48 else f"about {hours:,.1f} hours"


def check_steps(steps: float, ga: GAConfig, rate: float = STEPS_PER_SECOND) -> None:
    """Refuse a search of more world steps than MAX_SEARCH_STEPS takes at STEPS_PER_SECOND (about 9 hours),
    counted at `rate` steps a second: one WlError saying how long it would take."""
    most = MAX_SEARCH_STEPS * rate / STEPS_PER_SECOND
    if steps > most:
        shown = f"{rate / 1e6:.0f} M" if rate >= 1e6 else f"{rate / 1e3:.0f} k"
        raise WlError(
            f"this search would run {steps:.2g} world steps ({ga.population:,} x {ga.generations:,} generations, "
            f"{_duration(steps, rate)} at {shown} steps/s); allowed is at most "
            f"{most:.2g}: give fewer individuals, generations, repetitions or steps"
        )


def check_size(method, ga: GAConfig, learning: LearnConfig, protocol: Protocol) -> None:
    """Refuse a search too large to run, before anything is allocated: one WlError saying what it would take."""
    if ga.population > MAX_POPULATION:
        gb = ga.population * TABLE_BYTES / 1e9
        raise WlError(
            f"--population {ga.population:,} is out of range: allowed is 2 to {MAX_POPULATION:,} "
            f"(a generation learns its collections side by side: at least {gb:,.0f} GB of tables)"
        )
    if ga.generations > MAX_GENERATIONS:
        raise WlError(f"--generations {ga.generations:,} is out of range: allowed is 1 to {MAX_GENERATIONS:,}")
    cost = _cost(method, ga, learning, protocol, generations=ga.generations, final=True)
    check_steps(cost["world_steps_learning"] + cost["world_steps_scoring"], ga)


def _searched() -> list[str]:
    from wlcli.selection.registry import METHODS

    return [m.name for m in METHODS.values() if m.searched]


def scaled_unit_q(m, strengths: np.ndarray, world: WorldConfig, learning: LearnConfig, seed) -> np.ndarray:
    """Q phase learnt once at r = 1 from `seed`, then scaled: q[c] = r_c,i * Q_i(r = 1) [C, Q_SIZE].

    Returns (q, the unit learner's update counts [4]).

    Exact up to rounding: the Q phase's behaviour ignores r, every reward is r_i times an
    indicator and Q_i starts at r_i times one random table, so by induction every update of the
    learner with strength r_i is r_i times the update with strength 1 (tests/test_evolve.py).
    """
    if m.full_space:  # w-learning-full: its agents' Q phase is the tabular one
        m = get_method("wq")
    unit = learn(m, np.ones((1, N_AGENTS)), world, replace(learning, w_steps=0), [seed])
    # C order: strengths[:, Q_AGENT] (an index array on axis 1) is Fortran-ordered, and a table of another
    # layout is another signature of the learning loop, compiled again (about 40 s a loop, docs/engine.md).
    return np.ascontiguousarray(strengths[:, Q_AGENT] * unit.q[0][None, :]), unit.counts[0]


def fitness_of(
    method: str,
    genes: np.ndarray,
    individuals: list[int],
    *,
    generation: int,
    seed: int,
    world: dict,
    learning: dict,
    protocol: dict,
    repeats: int = 1,
    share_q: bool = False,
    houses: int | None = None,
    per_repeat: bool = False,
) -> np.ndarray:
    """Mean score over `repeats` protocol repetitions of some individuals of one generation.

    One batch; pure given its arguments. `houses` names the generation whose houses are played
    (default `generation`); `per_repeat` returns the scores [n, repeats] instead of their mean.

    Top-level and plain-argument, so a worker process (or a Ray task) can run any slice of a
    generation and return exactly what the whole batch would have.
    """
    m = get_method(method)
    root = np.random.SeedSequence(seed)
    world_cfg = WorldConfig.from_dict(world)
    strengths = np.asarray(genes, dtype=np.float64) / 100.0
    seeds = [child(root, 10, generation, i) for i in individuals]
    start_q = unit_counts = None
    if share_q:
        start_q, unit_counts = scaled_unit_q(
            m, strengths, world_cfg, LearnConfig(**learning), child(root, 14, generation)
        )
    learnt = learn(m, strengths, world_cfg, LearnConfig(**learning), seeds, start_q=start_q)
    fitness = Protocol(**{**protocol, "repeats": repeats})
    scores = evaluate(m, learnt, world_cfg, fitness, child(root, 11, generation if houses is None else houses)).scores
    return scores if per_repeat else scores.mean(axis=1)


class Executor:
    """Runs `fitness_of` over a generation: in-process, over worker processes, or as Ray tasks.

    kind "local" (workers 0 or 1: in-process; more: that many spawned processes) or "ray"
    (an existing cluster at `ray_address` / RAY_ADDRESS, else a local Ray started for the run;
    the generation is cut into `workers` tasks, default the cluster's CPUs). Every split gives
    the same fitness, since each individual's seeds depend only on (generation, individual).
    """

    fitness = staticmethod(fitness_of)
    """What a chunk of a generation runs, in a worker process or a Ray task: fitness(method, genes,
    individuals, **self.fixed(...)). A module-level function, so that it pickles by name (a problem's
    search gives its own, `problem_search.Executor`)."""

    def __init__(self, workers: int = 0, kind: str = "local", ray_address: str | None = None) -> None:
        if kind not in ("local", "ray"):
            raise WlError(f"--executor {kind!r}: allowed are local, ray")
        self.kind = kind
        self.workers = workers
        self._pool = None
        self._remote = None
        if kind == "ray":
            self._remote, self.workers = _start_ray(self.fitness, workers, ray_address)
        elif workers > 1:
            # spawn, not fork: a forked child would inherit the engine's thread pool without its threads
            context = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)

    def __call__(
        self,
        state: State,
        genes: np.ndarray,
        *,
        generation: int | None = None,
        repeats: int | None = None,
        houses: int | None = None,
        per_repeat: bool = False,
        individuals: list[int] | None = None,
    ) -> np.ndarray:
        """Fitness of `genes` as `individuals` (default 0..P-1) of `generation` (default: the state's next one)."""
        rest = self.fixed(state, generation=generation, repeats=repeats, houses=houses, per_repeat=per_repeat)
        P = genes.shape[0]
        ids = np.arange(P) if individuals is None else np.asarray(individuals, dtype=np.int64)
        if self._pool is None and self._remote is None:
            return self.in_process(state.method, genes, ids.tolist(), **rest)
        chunks = [c for c in np.array_split(np.arange(P), max(1, self.workers)) if c.size]
        if self._remote is not None:
            import ray

            refs = [self._remote.remote(state.method, genes[c], ids[c].tolist(), **rest) for c in chunks]
            return np.concatenate(ray.get(refs))
        futures = [self._pool.submit(self.fitness, state.method, genes[c], ids[c].tolist(), **rest) for c in chunks]
        return np.concatenate([f.result() for f in futures])

    def fixed(self, state: State, *, generation: int | None, repeats: int | None, houses: int | None,
              per_repeat: bool) -> dict:  # fmt: skip
        """The keyword arguments of `fitness` that every chunk of the call shares."""
        return dict(
            generation=state.generation if generation is None else generation,
            seed=state.seed,
            world=state.world,
            learning=state.learn,
            protocol=state.protocol,
            repeats=repeats or state.ga.get("fitness_repeats", 1),
            share_q=state.ga.get("share_q", False),
            houses=houses,
            per_repeat=per_repeat,
        )

    def in_process(self, method: str, genes: np.ndarray, individuals: list[int], **rest) -> np.ndarray:
        """A generation scored in this process (no workers): `fitness`'s call."""
        return self.fitness(method, genes, individuals, **rest)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()


def _start_ray(fitness, workers: int, address: str | None):
    from wlcli.experiment.cluster import connect

    ray = connect(address)
    cpus = int(ray.cluster_resources().get("CPU", 1))
    return ray.remote(num_cpus=1)(fitness), (workers or cpus)


def run(
    folder: Path,
    state: State,
    executor: Executor,
    on_generation: Callable[[State, np.ndarray, float], None] | None = None,
) -> State:
    """Evaluate generations until done, checkpointing after each; returns the final state."""
    ga = GAConfig(**state.ga)
    while state.generation < ga.generations:
        start = time.perf_counter()
        genes = np.array(state.genes, dtype=np.int64)
        fitness = executor(state, genes)
        bad = [i for i in range(genes.shape[0]) if not math.isfinite(fitness[i])]
        if bad:
            raise WlError(
                f"generation {state.generation}, individual {bad[0]} (strengths {genes[bad[0]].tolist()}): "
                f"its fitness is {fitness[bad[0]]}, not a number a search can rank; this generation is not saved"
            )
        rng = np.random.default_rng()
        rng.bit_generator.state = state.rng_state
        state.history.extend([state.generation, i, genes[i].tolist(), float(fitness[i])] for i in range(genes.shape[0]))
        if ga.rank == "mean":  # rank by every draw so far: survivors pile up draws, luck regresses
            means = genotype_means(state.history)
            ranked = np.array([means[tuple(g)][0] for g in genes.tolist()])
            top = ranked_genotypes(state.history, means)[: ga.elites]
            elite = np.array([k for k, _m, _n in top], dtype=np.int64)
            nxt = next_generation(genes, ranked, ga, rng, elite_genes=elite.reshape(-1, genes.shape[1]))
        else:
            nxt = next_generation(genes, fitness, ga, rng)
        state.genes = nxt.tolist()
        state.rng_state = rng.bit_generator.state
        state.seconds.append(time.perf_counter() - start)
        state.generation += 1
        save_state(folder, state)
        if on_generation is not None:
            on_generation(state, fitness, state.seconds[-1])
    if ga.finalists > 0 and state.final is None:
        start = time.perf_counter()
        state.final = final_round(state, executor)
        state.seconds.append(time.perf_counter() - start)
        save_state(folder, state)
    return state


def final_round(state: State, executor: Executor) -> dict:
    """Re-score the best candidates on selection houses, pick one, estimate it on confirmation houses.

    Candidates (`final_pool`): the best single draws, each re-learnt from its own seeds (10, g, i)
    and (14, g), so the very collection the search scored; or the best genotypes by mean, learnt
    afresh from (10, FINAL, f). Houses: (11, FINAL) to select, (11, FINAL + 1) to confirm. Pure
    given the state.
    """
    ga = GAConfig(**state.ga)
    if ga.final_pool == "draws":
        rows = sorted(state.history, key=lambda row: (-row[3], row[0], row[1]))[: ga.finalists]
        means = genotype_means(state.history)
        cands = [(int(g), int(i), list(genes), *means[tuple(genes)]) for g, i, genes, _f in rows]
    else:
        top = ranked_genotypes(state.history)[: ga.finalists]
        cands = [(FINAL, f, list(k), m, n) for f, (k, m, n) in enumerate(top)]

    def score(cand, houses):
        g, i, genes = cand[0], cand[1], np.array([cand[2]], dtype=np.int64)
        return executor(
            state, genes, generation=g, repeats=ga.final_repeats, houses=houses, per_repeat=True, individuals=[i]
        )[0]

    if ga.final_pool == "genotypes":  # one batch: the same generation's seeds
        genes = np.array([c[2] for c in cands], dtype=np.int64)
        selection = executor(
            state,
            genes,
            generation=FINAL,
            repeats=ga.final_repeats,
            houses=FINAL,
            per_repeat=True,
            individuals=[c[1] for c in cands],
        )
    else:
        selection = np.array([score(c, FINAL) for c in cands])
    pick = int(np.argmax(selection.mean(axis=1)))
    confirm = score(cands[pick], FINAL + 1)
    low, high = bootstrap_ci(confirm, np.random.default_rng(child(np.random.SeedSequence(state.seed), 15)))
    return {
        "finalists": [
            {
                "generation": g,
                "individual": i,
                "genes": [int(v) for v in genes],
                "search_mean": m,
                "search_draws": n,
                "selection": float(sel.mean()),
            }
            for (g, i, genes, m, n), sel in zip(cands, selection)
        ],
        "pick": pick,
        "estimate": float(confirm.mean()),
        "estimate_ci95": [float(low), float(high)],
        "estimate_scores": [float(v) for v in confirm],
    }


def search_cost(state: State) -> dict:
    """World steps a search spent (learning and scoring, its final round included), from its configs.

    Learning per collection: the Q phase (once per generation with share_q), then the W phase
    (w-learning, collective-unhappiness) or the remembered run of w-learning-full. Replays of
    remembered steps are updates, not world steps, and are not counted.
    """
    ga, learning, protocol = GAConfig(**state.ga), LearnConfig(**state.learn), Protocol(**state.protocol)
    return _cost(
        get_method(state.method), ga, learning, protocol, generations=state.generation, final=state.final is not None
    )


def _cost(m, ga: GAConfig, learning: LearnConfig, protocol: Protocol, *, generations: int, final: bool) -> dict:
    own = learning.wfull_steps if m.full_space else (learning.w_steps if m.uses_w else 0)
    per_batch_q = learning.q_steps if ga.share_q else 0
    per_collection = own + (0 if ga.share_q else learning.q_steps)
    learn_steps = generations * (per_batch_q + ga.population * per_collection)
    score_steps = generations * ga.population * ga.fitness_repeats * protocol.steps
    if final and ga.finalists > 0:  # the finalists learn once, and the pick again for its confirmation
        shared = (ga.finalists + 1) if ga.final_pool == "draws" else 2  # draws: one Q phase each
        learn_steps += shared * per_batch_q + (ga.finalists + 1) * per_collection
        score_steps += (ga.finalists + 1) * ga.final_repeats * protocol.steps
    return {"world_steps_learning": int(learn_steps), "world_steps_scoring": int(score_steps)}


def best_of(state: State) -> dict:
    """The search's pick: the final round's (with its estimate), else the best single draw in the history."""
    if state.final is not None:
        f = state.final
        chosen = f["finalists"][f["pick"]]
        return {
            "generation": chosen.get("generation", FINAL),
            "individual": chosen.get("individual", f["pick"]),
            "genes": chosen["genes"],
            "fitness": f["estimate"],
            "estimate": f["estimate"],
            "estimate_ci95": f["estimate_ci95"],
            "search_mean": chosen["search_mean"],
            "search_draws": chosen["search_draws"],
            "weights": {k: v / 100.0 for k, v in zip(gene_names(state), chosen["genes"])},
        }
    g, i, genes, fit = max(state.history, key=lambda row: row[3])
    return {
        "generation": g,
        "individual": i,
        "genes": genes,
        "fitness": fit,
        "weights": {k: v / 100.0 for k, v in zip(gene_names(state), genes)},
    }


def rescore(state: State, repeats: int):
    """Re-learn the best collection with its own seed and score it K times on held-out houses."""
    best = best_of(state)
    m = get_method(state.method)
    root = np.random.SeedSequence(state.seed)
    world = WorldConfig.from_dict(state.world)
    strengths = np.asarray([best["genes"]], dtype=np.float64) / 100.0
    learning = LearnConfig(**state.learn)
    start_q = unit_counts = None
    if state.ga.get("share_q", False):
        start_q, unit_counts = scaled_unit_q(m, strengths, world, learning, child(root, 14, best["generation"]))
    learnt = learn(
        m, strengths, world, learning, [child(root, 10, best["generation"], best["individual"])], start_q=start_q
    )
    if unit_counts is not None and not m.full_space:
        learnt.counts[:, :2] = unit_counts[:2]  # the shared Q phase's steps and updates
    protocol = Protocol(**{**state.protocol, "repeats": repeats})
    ev = evaluate(m, learnt, world, protocol, child(root, 12))
    return learnt, summary(m, learnt, ev, 0, state.seed, world=world)


# --- the run folder -----------------------------------------------------------------------
def state_settings(state: State) -> dict:
    """What a search was made by, as its checkpoint holds it (the keys config.json names them by)."""
    return {
        "method": state.method,
        "seed": state.seed,
        "world_name": state.world_name,
        "world": state.world,
        "learn": state.learn,
        "evaluate": state.protocol,
        "ga": state.ga,
    }


SETTINGS = ("method", "seed", "scale", "recipe", "world_name", "world", "learn", "evaluate", "ga")
"""The keys of config.json that make a search: a resume must ask for the same. (Not the plan's strengths,
which a search does not start from, nor `sets`, whose effect is in world / learn / evaluate.)"""


def config_settings(config: dict) -> dict:
    return {k: config.get(k) for k in SETTINGS}


def start(folder: Path, state: State, config: dict) -> None:
    """A new search's records: config.json (its settings, `config`) first, then generation 0's checkpoint.
    `config` is checked whole (no NaN) before anything is written."""
    text = json_text(config) + "\n"
    folder.mkdir(parents=True, exist_ok=True)
    store.write_text_atomic(folder / CONFIG, text)
    store.crash_point("evolve.config")
    save_state(folder, state)


def _shared(config: dict) -> dict:
    return {k: config.get(k) for k in ("method", "seed", "world_name", "world", "learn", "evaluate", "ga")}


def check_resume(folder: Path, config: dict) -> bool:
    """Whether `folder` holds a search (its config.json or its checkpoint); if it does, one WlError unless it
    was made by the settings of `config` (`SETTINGS`), naming the file and the first setting that differs."""
    folder = Path(folder)
    if (folder / CONFIG).is_file():
        made, asked = config_settings(_read_config(folder)), config_settings(config)
        store.refuse_other_settings(folder / CONFIG, made, _world_named_as(made, asked))
        return True
    if (folder / CHECKPOINT).is_file():  # an older wl's search, cut short before its settings were written
        made, asked = state_settings(load_state(folder)), _shared(config)
        store.refuse_other_settings(folder / CHECKPOINT, made, _world_named_as(made, asked))
        return True
    return False


def _world_named_as(made: dict, asked: dict) -> dict:
    """`asked`, its world file named as `made` names it where both name the same file (a relative and an
    absolute path): the world's values are compared all the same."""
    from wlcli.results.records import same_world

    if same_world(str(made.get("world_name")), str(asked.get("world_name"))):
        return {**asked, "world_name": made.get("world_name")}
    return asked


def begin(folder: Path, state: State, config: dict, resume: bool) -> State:
    """Start the search `state` / `config` in `folder`, or (`resume`) take up the one there if it was made
    by the same settings (`check_resume`). An empty or absent folder starts; a folder with other things
    in it and no search to resume is refused."""
    folder = Path(folder)
    if resume and check_resume(folder, config):
        found = load_state(folder)
        if not (folder / CONFIG).is_file():  # the older wl's search: its settings, checked, written now
            store.write_json_atomic(folder / CONFIG, config)
        return found
    if folder.exists() and any(folder.iterdir()):
        raise WlError(f"--out {folder} exists and is not empty; use --resume {folder} to continue it")
    start(folder, state, config)
    return state


def save_state(folder: Path, state: State) -> None:
    """generations.csv, then the checkpoint (what a resume continues from), each written atomically.

    A kill between the two leaves the csv a generation ahead of the checkpoint: the resume redoes
    that generation, which gives the same rows, and writes both again."""
    text = json_text(asdict(state), indent=None)  # refused (NaN) before anything is written
    folder.mkdir(parents=True, exist_ok=True)
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(["generation", "individual", *[f"r_{k}" for k in gene_names(state)], "fitness"])
    for g, i, genes, fit in state.history:
        writer.writerow([g, i, *[v / 100.0 for v in genes], repr(fit)])
    store.write_text_atomic(folder / GENERATIONS, out.getvalue())
    store.crash_point("evolve.csv")
    store.write_text_atomic(folder / CHECKPOINT, text)
    store.crash_point("evolve.checkpoint")


def _read_config(folder: Path) -> dict:
    path = Path(folder) / CONFIG
    try:
        config = json.loads(path.read_text())
        if not isinstance(config, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError) as err:
        raise WlError(f"{path}: not a search's settings, or damaged: {err}") from None
    return config


def state_from_config(folder: Path) -> State:
    """Generation 0 of the search config.json describes (a search killed before its first checkpoint)."""
    path = Path(folder) / CONFIG
    config = _read_config(folder)
    try:
        if "agents" in config.get("world", {}):  # a problem's search: generation 0 of the settings it wrote
            return generation_zero(
                config["method"], config["seed"], GAConfig(**config["ga"]), len(config["world"]["agents"]),
                world=config["world"], learn=config["learn"], protocol=config["evaluate"],
                world_name=config["world_name"],
            )  # fmt: skip
        return initial_state(
            config["method"],
            config["seed"],
            GAConfig(**config["ga"]),
            world=WorldConfig.from_dict(config["world"]),
            learning=LearnConfig(**config["learn"]),
            protocol=Protocol(**config["evaluate"]),
            world_name=config.get("world_name", "default"),
        )
    except (KeyError, TypeError, ValueError, WlError) as err:
        raise WlError(f"--resume {folder}: {path} is not a search's settings, or damaged: {err}") from None


def load_state(folder: Path) -> State:
    """The checkpoint of a run folder (checked against its config.json), generation 0 rebuilt from config.json
    where no checkpoint was written yet, or a WlError saying what is wrong with it."""
    folder = Path(folder)
    path = folder / CHECKPOINT
    if not folder.is_dir():
        raise WlError(f"--resume {folder}: no such folder")
    if not path.is_file():
        if (folder / CONFIG).is_file() and "ga" in _read_config(folder):  # killed before its first checkpoint
            return state_from_config(folder)
        raise WlError(f"--resume {folder}: not an evolve run (no {CHECKPOINT})")
    try:
        data = json.loads(path.read_text())
        state = State(**data)
        if state.format != FORMAT:
            raise ValueError(f"format {state.format}, this wl writes {FORMAT}")
        genes = np.array(state.genes)
        if genes.shape != (state.ga["population"], len(gene_names(state))):
            raise ValueError("population shape does not match its config")
        GAConfig(**state.ga)
    except (ValueError, TypeError, KeyError, WlError) as err:
        raise WlError(f"--resume {folder}: the checkpoint is damaged: {err}") from None
    if (folder / CONFIG).is_file():
        store.refuse_other_settings(
            path, state_settings(state), _shared(_read_config(folder)), f"its {CONFIG} says", "the folder is damaged"
        )
    return state
