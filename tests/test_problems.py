"""A problem of your own (issue 25; docs/own_problem.md): the interface, its checks, and a toy problem
whose best arbitration is known."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.experiment.problem_compare import compare
from wlcli.problems import METHODS, Agent, Problem, ProblemError, evaluate, learn
from wlcli.problems.core import choose

ROOT = Path(__file__).resolve().parent.parent
LEFT, RIGHT, STAY = 0, 1, 2


class Corridor(gym.Env):
    """Cells 0..4; left, right or stay; reaching an end scores (+1 left, +0.05 right) and puts the
    walker back on the cell beside it."""

    def __init__(self):
        self.action_space = gym.spaces.Discrete(3)
        self.observation_space = gym.spaces.Discrete(5)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = int(self.np_random.integers(5))
        return self.pos, {}

    def step(self, action):
        self.pos = min(4, max(0, self.pos + (-1, 1, 0)[action]))
        reward, end = (1.0, "left") if self.pos == 0 else (0.05, "right") if self.pos == 4 else (0.0, None)
        if end:
            self.pos = 1 if end == "left" else 3
        return self.pos, reward, False, False, {"end": end}


def corridor(**over) -> Problem:
    base = Problem(
        name="corridor",
        make_env=lambda: gym.wrappers.TimeLimit(Corridor(), max_episode_steps=50),
        components=(5,),
        observe=lambda obs, env: (int(obs),),
        agents=(
            Agent("left", senses=(0,), reward=lambda s: s.info["end"] == "left"),
            Agent("right", senses=(0,), reward=lambda s: s.info["end"] == "right", strength=0.05),
        ),
        q_steps=4000,
        w_steps=2000,
        alpha=0.1,  # the toy's rates: its short phases learn the goals' values at these
        beta=0.1,
        program=lambda x: LEFT,
        hierarchy=lambda x: 0,
    )
    return dataclasses.replace(base, **over)


@pytest.mark.parametrize("method", [m for m in METHODS if m not in ("random", "program")])
def test_the_toy_problems_known_best_arbitration(method):
    # The left agent's goal is worth 20 times the right's and is as near: every arbiter should obey
    # it in cells 1-3, so each method walks left there, as the program does. (In cell 4 the left
    # agent is indifferent, a move right also lands on 3, and the right agent's +0.05 may be taken.)
    # On the same episodes each method scores at least what the program does.
    p = corridor()
    learnt = learn(p, method, seed=3)
    rng = np.random.default_rng(0)
    assert [choose(p, learnt, (pos,), rng, 3)[0] for pos in range(1, 4)] == [LEFT] * 3
    ev = evaluate(p, learnt, seed=9, episodes=20)
    best = evaluate(p, learn(p, "program", seed=3), seed=9, episodes=20)
    assert all(a >= b - 1e-9 for a, b in zip(ev["returns"], best["returns"], strict=True))
    assert ev["mean_return"] > 40 and ev["mean_return"] - best["mean_return"] < 0.2
    if method in ("wq", "w-learning", "negotiated", "w-learning-full", "collective-unhappiness", "hierarchical"):
        assert ev["win_share"]["left"] > 0.9


def test_w_learning_learns_what_the_loser_loses():
    # In the corridor the left agent's loss when not obeyed (its goal is worth 20 times the right's)
    # is the larger in every inner cell, so its W ends above the right agent's there.
    p = corridor(w_steps=6000)
    learnt = learn(p, "w-learning", seed=1)
    assert (learnt.w[0][1:4] > learnt.w[1][1:4]).all()


def test_a_program_may_name_the_agent_it_serves():
    # A program that returns (action, agent) has its steps counted as that agent's, as the house robot's
    # plain program's are; a bad agent or action is one error naming what is allowed
    p = corridor(program=lambda x: (LEFT, 0) if x[0] < 3 else (LEFT, -1))
    ev = evaluate(p, learn(p, "program", seed=1), seed=2, episodes=5)
    assert 0 < ev["win_share"]["left"] < 1 and ev["win_share"]["right"] == 0
    with pytest.raises(ProblemError, match=r"named agent 2; allowed are 0-1, or -1 for none"):
        evaluate(corridor(program=lambda x: (LEFT, 2)), learn(p, "program", seed=1), seed=2, episodes=2)
    with pytest.raises(ProblemError, match=r"its program chose \(7, 0\); allowed is an action 0-2"):
        evaluate(corridor(program=lambda x: (7, 0)), learn(p, "program", seed=1), seed=2, episodes=2)


def test_w_learning_full_learns_what_the_loser_loses_in_its_w_nets():
    # The same over the whole observation: w-learning-full's W is a net per agent (the house robot's W
    # nets), and the left agent's W net ends above the right's in every inner cell
    p = corridor(full_steps=6000)
    learnt = learn(p, "w-learning-full", seed=1)
    assert learnt.w == [] and learnt.nets.outputs == 2
    w = np.array([learnt.nets.values((pos,)) for pos in range(1, 4)])
    assert (w[:, 0] > w[:, 1]).all()


def test_learning_is_repeatable_and_seeds_differ():
    p = corridor()
    a, b, c = learn(p, "w-learning", seed=4), learn(p, "w-learning", seed=4), learn(p, "w-learning", seed=5)
    assert all(np.array_equal(x, y) for x, y in zip(a.q + a.w, b.q + b.w, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a.q, c.q, strict=True))


@pytest.mark.parametrize(
    "over, message",
    [
        ({"agents": ()}, "no agents"),
        ({"components": ()}, "components"),
        ({"components": (5, 0)}, "components"),
        (
            {"agents": (Agent("a", senses=(1,), reward=lambda s: 1),)},
            "senses (1,); allowed are distinct component indices 0-0",
        ),
        ({"agents": (Agent("a", senses=(), reward=lambda s: 1),)}, "senses nothing"),
        ({"agents": (Agent("a", senses=(0,), reward=1),)}, "reward is objective 1, but its env's reward is one number"),
        ({"agents": (Agent("a", senses=(0,), reward="r"),)}, "reward is 'r'; allowed is a function of a Step"),
        ({"agents": (Agent("a", senses=(0,), reward=lambda s: 1, strength=1.5),)}, "outside (0, 1]"),
        ({"agents": (Agent("a", senses=(0,), reward=lambda s: 1),) * 2}, "names repeat"),
        ({"gamma": 1.0}, "gamma"),
        ({"make_env": None}, "make_env"),
    ],
)
def test_a_problem_with_a_missing_or_inconsistent_part_is_one_clear_error(over, message):
    with pytest.raises(ProblemError, match=None) as err:
        learn(corridor(**over), "wq", seed=1)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_observations_outside_the_components_are_refused():
    p = corridor(components=(3,))  # the corridor has 5 cells
    with pytest.raises(ProblemError, match="observe gave"):
        learn(p, "wq", seed=1)
    with pytest.raises(ProblemError, match="program"):
        learn(corridor(program=None), "program", seed=1)


def test_the_command_runs_a_problem_file_and_refuses_broken_ones(tmp_path):
    runner = CliRunner()
    good = tmp_path / "good.py"
    good.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(ROOT / 'tests')!r})\n"
        "from test_problems import corridor\n"
        "PROBLEM = corridor()\n"
    )
    r = runner.invoke(app, ["problem", str(good), "--method", "wq", "--method", "program", "--seeds", "1",
                            "--episodes", "5", "--out", str(tmp_path / "t.csv")])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert (tmp_path / "t.csv").read_text().count("\n") == 3  # a header and 2 rows
    cases = [
        ("none.py", "X = 1\n", "defines no PROBLEM"),
        ("boom.py", "raise RuntimeError('no')\n", "importing it failed: RuntimeError: no"),
    ]
    for name, text, message in cases:
        (tmp_path / name).write_text(text)
        r = runner.invoke(app, ["problem", str(tmp_path / name)])
        assert r.exit_code == 2 and message in r.output and isinstance(r.exception, SystemExit)
    r = runner.invoke(app, ["problem", str(good), "--method", "ppo"])
    assert r.exit_code == 2 and "allowed are" in r.output
    r = runner.invoke(app, ["problem", str(tmp_path / "missing.py")])
    assert r.exit_code == 2 and "no such file" in r.output


def test_the_documented_example_runs_and_its_program_beats_random():
    sys.path.insert(0, str(ROOT / "studies" / "own_problem"))
    try:
        from own_problem import PROBLEM
    finally:
        sys.path.pop(0)
    small = dataclasses.replace(PROBLEM, q_steps=3000, w_steps=1000)
    tidy = compare(small, METHODS, seeds=(1,), episodes=3, max_steps=100)
    assert list(tidy.method) == [m for m in METHODS if m != "agent-hierarchy"]  # it gives no fixed switch
    got = dict(zip(tidy.method, tidy.mean_return, strict=True))
    assert got["program"] > got["random"]


def test_one_q_phase_scaled_by_the_strengths_is_the_q_phase_at_those_strengths():
    # The search's shortcut (wlcli/experiment/problem_search.py): exact up to rounding.
    ones = corridor(agents=tuple(dataclasses.replace(a, strength=1.0) for a in corridor().agents))
    base = learn(ones, "wq", seed=6).q
    r = (0.37, 0.8)
    scaled = corridor(
        agents=tuple(dataclasses.replace(a, strength=s) for a, s in zip(corridor().agents, r, strict=True))
    )
    direct = learn(scaled, "wq", seed=6).q
    assert all(np.allclose(t * s, d, rtol=1e-12, atol=1e-14) for t, s, d in zip(base, r, direct, strict=True))


def test_given_tables_are_refused_for_the_methods_that_learn_none():
    p = corridor(q_steps=1500, w_steps=500)
    with pytest.raises(ProblemError, match="start_q"):
        learn(p, "q-table", seed=1, start_q=learn(p, "wq", seed=1).q)


class Ending(Corridor):
    """The corridor whose left end ends the episode."""

    def step(self, action):
        obs, reward, _, _, info = super().step(action)
        return obs, reward, info["end"] == "left", False, info


def test_an_ending_does_not_bootstrap_and_the_env_starts_again():
    p = corridor(make_env=lambda: gym.wrappers.TimeLimit(Ending(), max_episode_steps=50), q_steps=6000)
    learnt = learn(p, "wq", seed=1)
    # Q_left(1, left) -> 1, the reward alone; bootstrapping from the restart would add 0.6 V(1).
    assert abs(learnt.q[0][1, LEFT] - 1.0) < 0.01
    ev = evaluate(p, learnt, seed=3, episodes=5, max_steps=50)
    assert all(r == 1.0 for r in ev["returns"])  # each episode walks left and ends on the first reward


class _First:
    """A stand-in generator whose first leader is agent 0."""

    def integers(self, n):
        return 0


def test_negotiated_changes_leader_until_no_one_outbids_and_collective_happiness_may_pick_a_third_action():
    from wlcli.problems.core import Learnt, choose

    three = corridor(
        agents=tuple(Agent(n, senses=(0,), reward=lambda s: 0) for n in "ABC"), program=None
    )  # fmt: skip
    q = [np.tile(row, (5, 1)) for row in ([1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [2.0, 0.0, 4.0])]
    # From A (W 0, action 0): B bids 3 - 0, C bids 4 - 2: B leads with 3 and action 1; then C bids
    # 4 - 0 = 4 > 3 and leads with action 2; A bids 1, B 3 - 0: no one beats 4.
    action, k = choose(three, Learnt("negotiated", q, [np.zeros(5)] * 3), (2,), _First(), 3)
    assert (action, k) == (2, 2)
    q = [np.tile(row, (5, 1)) for row in ([1.0, 0.0, 0.9], [0.0, 1.0, 0.9], [0.0, 0.0, 0.0])]
    action, _ = choose(three, Learnt("collective-happiness", q, [np.zeros(5)] * 3), (2,), _First(), 3)
    assert action == 2  # 1.8 summed; neither A nor B would choose it


def test_errors_in_the_users_own_code_are_one_line_and_exit_2(tmp_path):
    runner = CliRunner()
    head = (
        "from __future__ import annotations\nimport dataclasses, sys\n"
        f"sys.path.insert(0, {str(ROOT / 'tests')!r})\nfrom test_problems import corridor, Agent\n"
        "@dataclasses.dataclass\nclass Helper:\n    x: int = 1\n"
    )
    good = tmp_path / "good.py"
    good.write_text(head + "PROBLEM = corridor()\n")
    r = runner.invoke(app, ["problem", str(good), "--method", "wq", "--seeds", "1", "--episodes", "2"])
    assert r.exit_code == 0, r.output  # a file with a dataclass and postponed annotations loads
    bad = tmp_path / "bad.py"
    bad.write_text(head + "PROBLEM = corridor(agents=(Agent('a', senses=(0,), reward=lambda s: s.info['nope']),))\n")
    r = runner.invoke(app, ["problem", str(bad), "--method", "wq", "--seeds", "1", "--episodes", "2"])
    assert r.exit_code == 2 and "agent a's reward raised KeyError" in r.output
    r = runner.invoke(app, ["problem", str(good), "--method", "wq", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "is a folder" in r.output
    nope = tmp_path / "nope.py"
    nope.write_text(head + "PROBLEM = corridor(program=None)\n")
    r = runner.invoke(app, ["problem", str(nope), "--method", "program"])
    assert r.exit_code == 2 and "needs the problem's fixed program" in r.output
    with pytest.raises(ProblemError, match="wrong type"):
        corridor(components=5).check()
    with pytest.raises(ProblemError, match="whole numbers"):
        learn(corridor(observe=lambda obs, env: (obs + 0.5,)), "wq", seed=1)


def _reference(nets) -> dict:
    """The nets' weights as float64 arrays per output (w1 [outputs, hidden, inputs], ...): the numpy reference."""
    m = nets.outputs
    arrays = {"w1": nets.W1[0, :, :, :m].transpose(2, 1, 0), "b1": nets.b1[0, :, :m].T, "w2": nets.w2[0, :, :m].T,
              "b2": nets.b2[0, :m]}  # fmt: skip
    return {k: v.astype(np.float64) for k, v in arrays.items()}


