"""A problem's strengths searched by the house robot's search (issue 36, wlcli/experiment/problem_search.py):
repeatable, its seeds those the docstring maps, resumable after a kill to what an unbroken run
writes, and its bad inputs refused in one line before any work. On the test corridor, in a few
hundred steps a learning."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from test_compiled_driver import SMALL, _no_python_env
from test_kill_resume import disk, files, records, wl
from test_problem_inputs import problem_file, refused, tiny, written
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.experiment import evolve, problem_search
from wlcli.problems.ant import ANT
from wlcli.problems.core import evaluate, learn, play

runner = CliRunner()
TINY = tiny(episode_steps=12)
SIZE = {"population": 4, "generations": 2, "finalists": 2, "final_repeats": 2}


def _search(folder: Path, seed: int = 3, method: str = "w-learning") -> dict:
    ga = problem_search.search_config(TINY, method, **SIZE)
    return problem_search.search(folder, TINY, "tiny", method, seed=seed, ga=ga, episodes=2, held_out_episodes=4)


def test_a_search_is_repeatable_and_its_seed_matters(tmp_path):
    a, b, c = (_search(tmp_path / n, seed=s) for n, s in (("a", 3), ("b", 3), ("c", 4)))
    csv = {n: (tmp_path / n / "generations.csv").read_text() for n in "abc"}
    assert csv["a"] == csv["b"] != csv["c"]
    assert csv["a"].splitlines()[0] == "generation,individual,r_left,r_right,fitness"
    assert len(csv["a"].splitlines()) == 1 + 4 * 2
    same = [{k: v for k, v in r.items() if k not in ("wall_s", "seconds_per_generation")} for r in (a, b)]
    assert same[0] == same[1]
    assert a["best"]["estimate"] is not None and len(a["held_out"]["returns"]) == 4
    state = evolve.load_state(tmp_path / "a")
    assert len(state.final["finalists"]) == 2 and state.ga["mutation"] == 0.5  # 1/n for its two agents


def test_each_fitness_and_the_held_out_score_come_from_the_seeds_the_search_names(tmp_path):
    seed = 3
    found = _search(tmp_path / "a", seed=seed)
    state = evolve.load_state(tmp_path / "a")

    def learnt(genes, g, i):
        r = np.asarray(genes) / 100.0
        unit = learn(problem_search.with_strengths(TINY, [1.0, 1.0]), "wq", seed=[seed, 14, g]).q
        p = problem_search.with_strengths(TINY, r)
        return p, learn(p, "w-learning", seed=[seed, 10, g, i], start_q=[t * s for t, s in zip(unit, r, strict=True)])

    for g, i, genes, fitness in (state.history[1], state.history[6]):
        p, ln = learnt(genes, g, i)
        assert fitness == np.mean(play(p, ln, [seed, 11, g, 0], episodes=2, max_steps=12)[0])
    best = found["best"]
    p, ln = learnt(best["genes"], best["generation"], best["individual"])
    assert found["held_out"]["returns"] == evaluate(p, ln, seed=1000 + seed, episodes=4, max_steps=12)["returns"]
    pick = state.final["finalists"][state.final["pick"]]
    assert best["genes"] == pick["genes"] and found["strengths"] == {"left": pick["genes"][0] / 100,
                                                                     "right": pick["genes"][1] / 100}  # fmt: skip


def test_the_compiled_driver_takes_the_searchs_list_seeds_to_the_same_bits(monkeypatch):
    start = learn(SMALL, "wq", seed=[5, 14, 1]).q
    py = learn(SMALL, "w-learning", seed=[5, 10, 1, 2], start_q=start, driver="python")
    py_returns = play(SMALL, py, [5, 11, 1, 0], episodes=2, max_steps=60, driver="python")
    with monkeypatch.context() as m:
        _no_python_env(m)
        fast = learn(SMALL, "w-learning", seed=[5, 10, 1, 2], start_q=start)
        fast_returns = play(SMALL, fast, [5, 11, 1, 0], episodes=2, max_steps=60)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(fast.q + fast.w, py.q + py.w, strict=True))
    assert fast_returns[0] == py_returns[0]
    assert learn(SMALL, "wq", seed=[5, 14, 2]).q[0].tobytes() != start[0].tobytes()  # the list is the seed


def test_the_size_is_the_papers_where_the_compiled_driver_runs_the_method():
    ant = problem_search.search_config(ANT, "negotiated")
    assert (ant.population, ant.generations, ant.mutation, ant.share_q) == (60, 30, 1 / 3, True)
    small = problem_search.search_config(TINY, "negotiated", generations=3)
    assert (small.population, small.generations, small.mutation) == (12, 3, 0.5)


EVOLVE = ["evolve", "--method", "w-learning", "--population", "3", "--generations", "2", "--finalists", "1",
          "--seed", "5"]  # fmt: skip


def test_a_search_killed_at_every_record_resumes_to_the_unbroken_one(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = tiny(episode_steps=12)")
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    done = runner.invoke(app, [*EVOLVE, "--problem", f, "--out", str(whole)])
    assert done.exit_code == 0, done.output
    assert "held-out mean return, 50 episodes (seed 1005)" in " ".join(done.output.split())
    wl([*EVOLVE, "--problem", f, "--out", str(cut)], kill="evolve.config")
    assert files(cut) == {"config.json"}
    refused([*EVOLVE, "--problem", f, "--out", str(cut)], f"--out {cut} exists and is not empty; use --resume")
    wl(["evolve", "--resume", str(cut)], kill="evolve.csv")  # generation 0 from config.json alone
    assert files(cut) == {"config.json", "generations.csv"}
    wl(["evolve", "--resume", str(cut)], kill="evolve.checkpoint#2")  # generations 0 and 1 checkpointed
    assert json.loads((cut / "checkpoint.json").read_text())["generation"] == 2
    wl(["evolve", "--resume", str(cut)], kill="evolve.checkpoint")  # the final round checkpointed
    assert json.loads((cut / "checkpoint.json").read_text())["final"] and not (cut / "result.json").exists()
    resumed = runner.invoke(app, ["evolve", "--resume", str(cut)])
    assert resumed.exit_code == 0, resumed.output
    assert records(cut) == records(whole)
    assert set(files(cut)) == {"config.json", "generations.csv", "checkpoint.json", "result.json"}

    # the problem changed since: its search does not go on, and nothing on disk changes
    Path(f).write_text(Path(f).read_text().replace("episode_steps=12)", "episode_steps=12, q_steps=301)"))
    before = disk(cut)
    refused(["evolve", "--resume", str(cut)], "made with learn.q_steps = 300, but problem", "now has 301")
    refused(["evolve", "--resume", str(cut), "--workers", "2"], "now has 301")  # checked before a worker starts
    assert disk(cut) == before


def test_worker_processes_give_the_in_process_search_and_resume(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = tiny(episode_steps=12)")  # the workers load it again by its path
    one, two, cut = tmp_path / "one", tmp_path / "two", tmp_path / "cut"
    done = runner.invoke(app, [*EVOLVE, "--problem", f, "--out", str(one)])
    assert done.exit_code == 0, done.output
    spread = runner.invoke(app, [*EVOLVE, "--problem", f, "--out", str(two), "--workers", "2"])
    assert spread.exit_code == 0, spread.output
    assert records(two) == records(one)
    wl([*EVOLVE, "--problem", f, "--out", str(cut)], kill="evolve.checkpoint#2")
    resumed = runner.invoke(app, ["evolve", "--resume", str(cut), "--workers", "3"])
    assert resumed.exit_code == 0, resumed.output
    assert records(cut) == records(one)


def test_bad_inputs_are_one_line_and_exit_2_before_any_work(tmp_path):
    f = problem_file(tmp_path, "PROBLEM = tiny(make_env=boom)")  # any learning would say the env was built
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    base = ["evolve", "--problem", f, "--method", "w-learning"]
    cases = [
        (["--population", "1"], "--population 1 is out of range: allowed is at least 2"),
        (["--population", "1000000000"], "--population 1,000,000,000 is out of range: allowed is 2 to 10,000"),
        (["--generations", "100000"], "--generations 100,000 is out of range: allowed is 1 to 10,000"),
        (["--population", "10000", "--generations", "10000"], "world steps (10,000 x 10,000 generations, about"),
        (["--fitness-repeats", "0"], "--fitness-repeats 0 is out of range: allowed is at least 1"),
        (["--rank", "best"], "rank 'best' is not allowed: allowed are mean, draw"),
        (["--finalists", "-1"], "finalists -1 is out of range"),
        (["--method", "q-table"], "--method q-table: on problem corridor allowed are wq, w-learning"),
        (["--share-q"], "--share-q: a house robot option"),
        (["--executor", "dask"], "--executor 'dask': allowed are local, ray"),
        (["--ray-address", "10.0.0.1:6379"], "--ray-address 10.0.0.1:6379: an address of a Ray cluster"),
        (["--out", str(a_file / "sub")], "is a file"),
    ]
    for extra, message in cases:
        refused([*base, *extra], message)
    refused(["evolve", "--problem", f], "--method is needed with --problem corridor")
    refused([*base, "--resume", str(tmp_path)], "--method, --problem: not used with --resume")
    refused(["evolve", "--resume", str(tmp_path / "none")], "no such folder")
    assert written(tmp_path) == ["a_file", "p.py"]
