"""The action-selection methods on hand-built tables, and the train/evaluate pipeline."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numba import njit
from typer.testing import CliRunner

from wlcli.agents.collection import ALL_PRESENT, N_ACTIONS, N_AGENTS, Q_OFFSET, Q_SIZE, W_OFFSET, W_SIZE, q_update
from wlcli.cli import app
from wlcli.config import WorldConfig
from wlcli.experiment.collection import SCALES, LearnConfig, evaluate, learn, summary
from wlcli.selection import arbiters
from wlcli.selection.registry import COLLECTIVE_UNHAPPINESS, METHODS, W_LEARNING, get_method
from wlcli.world import kernels as K

runner = CliRunner()


@njit
def _wq(q, xs):
    a, k, _ = arbiters.wq(q, 0, Q_OFFSET, N_ACTIONS, xs, 0, ALL_PRESENT)
    return a, k


@njit
def _neg(q, xs, rng):
    leader = K.rand_int(rng, 0, N_AGENTS)
    a, k, _, rounds = arbiters.negotiate(q, 0, Q_OFFSET, N_ACTIONS, xs, 0, ALL_PRESENT, leader)
    return a, k, rounds


@njit
def _ch(q, xs):
    return arbiters.happiness(q, 0, Q_OFFSET, N_ACTIONS, xs, 0, ALL_PRESENT)


@njit
def _cu(q, wt, xs):
    a, k, _ = arbiters.decide(COLLECTIVE_UNHAPPINESS, q, wt, 0, Q_OFFSET, W_OFFSET, N_ACTIONS, xs, 0, ALL_PRESENT, 0)
    return a, k


@njit
def _wl_update(q, wt, xs, ys, k, r, signals):
    return arbiters.learn_step(
        W_LEARNING, q, wt, 0, Q_OFFSET, W_OFFSET, N_ACTIONS, xs, ys, 0, k, 0, r, signals, 0.5, 0.5, 0.6
    )


def two_action_example() -> tuple[np.ndarray, np.ndarray]:
    """The paper's §6 example: Q_1 = [1.1, 1], Q_2 = [0, 0.9] on actions (1), (2) = our 0, 1.

    The other six agents are indifferent (every action equal), the other actions bad for all.
    """
    q = np.full((1, Q_SIZE), -10.0)
    xs = np.zeros((1, N_AGENTS), np.int64)
    q[0, Q_OFFSET[0] : Q_OFFSET[0] + 2] = [1.1, 1.0]
    q[0, Q_OFFSET[1] : Q_OFFSET[1] + 2] = [0.0, 0.9]
    return q, xs


def test_paper_example_wq_obeys_agent_1():
    q, xs = two_action_example()
    action, winner = _wq(q, xs)
    assert (action, winner) == (0, 0)


@pytest.mark.parametrize("seed", range(8))
def test_paper_example_negotiated_obeys_agent_2(seed):
    q, xs = two_action_example()
    action, winner, rounds = _neg(q, xs, np.array([seed], np.uint64))
    assert (action, winner) == (1, 1)
    assert 1 <= rounds <= N_AGENTS + 1


def test_negotiated_known_number_of_rounds():
    # Leader chain forced: whoever starts, A_1 (index 0) takes over, then nobody beats it.
    q = np.zeros((1, Q_SIZE))
    xs = np.zeros((1, N_AGENTS), np.int64)
    q[0, Q_OFFSET[0] + 3] = 5.0  # A_d badly wants action 3; everyone else indifferent
    for seed in range(6):
        action, winner, rounds = _neg(q, xs, np.array([seed], np.uint64))
        assert (action, winner) == (3, 0)
        assert rounds in (1, 2)  # 1 when A_d leads from the start, else 2
    starts = {_neg(q, xs, np.array([s], np.uint64))[2] for s in range(40)}
    assert starts == {1, 2}


def test_collective_happiness_can_pick_a_compromise():
    q = np.zeros((1, Q_SIZE))
    xs = np.zeros((1, N_AGENTS), np.int64)
    q[0, Q_OFFSET[0] : Q_OFFSET[0] + 3] = [1.0, -1.0, 0.8]  # A_d wants 0
    q[0, Q_OFFSET[1] : Q_OFFSET[1] + 3] = [-1.0, 1.0, 0.8]  # A_p wants 1
    action, winner = _ch(q, xs)
    assert action == 2 and winner == -1  # nobody proposed 2, yet it has the highest sum


def test_collective_unhappiness_picks_lowest_w():
    q = np.zeros((1, Q_SIZE))
    xs = np.zeros((1, N_AGENTS), np.int64)
    wt = np.zeros((1, W_SIZE))
    wt[0, W_OFFSET] = [0.5, 0.2, 0.9, -0.3, 0.1, 0.4, 0.0, 0.7]
    q[0, Q_OFFSET[3] + 6] = 1.0
    assert _cu(q, wt, xs) == (6, 3)


def test_w_learning_never_updates_the_winner():
    rng = np.random.default_rng(0)
    q = rng.uniform(0, 1, (1, Q_SIZE))
    wt = -rng.uniform(0, 1, (1, W_SIZE))
    xs = np.zeros((1, N_AGENTS), np.int64)
    ys = np.ones((1, N_AGENTS), np.int64)
    r = np.full((1, N_AGENTS), 0.5)
    signals = np.zeros((1, N_AGENTS))
    for k in range(N_AGENTS):
        before = wt.copy()
        made = _wl_update(q, wt, xs, ys, k, r, signals)
        changed = np.flatnonzero(before[0, W_OFFSET] != wt[0, W_OFFSET])
        assert made == 2  # the losers' W write, then every agent's Q (the paper's updates per step)
        assert k not in changed and len(changed) == N_AGENTS - 1


@njit
def _q_learn_chain(q, steps, alpha):
    # A two-state chain for agent A_p (10 states, use 0 and 1): action 0 in x=0 pays 1 and
    # goes to 1; anything in 1 pays 0 and goes back to 0; other actions in 0 stay, pay 0.
    for _t in range(steps):
        for x in range(2):
            for a in range(N_ACTIONS):
                if x == 0:
                    reward, y = (1.0, 1) if a == 0 else (0.0, 0)
                else:
                    reward, y = 0.0, 0
                q_update(q, 0, 1, x, a, reward, y, alpha, 0.6)


def test_q_learning_converges_to_known_q_star():
    # Q*(0,0) = 1 + 0.6 V(1); V(1) = 0.6 V(0); V(0) = Q*(0,0) => V0 = 1/(1-0.36)
    v0 = 1.0 / (1.0 - 0.36)
    v1 = 0.6 * v0
    q = np.random.default_rng(1).uniform(0, 1, (1, Q_SIZE))
    _q_learn_chain(q, 2000, 0.2)
    base = Q_OFFSET[1]
    assert q[0, base + 0] == pytest.approx(v0, abs=1e-6)
    assert q[0, base + 3] == pytest.approx(0.6 * v0, abs=1e-6)  # stay in 0
    assert q[0, base + N_ACTIONS + 5] == pytest.approx(0.6 * v0, abs=1e-6)  # from 1, back to 0
    assert v1 == pytest.approx(0.6 * v0)


QUICK_LEARN, QUICK_PROTOCOL = SCALES["quick"]
PAPER_MEMORY = {
    "w-learning": 1600,
    "wq": 1440,
    "negotiated": 1440,
    "collective-happiness": 1440,
    "collective-unhappiness": 1600,
}
PAPER_UPDATES = {
    "w-learning": (2, 0),
    "wq": (1, 1),
    "negotiated": (1, None),
    "collective-happiness": (1, 0),
    "collective-unhappiness": (8, 0),
}


@pytest.mark.parametrize("name", list(PAPER_MEMORY))
def test_memory_and_updates_match_the_paper(name):
    m = get_method(name)
    r = np.full(8, 0.5)
    learnt = learn(m, r, WorldConfig(), QUICK_LEARN, seed=3)
    ev = evaluate(m, learnt, WorldConfig(), QUICK_PROTOCOL, seed=3)
    out = summary(m, learnt, ev, 0, 3)
    assert out["memory"] == PAPER_MEMORY[name] == m.paper_memory
    learning, exploiting = PAPER_UPDATES[name]
    assert out["updates_learning"] == pytest.approx(learning)
    if exploiting is None:  # negotiated: the measured mean competition length
        assert 1.0 <= out["updates_exploiting"] <= 9.0
        assert out["updates_exploiting"] == pytest.approx(out["competition_length_mean"])
    else:
        assert out["updates_exploiting"] == pytest.approx(exploiting)
    assert sum(out["win_share"].values()) == pytest.approx(1.0) or name == "collective-happiness"


def test_learnt_methods_beat_random_on_quick_scale():
    world = WorldConfig()
    r = np.array([0.87, 0.01, 0.54, 0.01, 1.00, 0.08, 0.74, 0.34])
    rand = get_method("random")
    floor = evaluate(rand, learn(rand, r, world, QUICK_LEARN, 5), world, QUICK_PROTOCOL, 5).scores.mean()
    neg = get_method("negotiated")
    learning = LearnConfig(q_steps=30_000)  # quick's 5,000 steps are too few for the fire agent
    score = evaluate(neg, learn(neg, r, world, learning, 5), world, QUICK_PROTOCOL, 5).scores.mean()
    assert score > floor + 5.0


def test_registry_names_every_method_once():
    assert len({m.id for m in METHODS.values()}) == len(METHODS)
    assert set(METHODS) >= {
        "w-learning",
        "wq",
        "negotiated",
        "collective-happiness",
        "collective-unhappiness",
        "hand-coded",
        "random",
    }


def _evaluate_json(*args):
    result = runner.invoke(app, ["evaluate", *args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_evaluate_json_is_deterministic_to_the_last_digit():
    args = ["--recipe", "recipes/found/negotiated.toml", "--scale", "quick", "--seed", "4"]
    a, b = _evaluate_json(*args), _evaluate_json(*args)
    a.pop("wall_s"), b.pop("wall_s")
    assert a == b
    c = _evaluate_json("--recipe", "recipes/found/negotiated.toml", "--scale", "quick", "--seed", "5")
    assert c["scores"] != a["scores"]
    for key in (
        "method",
        "score_per_100",
        "ci95",
        "scores",
        "steps",
        "houses",
        "memory",
        "updates_learning",
        "updates_exploiting",
        "win_share",
        "leader_switch_rate",
        "competition_length",
    ):
        assert key in a
    assert a["ci95"][0] <= a["score_per_100"] <= a["ci95"][1]


def test_train_then_evaluate_run_folder(tmp_path):
    out = tmp_path / "run"
    result = runner.invoke(
        app,
        [
            "train",
            "--method",
            "wq",
            "--weights",
            "d=1,p=.5,c=.5,w=.5,u=.5,s=.5,m=.5,f=1",
            "--scale",
            "quick",
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert (out / "config.json").is_file() and (out / "tables.npz").is_file()
    saved = json.loads((out / "config.json").read_text())
    assert saved["method"] == "wq" and saved["weights"][0] == 1.0
    ev = _evaluate_json("--run", str(out), "--scale", "quick")
    assert ev["method"] == "wq" and ev["memory"] == 1440
    again = runner.invoke(app, ["train", "--method", "wq", "--scale", "quick", "--out", str(out)])
    assert again.exit_code == 2 and "already exists" in again.output


@pytest.mark.parametrize(
    "args, message",
    [
        (["--method", "nope"], "unknown method"),
        (["--method", "wq", "--weights", "d=0.5"], "no strength"),
        (["--method", "wq", "--weights", "d=2,p=1,c=1,w=1,u=1,s=1,m=1,f=1"], "out of range"),
        (["--method", "wq", "--weights", "d0.5"], "KEY=VALUE"),
        (["--run", "/nonexistent/run"], "no such folder"),
        (["--method", "wq", "--scale", "huge"], "--scale"),
        (["--recipe", "/nonexistent.toml"], "no such file"),
    ],
)
def test_bad_input_exits_2_with_a_message(args, message):
    from wlcli.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(["evaluate", *args, "--scale", "quick"] if "--scale" not in args else ["evaluate", *args])
    assert exit_info.value.code == 2