def _values(ref, offsets, x) -> np.ndarray:
    """The nets' outputs at components x, in numpy float64 (tanh)."""
    h = np.tanh(ref["w1"][:, :, offsets + np.asarray(x)].sum(axis=2) + ref["b1"])
    return (h * ref["w2"]).sum(axis=1) + ref["b2"]


def _update(ref, offsets, x, a: int, target: float, lr: float) -> None:
    """One SGD step of output a toward target on 0.5 err^2, in numpy float64: the reference of the replay."""
    hot = offsets + np.asarray(x)
    h = np.tanh(ref["w1"][a][:, hot].sum(axis=1) + ref["b1"][a])
    err = float(h @ ref["w2"][a] + ref["b2"][a]) - target
    dh = err * ref["w2"][a] * (1.0 - h * h)
    ref["w2"][a] -= lr * err * h
    ref["b2"][a] -= lr * err
    ref["w1"][a][:, hot] -= lr * dh[:, None]  # the one-hot inputs are distinct: one write each
    ref["b1"][a] -= lr * dh


def test_a_problems_nets_replay_as_the_reference_does():
    # q's nets replay a trial in the house robot's nets' kernels (wlcli/agents/nets.py, float32); the
    # numpy reference in float64, step by step, lands on the same weights to float32's rounding
    from wlcli.problems.core import _Nets

    comps, T = (4, 3, 5), 60
    g = np.random.default_rng(7)
    memory = [
        (tuple(int(g.integers(n)) for n in comps), int(g.integers(6)), float(g.normal()),
         tuple(int(g.integers(n)) for n in comps), float(g.choice([0.0, 0.6])))
        for _ in range(T)
    ]  # fmt: skip
    nets = _Nets(comps, 6, 7, np.random.default_rng(1))
    ref = _reference(nets)
    x = memory[0][0]
    np.testing.assert_allclose(nets.values(x), _values(ref, nets.offsets, x), rtol=0, atol=1e-6)
    assert nets.replay(memory, 3, 0.05)
    for _ in range(3):
        for x, a, reward, y, cont in reversed(memory):
            target = reward + (cont * float(_values(ref, nets.offsets, y).max()) if cont else 0.0)
            _update(ref, nets.offsets, x, a, target, 0.05)
    learnt = _reference(nets)
    for name in ("w1", "b1", "w2", "b2"):
        np.testing.assert_allclose(learnt[name], ref[name], rtol=0, atol=1e-5)
    assert not np.allclose(learnt["w2"], _reference(_Nets(comps, 6, 7, np.random.default_rng(1)))["w2"])  # it learnt
    assert (nets.W1[..., 6:] == 0).all() and (nets.w2[..., 6:] == 0).all()  # the lanes past the outputs stay 0
    assert nets.weights == 6 * (12 * 7 + 2 * 7 + 1)


