"""The genetic search: operators, determinism, resume after an interruption, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.config import WorldConfig
from wlcli.experiment import evolve as core
from wlcli.experiment.collection import LearnConfig, Protocol

runner = CliRunner()
TINY_LEARN = LearnConfig(q_steps=2_000, w_steps=1_000)
TINY_PROTOCOL = Protocol(steps=600, houses=3, repeats=2)
GA = core.GAConfig(population=6, generations=3, finalists=2, final_repeats=2)


def fresh(method="negotiated", seed=4):
    return core.initial_state(method, seed, GA, world=WorldConfig(), learning=TINY_LEARN, protocol=TINY_PROTOCOL)


def test_operators_keep_genes_in_range_and_carry_the_elites():
    rng = np.random.default_rng(0)
    genes = rng.integers(1, 101, size=(20, 8))
    fitness = rng.normal(size=20)
    ga = core.GAConfig(population=20, generations=1, mutation=0.9, mutation_sd=80.0)
    nxt = core.next_generation(genes, fitness, ga, rng)
    assert nxt.shape == (20, 8) and nxt.min() >= 1 and nxt.max() <= 100
    top = np.argsort(-fitness)[:2]
    assert (nxt[0] == genes[top[0]]).all() and (nxt[1] == genes[top[1]]).all()


def test_next_generation_is_a_function_of_the_generator_state():
    genes = np.random.default_rng(1).integers(1, 101, size=(10, 8))
    fitness = np.arange(10.0)
    a = core.next_generation(genes, fitness, core.GAConfig(10, 1), np.random.default_rng(5))
    b = core.next_generation(genes, fitness, core.GAConfig(10, 1), np.random.default_rng(5))
    c = core.next_generation(genes, fitness, core.GAConfig(10, 1), np.random.default_rng(6))
    assert (a == b).all() and not (a == c).all()


def test_uninterrupted_equals_interrupted_and_resumed(tmp_path):
    whole = core.run(tmp_path / "whole", fresh(), core.Executor())

    def stop_after_first(state, fitness, seconds):
        if state.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        core.run(tmp_path / "cut", fresh(), core.Executor(), stop_after_first)
    resumed = core.run(tmp_path / "cut", core.load_state(tmp_path / "cut"), core.Executor())
    assert resumed.history == whole.history
    assert core.best_of(resumed) == core.best_of(whole)
    assert (tmp_path / "cut" / "generations.csv").read_text() == (tmp_path / "whole" / "generations.csv").read_text()


def test_worker_processes_give_the_same_history(tmp_path):
    local = core.run(tmp_path / "a", fresh(seed=9), core.Executor())
    pool = core.Executor(workers=2)
    try:
        split = core.run(tmp_path / "b", fresh(seed=9), pool)
    finally:
        pool.close()
    assert split.history == local.history


def test_each_generation_carries_the_last_ones_best(tmp_path):
    ga = core.GAConfig(population=6, generations=3, rank="draw", finalists=0)
    state = core.run(
        tmp_path / "s",
        core.initial_state("negotiated", 2, ga, world=WorldConfig(), learning=TINY_LEARN, protocol=TINY_PROTOCOL),
        core.Executor(),
    )
    assert len(state.history) == GA.generations * GA.population
    for g in range(GA.generations - 1):
        rows = sorted((r for r in state.history if r[0] == g), key=lambda r: -r[3])
        nxt = [r[2] for r in state.history if r[0] == g + 1]
        assert nxt[0] == rows[0][2] and nxt[1] == rows[1][2]  # the two elites, in rank order


def test_kill_9_at_any_moment_then_resume(tmp_path):
    folder = tmp_path / "killed"
    args = [
        sys.executable,
        "-m",
        "wlcli",
        "evolve",
        "--method",
        "wq",
        "--scale",
        "quick",
        "--population",
        "4",
        "--generations",
        "4",
        "--seed",
        "3",
        "--out",
        str(folder),
    ]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        ck = folder / "checkpoint.json"
        if ck.exists() and json.loads(ck.read_text())["generation"] >= 1:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    state = core.load_state(folder)
    assert 1 <= state.generation <= 4
    done = runner.invoke(app, ["evolve", "--resume", str(folder)])
    assert done.exit_code == 0, done.output
    whole = runner.invoke(
        app,
        [
            "evolve",
            "--method",
            "wq",
            "--scale",
            "quick",
            "--population",
            "4",
            "--generations",
            "4",
            "--seed",
            "3",
            "--out",
            str(tmp_path / "whole"),
        ],
    )
    assert whole.exit_code == 0, whole.output
    assert (folder / "generations.csv").read_text() == (tmp_path / "whole" / "generations.csv").read_text()
    a = json.loads((folder / "search.json").read_text())
    b = json.loads((tmp_path / "whole" / "search.json").read_text())
    assert a["best"] == b["best"] and a["held_out"]["scores"] == b["held_out"]["scores"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--method", "wq", "--population", "1"], "--population"),
        (["--method", "wq", "--generations", "0"], "--generations"),
        (["--method", "nope"], "unknown method"),
        (["--method", "hand-coded"], "no strengths"),
        (["--method", "wq", "--fitness-repeats", "0"], "--fitness-repeats"),
    ],
)
def test_bad_input_exits_2_and_writes_nothing(tmp_path, args, message):
    out = tmp_path / "run"
    result = runner.invoke(app, ["evolve", *args, "--scale", "quick", "--out", str(out)])
    assert result.exit_code == 2
    assert message in result.output
    assert not out.exists()


def test_resume_refuses_a_non_run_and_a_damaged_checkpoint(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    result = runner.invoke(app, ["evolve", "--resume", str(empty)])
    assert result.exit_code == 2 and "not an evolve run" in result.output
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    (damaged / "checkpoint.json").write_text('{"method": "wq", "generation": ')
    before = sorted(p.name for p in damaged.iterdir()), (damaged / "checkpoint.json").read_text()
    result = runner.invoke(app, ["evolve", "--resume", str(damaged)])
    assert result.exit_code == 2 and "damaged" in result.output
    assert (sorted(p.name for p in damaged.iterdir()), (damaged / "checkpoint.json").read_text()) == before


def test_ray_executor_gives_the_same_history(tmp_path):
    pytest.importorskip("ray")
    import ray

    local = core.run(tmp_path / "a", fresh(seed=5), core.Executor())
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = core.run(tmp_path / "b", fresh(seed=5), core.Executor(workers=3, kind="ray"))
    finally:
        ray.shutdown()
    assert remote.history == local.history


def test_unknown_executor_exits_2(tmp_path):
    result = runner.invoke(app, ["evolve", "--method", "wq", "--executor", "dask", "--out", str(tmp_path / "r")])
    assert result.exit_code == 2 and "--executor" in result.output
    assert not (tmp_path / "r").exists()


def test_fitness_over_more_repetitions_moves_with_the_extra_houses():
    st = fresh(seed=6)
    genes = np.array(st.genes)
    args = dict(generation=st.generation, seed=st.seed, world=st.world, learning=st.learn, protocol=st.protocol)
    one = core.fitness_of(st.method, genes, list(range(6)), **args, repeats=1)
    three = core.fitness_of(st.method, genes, list(range(6)), **args, repeats=3)
    assert one.shape == three.shape == (6,)
    assert not np.allclose(one, three)  # two more repetitions on other houses move the means


def test_scaled_unit_q_equals_learning_with_the_strengths():
    """The lever: Q learnt for r_i is r_i times Q learnt for 1 (same seed, behaviour ignores r)."""
    from wlcli.agents.collection import N_ACTIONS, N_STATES, Q_OFFSET
    from wlcli.experiment.collection import learn as learn_tables
    from wlcli.selection.registry import get_method

    m = get_method("wq")
    seed = np.random.SeedSequence(21)
    r = np.array([[0.87, 0.01, 0.54, 0.01, 1.0, 0.08, 0.74, 0.34]])
    direct = learn_tables(m, r, WorldConfig(), TINY_LEARN, [seed]).q
    scaled, counts = core.scaled_unit_q(m, r, WorldConfig(), TINY_LEARN, seed)
    assert counts[0] == TINY_LEARN.q_steps
    np.testing.assert_allclose(scaled, direct, rtol=1e-9, atol=1e-15)
    for i in range(8):  # and every agent prefers the same action in every state
        block = slice(Q_OFFSET[i], Q_OFFSET[i] + N_STATES[i] * N_ACTIONS)
        a = direct[0, block].reshape(-1, N_ACTIONS).argmax(axis=1)
        b = scaled[0, block].reshape(-1, N_ACTIONS).argmax(axis=1)
        assert (a == b).all()
    # several collections: C-ordered, as every other table, so the loops compile one signature for all
    three, _ = core.scaled_unit_q(m, np.repeat(r, 3, axis=0) * [[1.0], [0.5], [0.25]], WorldConfig(), TINY_LEARN, seed)
    assert three.flags.c_contiguous and np.array_equal(three[0], scaled[0])
    fortran = np.asfortranarray(three)
    started = learn_tables(m, r.repeat(3, axis=0), WorldConfig(), TINY_LEARN, [seed] * 3, start_q=fortran)
    assert started.q.flags.c_contiguous


@pytest.mark.parametrize("method", ["negotiated", "w-learning"])
def test_share_q_search_resumes_and_splits_identically(tmp_path, method):
    ga = core.GAConfig(population=4, generations=2, share_q=True)
    st = core.initial_state(method, 8, ga, world=WorldConfig(), learning=TINY_LEARN, protocol=TINY_PROTOCOL)
    local = core.run(tmp_path / "a", st, core.Executor())
    st2 = core.initial_state(method, 8, ga, world=WorldConfig(), learning=TINY_LEARN, protocol=TINY_PROTOCOL)
    pool = core.Executor(workers=2)
    try:
        split = core.run(tmp_path / "b", st2, pool)
    finally:
        pool.close()
    assert split.history == local.history
    _, held_out = core.rescore(local, 2)
    assert held_out["updates_learning"] > 0


# --- noise control: ranking by every draw, the final round, an honest estimate ---------------
class ToyExecutor:
    """A known fitness plus Normal(0, sd) noise per repetition, seeded like the real executor."""

    def __init__(self, sd: float = 3.0) -> None:
        self.sd = sd

    @staticmethod
    def truth(genes: np.ndarray) -> np.ndarray:
        return -np.abs(np.asarray(genes, float) - 60.0).sum(axis=-1) / 40.0  # best: every gene 60, truth 0

    def __call__(self, state, genes, *, generation=None, repeats=None, houses=None, per_repeat=False, individuals=None):
        g = state.generation if generation is None else generation
        reps = repeats or state.ga["fitness_repeats"]
        h = g if houses is None else houses
        ids = range(len(genes)) if individuals is None else individuals
        out = np.array(
            [
                self.truth(genes[j]) + np.random.default_rng([state.seed, g, h, int(i)]).normal(0.0, self.sd, reps)
                for j, i in enumerate(ids)
            ]
        )
        return out if per_repeat else out.mean(axis=1)


def toy_state(seed: int, **ga):
    config = core.GAConfig(**{"population": 10, "generations": 4, **ga})
    return core.initial_state("wq", seed, config, world=WorldConfig(), learning=TINY_LEARN, protocol=TINY_PROTOCOL)


def test_genotype_means_pool_every_draw():
    history = [[0, 0, [1] * 8, 4.0], [0, 1, [2] * 8, 9.0], [1, 0, [1] * 8, 6.0], [1, 1, [3] * 8, 5.0]]
    means = core.genotype_means(history)
    assert means[(1,) * 8] == (5.0, 2) and means[(2,) * 8] == (9.0, 1)
    assert [k for k, _m, _n in core.ranked_genotypes(history)] == [(2,) * 8, (1,) * 8, (3,) * 8]


def test_the_estimate_covers_the_truth_at_its_stated_rate(tmp_path):
    """Over many toy searches the pick's 95% interval covers its true fitness ~95% of the time,
    and the estimate is unbiased, while the best single draw (the old report) overstates it."""
    toy = ToyExecutor(sd=3.0)
    covered, errors, old_errors = 0, [], []
    n = 120
    for seed in range(n):
        state = core.run(tmp_path / f"s{seed}", toy_state(seed, final_repeats=12), toy)
        best = core.best_of(state)
        true = float(toy.truth(np.array(best["genes"])))
        lo, hi = best["estimate_ci95"]
        covered += lo <= true <= hi
        errors.append(best["estimate"] - true)
        g, i, genes, fit = max(state.history, key=lambda row: row[3])
        old_errors.append(fit - float(toy.truth(np.array(genes))))
    assert 0.86 <= covered / n <= 1.0
    assert abs(np.mean(errors)) < 0.35  # se of the mean error: 3 / sqrt(12 * 120) ~ 0.08
    assert np.mean(old_errors) > 3.0  # the max of 40 draws of sd 3 sits ~2 sd above its truth


def test_the_final_round_picks_better_than_the_best_single_draw(tmp_path):
    toy = ToyExecutor(sd=3.0)
    new, old = [], []
    for seed in range(40):
        state = core.run(tmp_path / f"s{seed}", toy_state(seed, generations=6), toy)
        new.append(float(toy.truth(np.array(core.best_of(state)["genes"]))))
        g, i, genes, fit = max(state.history, key=lambda row: row[3])
        old.append(float(toy.truth(np.array(genes))))
    assert np.mean(new) > np.mean(old)


def test_resume_after_the_last_generation_runs_the_final_round_once(tmp_path):
    whole = core.run(tmp_path / "whole", fresh(seed=5), core.Executor())
    assert whole.final is not None and len(whole.seconds) == GA.generations + 1

    def stop_at_the_end(state, fitness, seconds):
        if state.generation == GA.generations:
            raise KeyboardInterrupt  # after the last generation's checkpoint, before the final round

    with pytest.raises(KeyboardInterrupt):
        core.run(tmp_path / "cut", fresh(seed=5), core.Executor(), stop_at_the_end)
    assert core.load_state(tmp_path / "cut").final is None
    resumed = core.run(tmp_path / "cut", core.load_state(tmp_path / "cut"), core.Executor())
    assert resumed.final == whole.final and core.best_of(resumed) == core.best_of(whole)
    again = core.run(tmp_path / "cut", core.load_state(tmp_path / "cut"), core.Executor())
    assert again.final == whole.final and len(again.seconds) == len(resumed.seconds)  # not run twice


def test_worker_processes_give_the_same_final_round(tmp_path):
    local = core.run(tmp_path / "a", fresh(seed=7), core.Executor())
    pool = core.Executor(workers=2)
    try:
        split = core.run(tmp_path / "b", fresh(seed=7), pool)
    finally:
        pool.close()
    assert split.final == local.final


def test_the_pick_is_a_draw_of_the_search_relearnt_from_its_own_seeds(tmp_path):
    state = core.run(tmp_path / "s", fresh(seed=3), core.Executor())
    best = core.best_of(state)
    g, i = best["generation"], best["individual"]
    assert [g, i, best["genes"]] in [row[:3] for row in state.history]  # final_pool "draws"
    again = core.Executor()(
        state,
        np.array([best["genes"]]),
        generation=g,
        repeats=GA.final_repeats,
        houses=core.FINAL + 1,
        per_repeat=True,
        individuals=[i],
    )
    assert again[0].tolist() == state.final["estimate_scores"]  # the same collection, the same houses
    learnt, held = core.rescore(state, 2)
    assert learnt.strengths[0].tolist() == [v / 100 for v in best["genes"]]
    assert held["scores"] != state.final["estimate_scores"][:2]  # held-out houses are not the confirmation ones


def test_genotype_pool_learns_afresh(tmp_path):
    ga = core.GAConfig(population=6, generations=2, finalists=2, final_repeats=2, final_pool="genotypes")
    state = core.run(
        tmp_path / "g",
        core.initial_state("wq", 1, ga, world=WorldConfig(), learning=TINY_LEARN, protocol=TINY_PROTOCOL),
        core.Executor(),
    )
    best = core.best_of(state)
    assert best["generation"] == core.FINAL and best["individual"] == state.final["pick"]


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"finalists": -1}, "finalists -1"),
        ({"rank": "best"}, "rank 'best'"),
        ({"final_repeats": 1}, "final_repeats 1"),
        ({"final_pool": "all"}, "final_pool 'all'"),
    ],
)
def test_bad_final_round_settings(settings, message):
    with pytest.raises(core.WlError, match=message):
        core.GAConfig(**settings)