def test_hierarchicals_agents_learn_at_reward_1_and_the_fixed_switch_is_obeyed():
    # Hierarchical Q-learning's agents learn their tables at strength 1 (§4), whatever the problem's
    # strengths; agent-hierarchy obeys the problem's fixed switch on every step.
    weak = corridor(agents=tuple(dataclasses.replace(a, strength=0.3) for a in corridor().agents))
    ones = corridor(agents=tuple(dataclasses.replace(a, strength=1.0) for a in corridor().agents))
    a, b = learn(weak, "hierarchical", seed=2), learn(ones, "hierarchical", seed=2)
    assert all(np.array_equal(x, y) for x, y in zip(a.q, b.q, strict=True))
    assert a.steps == weak.q_steps + weak.full and a.updates == weak.q_steps + 2 * weak.full
    right = corridor(hierarchy=lambda x: 1)
    ev = evaluate(right, learn(right, "agent-hierarchy", seed=2), seed=3, episodes=5)
    assert ev["win_share"] == {"left": 0.0, "right": 1.0}
    with pytest.raises(ProblemError, match="hierarchy"):
        learn(corridor(hierarchy=None), "agent-hierarchy", seed=1)
    bad = corridor(hierarchy=lambda x: 5)
    with pytest.raises(ProblemError, match="chose agent 5"):
        evaluate(bad, learn(bad, "agent-hierarchy", seed=1), seed=1, episodes=1)


def test_collective_unhappiness_obeys_the_agent_whose_rule_hurts_the_others_least():
    # §10: W_k(x) learns the summed loss of the others when k is obeyed; the lowest wins. Obeying
    # the right agent costs the left (worth 20 times more) dearly, so W_right ends above W_left
    # in the inner cells and the left agent is obeyed.
    from wlcli.problems.core import Learnt, choose

    p = corridor(w_steps=6000)
    learnt = learn(p, "collective-unhappiness", seed=1)
    assert (learnt.w[1][1:4] > learnt.w[0][1:4]).all()
    assert learnt.updates == p.q_steps + p.w_steps * 2  # the winner's Q write and the other's loss
    q = [np.array([[0.0, 1.0, 0.0]] * 5), np.array([[1.0, 0.0, 0.0]] * 5)]
    hand = Learnt("collective-unhappiness", q, [np.full(5, 3.0), np.full(5, -1.0)])
    assert choose(p, hand, (2,), np.random.default_rng(0), 3) == (LEFT, 1)  # the lowest W, agent 1's action


def test_memory_is_counted_as_for_the_house_robot():
    from wlcli.problems.ant import ANT
    from wlcli.problems.core import memory

    q = (20 + 18 + 20) * 9  # the three agents' Q tables
    assert memory(ANT, "wq", 9) == q == 522
    assert memory(ANT, "w-learning", 9) == q + 58 == memory(ANT, "collective-unhappiness", 9)
    assert memory(ANT, "q-table", 9) == memory(ANT, "q", 9) == 3600 * 9
    assert memory(ANT, "w-learning-full", 9) == memory(ANT, "hierarchical", 9) == q + 3 * 3600
    assert {m: memory(ANT, m, 9) for m in ("random", "program")} == {"random": 0, "program": 0}


def test_the_commands_take_a_problem(tmp_path):
    # wl evaluate / evolve / watch / compare --problem FILE run the problem's methods; a house robot
    # option beside --problem, an unknown problem or a method the problem has not are exit 2.
    import json

    runner = CliRunner()
    good = tmp_path / "corr.py"
    good.write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'tests')!r})\n"
        "from test_problems import corridor\nPROBLEM = corridor()\n"
    )
    r = runner.invoke(app, ["evaluate", "--problem", str(good), "--method", "negotiated", "--seed", "3",
                            "--episodes", "4", "--json", "--out", str(tmp_path / "ev")])  # fmt: skip
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    again = evaluate(corridor(), learn(corridor(), "negotiated", seed=3), seed=1003, episodes=4)
    assert out["mean_return"] == again["mean_return"] and out["rounds_per_step"] >= 1.0
    assert json.loads((tmp_path / "ev" / "result.json").read_text())["returns"] == again["returns"]
    r = runner.invoke(app, ["evolve", "--problem", str(good), "--method", "wq", "--population", "4",
                            "--generations", "1", "--out", str(tmp_path / "evo")])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "held-out mean return" in r.output and (tmp_path / "evo" / "generations.csv").read_text().count("\n") == 5
    r = runner.invoke(app, ["watch", "--problem", str(good), "--method", "hand-coded", "--steps", "3", "--fps", "0"])
    assert r.exit_code == 0, r.output
    assert "obeyed -" in r.output and "3 steps" in r.output
    r = runner.invoke(app, ["compare", "--problem", str(good), "--out", str(tmp_path / "tables")])
    assert r.exit_code == 0, r.output
    import pandas as pd

    tidy = pd.read_csv(tmp_path / "tables" / "corridor_world.csv")
    assert list(tidy.method.unique()) == list(METHODS) and (tidy.groupby("method").size() == 5).all()
    assert "Min Collective Unhappiness" in (tmp_path / "tables" / "corridor_world.md").read_text()
    for args, message in [
        (["evaluate", "--problem", str(good), "--method", "wq", "--world", "spec-1"], "--world: a house robot option"),
        (["evaluate", "--problem", "chess", "--method", "wq"], "--problem chess: allowed are house, ant"),
        (["evaluate", "--problem", str(good), "--method", "ppo"], "--method ppo: on problem corridor allowed"),
        (["evolve", "--problem", str(good), "--method", "q"], "allowed are wq, w-learning"),
        (["evaluate", "--problem", str(good)], "--method is needed"),
        (["evaluate", "--method", "wq", "--episodes", "3"], "--episodes: an option of --problem"),
    ]:
        r = runner.invoke(app, args)
        assert r.exit_code == 2 and message in r.output, (args, r.output)


def test_jobs_spread_over_processes_give_the_rows_run_in_order(tmp_path):
    import pandas as pd

    good = tmp_path / "corr.py"
    good.write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'tests')!r})\n"
        "from test_problems import corridor\nPROBLEM = corridor()\n"
    )
    methods, cols = ("wq", "q", "collective-unhappiness"), ["method", "seed", "mean_return", "lo", "hi", "memory"]
    here = compare(corridor(), methods, seeds=(1, 2), episodes=3, max_steps=30)
    spread = compare(corridor(), methods, seeds=(1, 2), episodes=3, max_steps=30, workers=2, spec=str(good))
    assert here[cols].equals(spread[cols])
    # W=Q and negotiated share one Q phase per seed in a job: the same rows as each learnt alone
    both = compare(corridor(), ("wq", "negotiated"), seeds=(1, 2), episodes=3, max_steps=30)
    alone = pd.concat([compare(corridor(), (m,), seeds=(k,), episodes=3, max_steps=30)
                       for m in ("wq", "negotiated") for k in (1, 2)], ignore_index=True)  # fmt: skip
    assert both[cols].equals(alone[cols]) and list(both.method) == ["wq", "wq", "negotiated", "negotiated"]
    with pytest.raises(ProblemError, match="made in code"):
        compare(corridor(), methods, seeds=(1,), workers=2)
    with pytest.raises(ProblemError, match="--executor 'dask'"):
        compare(corridor(), methods, seeds=(1,), executor="dask")


def test_the_problem_benchmark_times_the_env_and_both_loops():
    from wlcli.problems.bench import bench_problem

    out = bench_problem(corridor(), steps=300, repeats=2)
    assert out["problem"] == "corridor" and out["steps"] == 300 and out["repeats"] == 2
    rates = [out[k] for k in ("env_steps_per_s", "q_phase_steps_per_s", "held_out_steps_per_s")]
    assert all(np.isfinite(v) and v > 0 for v in rates)
    assert out["q_phase_over_env"] == pytest.approx(out["q_phase_steps_per_s"] / out["env_steps_per_s"])
    r = CliRunner().invoke(app, ["bench", "--problem", "chess"])
    assert r.exit_code == 2 and "--problem chess" in r.output


def test_wl_methods_lists_a_problems_methods_and_what_each_needs(tmp_path, monkeypatch):
    from wlcli.cli.console import console

    monkeypatch.setattr(console, "_width", 200)  # one line a row, whatever width an earlier test left it
    good = tmp_path / "corr.py"
    good.write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'tests')!r})\n"
        "from test_problems import corridor\nPROBLEM = corridor(hierarchy=None)\n"
    )
    r = CliRunner().invoke(app, ["methods", "--problem", str(good)], env={"COLUMNS": "200"})
    assert r.exit_code == 0, r.output
    assert all(m in r.output for m in METHODS)
    line = next(x for x in r.output.splitlines() if "agent-hierarchy" in x)
    assert "no: the problem gives no hierarchy" in line  # corridor(hierarchy=None) lacks the fixed switch
    assert "Min Collective Unhappiness" in r.output and "left (senses (0,), r 1)" in r.output
    r = CliRunner().invoke(app, ["methods", "--problem", str(good), "--world", "open"])
    assert r.exit_code == 2 and "--world: a house robot option" in r.output


def test_a_problems_methods_are_the_registrys_and_its_full_space_ones_are_marked_there():
    # One list of methods: every method a problem runs is the registry's (its fixed program, `program`,
    # standing for the house's hand-coded one), and the registry says which learn over the whole
    # observation.
    from wlcli.problems.core import FULL_SPACE
    from wlcli.selection.registry import METHODS as REGISTRY

    assert set(METHODS) - set(REGISTRY) == {"program"}
    assert FULL_SPACE == ("q-table", "q", "hierarchical", "w-learning-full")
    assert all(REGISTRY[m].full_space == (m in FULL_SPACE) for m in METHODS if m != "program")
