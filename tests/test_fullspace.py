"""The full-space methods (q, hierarchical, w-learning-full, q-table): nets, replay, accounting, CLI."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.experiment.collection import SCALES, evaluate, learn, summary
from wlcli.families.fullspace import kernels as FK
from wlcli.families.fullspace.nets import N_INPUTS, NetStack, hot_indices
from wlcli.selection.registry import get_method
from wlcli.world.engine import STATE_NVEC, one_hot

runner = CliRunner()
QUICK_LEARN, QUICK_PROTOCOL = SCALES["quick"]
PAPER_R = np.array([0.67, 0.01, 0.80, 0.08, 0.14, 0.60, 0.21, 1.00])
FULL = ("q", "hierarchical", "w-learning-full", "q-table")


def _states(rng, shape):
    return rng.integers(0, STATE_NVEC, shape + (8,))


def _nets(C, M, seed=0, activation="tanh"):
    return NetStack.create(
        C, M, 10, init=0.1, rngs=[np.random.default_rng(seed + c) for c in range(C)], activation=activation
    )


def test_one_hot_has_57_units_one_hot_per_component():
    obs = _states(np.random.default_rng(0), (500,))
    code = one_hot(obs)
    assert code.shape == (500, N_INPUTS) == (500, 57)
    edges = np.concatenate([[0], np.cumsum(STATE_NVEC)])
    for j in range(8):
        block = code[:, edges[j] : edges[j + 1]]
        assert (block.sum(1) == 1).all()
        assert (block.argmax(1) == obs[:, j]).all()
    # the replay kernels' hot indices name exactly the units that are 1
    hot = hot_indices(obs)
    assert (np.take_along_axis(code, hot, 1) == 1).all() and code.sum() == hot.size


def _plain_values(nets: NetStack, obs) -> np.ndarray:
    """Every net's output at obs [C, N, 8] from the 57-unit one-hot code, in float64 with math.tanh."""
    W1, b1, w2, b2 = (t.numpy().astype(np.float64) for t in (nets.W1, nets.b1, nets.w2, nets.b2))
    code = one_hot(obs.reshape(-1, 8)).reshape(obs.shape[0], obs.shape[1], N_INPUTS)
    z = np.einsum("cnd,cdhm->cnhm", code, W1) + b1[:, None]
    h = np.tanh(z) if nets.activation == "tanh" else np.maximum(z, 0.0)
    return (h * w2[:, None]).sum(2) + b2[:, None]


# float32 arithmetic and a tanh within 6 units in the last place: outputs of size ~1 agree to this
VALUE_TOL = 2e-6


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_values_of_hot_indices_are_those_of_the_one_hot_code_and_build_no_graph(activation):
    rng = np.random.default_rng(4)
    obs = _states(rng, (3, 7))
    for M in (5, 8, 9):  # one, one and two vectors of lanes: the padded lanes are never read
        nets = _nets(3, M, activation=activation)
        want = _plain_values(nets, obs)
        got = nets.values_obs(obs)
        assert got.dtype == torch.float32 and got.shape == (3, 7, M)
        assert np.abs(got.numpy() - want).max() < VALUE_TOL
        assert torch.equal(nets.values_hot(hot_indices(obs)), got)
        torch_side = nets.values_torch(torch.from_numpy(hot_indices(obs)))
        assert np.abs(torch_side.numpy() - got.numpy()).max() < VALUE_TOL
    # tensors that require grad are detached: the replays write them in place, and no graph grows
    leaf = NetStack(*(t.clone().requires_grad_(True) for t in (nets.W1, nets.b1, nets.w2, nets.b2)), nets.activation)
    out = leaf.values_obs(obs)
    assert not out.requires_grad and torch.equal(out, got)
    leaf.replay_q(
        hot_indices(obs), np.zeros((3, 7), np.int64), np.ones((3, 7)), hot_indices(obs), sweeps=1, lr=0.01, gamma=0.9
    )
    assert not torch.equal(leaf.values_obs(obs), got)


def test_a_net_learns_a_known_mapping():
    rng = np.random.default_rng(1)
    obs = _states(rng, (1, 3000))
    target = (obs[..., 0] == 8) * 1.0 - (obs[..., 6] < 4) * 0.5  # dirt here, fire in the north
    nets = _nets(1, 1)
    A = np.zeros((1, 3000), np.int64)
    nets.replay_q(hot_indices(obs), A, target, hot_indices(obs), sweeps=40, lr=0.05, gamma=0.0)  # gamma 0: regression
    test = _states(rng, (1, 1000))
    want = (test[..., 0] == 8) * 1.0 - (test[..., 6] < 4) * 0.5
    got = nets.values_obs(test)[0, :, 0].numpy()
    assert np.abs(got - want[0]).max() < 0.1


def _reference_sweep(nets: NetStack, X, A, R, Y, lr, gamma, order):
    """One replay sweep written plainly with the 57-vectors in float64, experiences in `order`."""
    W1, b1, w2, b2 = (t[0].numpy().astype(np.float64) for t in (nets.W1, nets.b1, nets.w2, nets.b2))
    code = lambda hot: np.bincount(hot, minlength=N_INPUTS).astype(np.float64)  # noqa: E731
    M = b2.shape[0]
    for t in order:
        y = code(Y[0, t])
        target = R[0, t] + gamma * max(float(np.tanh(y @ W1[:, :, m] + b1[:, m]) @ w2[:, m] + b2[m]) for m in range(M))
        a, x = A[0, t], code(X[0, t])
        h = np.tanh(x @ W1[:, :, a] + b1[:, a])
        err = target - float(h @ w2[:, a] + b2[a])
        g = lr * err * w2[:, a] * (1 - h * h)
        w2[:, a] += lr * err * h
        b1[:, a] += g
        W1[:, :, a] += np.outer(x, g)
        b2[a] += lr * err
    return W1


def test_backward_replay_visits_experiences_last_to_first():
    rng = np.random.default_rng(2)
    T = 30
    X, Y = hot_indices(_states(rng, (1, T))), hot_indices(_states(rng, (1, T)))
    Y[0, :-1] = X[0, 1:]  # a trajectory: each y is the next x
    A, R = rng.integers(0, 9, (1, T)), rng.normal(size=(1, T))
    nets = _nets(1, 9, seed=3)
    backward = _reference_sweep(nets, X, A, R, Y, 0.3, 0.6, reversed(range(T)))
    forward = _reference_sweep(nets, X, A, R, Y, 0.3, 0.6, range(T))
    writes, status = nets.replay_q(X, A, R, Y, sweeps=1, lr=0.3, gamma=0.6)
    assert writes[0] == T and status[0] == -1
    got = nets.W1[0].numpy()
    assert np.abs(got - backward).max() < 1e-4 < np.abs(got - forward).max()


# The torch path (other devices) against the compiled one on the CPU: both float32, the same order
# of every sum, torch's tanh against ours (<= 6 units in the last place); after 2 x 60 updates
# the weights (of size ~0.1) agree to this.
REPLAY_TOL = 1e-5


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_compiled_replay_equals_the_torch_reference(activation):
    rng = np.random.default_rng(4)
    C, T = 3, 60
    X, Y = hot_indices(_states(rng, (C, T))), hot_indices(_states(rng, (C, T)))
    A, R = rng.integers(0, 9, (C, T)), rng.normal(size=(C, T))
    a, b = _nets(C, 9, activation=activation), _nets(C, 9, activation=activation)
    a.replay_q(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.6, threads=2)
    b._replay_q_torch(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.6, writes=np.zeros(C, np.int64), status=np.full(C, -1))
    for p, q in zip((a.W1, a.b1, a.w2, a.b2), (b.W1, b.b1, b.w2, b.b2)):
        assert (p - q).abs().max() < REPLAY_TOL and not torch.equal(p, _nets(C, 9).W1 if p.dim() == 4 else p * 0)
    KW, D = rng.integers(0, 8, (C, T)), rng.normal(size=(C, T, 8))
    a, b = _nets(C, 8, activation=activation), _nets(C, 8, activation=activation)
    wa, _ = a.replay_w(X.astype(np.uint8), KW, D, sweeps=2, lr=0.05)
    wb, _ = b._replay_w_torch(
        X.astype(np.uint8),
        KW,
        D.astype(np.float32),
        sweeps=2,
        lr=0.05,
        writes=np.zeros(C, np.int64),
        status=np.full(C, -1),
    )
    assert (wa == wb).all() and (wa == 2 * T * 7).all()  # every agent but the winner, each step
    for p, q in zip((a.W1, a.b1, a.w2, a.b2), (b.W1, b.b1, b.w2, b.b2)):
        assert (p - q).abs().max() < REPLAY_TOL


def test_the_winners_net_is_left_as_it_was():
    rng = np.random.default_rng(5)
    X = hot_indices(_states(rng, (1, 40)))
    nets = _nets(1, 8)
    before = [t.clone() for t in (nets.W1, nets.b1, nets.w2, nets.b2)]
    nets.replay_w(X, np.full((1, 40), 3), rng.normal(size=(1, 40, 8)), sweeps=2, lr=0.1)
    after = (nets.W1, nets.b1, nets.w2, nets.b2)
    assert all(torch.equal(x[..., 3], y[..., 3]) for x, y in zip(before, after))
    assert not torch.equal(before[0][..., 2], after[0][..., 2])


def test_saved_nets_of_the_old_layout_load_as_the_same_nets():
    nets = _nets(2, 9)
    new = nets.arrays("net_")
    old = {  # a run made before issue 19: nets first, float64
        "net_W1": new["net_W1"].transpose(0, 3, 1, 2).astype(np.float64),
        "net_b1": new["net_b1"].transpose(0, 2, 1).astype(np.float64),
        "net_w2": new["net_w2"].transpose(0, 2, 1).astype(np.float64),
        "net_b2": new["net_b2"].astype(np.float64),
    }
    again = NetStack.from_arrays(old, "net_", "tanh")
    assert all(
        torch.equal(x, y)
        for x, y in zip((nets.W1, nets.b1, nets.w2, nets.b2), (again.W1, again.b1, again.w2, again.b2))
    )


PAPER_MEMORY = {"q": 10_800_000, "hierarchical": 6_000_990, "w-learning-full": 9_601_440, "q-table": 10_800_000}
PARAMETERS = {
    "q": 9 * (57 * 10 + 10 + 10 + 1),
    "hierarchical": 990 + 5 * 591,
    "w-learning-full": 1440 + 8 * 591,
    "q-table": 10_800_000,
}
UPDATES = {"q": 1, "hierarchical": 2, "w-learning-full": 2, "q-table": 1}
SMALL = replace(QUICK_LEARN, trials=3, trial_steps=200, sweeps=2, wfull_steps=1000, wfull_sweeps=2, q_steps=2000)


@pytest.fixture(scope="module")
def small_runs():
    out = {}
    for name in FULL:
        m = get_method(name)
        learnt = learn(m, PAPER_R, WorldConfig(), replace(SMALL, table_steps=50_000), seed=6)
        ev = evaluate(m, learnt, WorldConfig(), QUICK_PROTOCOL, seed=6)
        out[name] = (learnt, summary(m, learnt, ev, 0, 6))
    return out


@pytest.mark.parametrize("name", FULL)
def test_memory_parameters_and_updates_are_counted(name, small_runs):
    learnt, out = small_runs[name]
    assert out["memory"] == PAPER_MEMORY[name]
    assert out["parameters"] == PARAMETERS[name]
    assert out["updates_learning"] == UPDATES[name]
    assert out["updates_exploiting"] == 0
    if name in ("q", "hierarchical"):
        assert out["replay_updates"] == SMALL.trials * SMALL.trial_steps * SMALL.sweeps
    if name == "w-learning-full":
        assert out["replay_updates"] == SMALL.wfull_steps * SMALL.wfull_sweeps * 7
        assert out["paper"]["memory"] == 9_601_440
    if name in ("hierarchical", "w-learning-full"):
        assert sum(out["win_share"].values()) == pytest.approx(1.0)
    if name == "hierarchical":  # the switch obeys only its five agents
        assert out["win_share"]["A_c"] == out["win_share"]["A_w"] == out["win_share"]["A_u"] == 0


@pytest.mark.parametrize("name", FULL)
def test_same_seed_same_weights_and_score(name, small_runs):
    m = get_method(name)
    learnt, out = small_runs[name]
    again = learn(m, PAPER_R, WorldConfig(), replace(SMALL, table_steps=50_000), seed=6)
    for key, value in learnt.extra.items():
        assert np.array_equal(value, again.extra[key]), key
    assert np.array_equal(learnt.q, again.q)
    ev = evaluate(m, again, WorldConfig(), QUICK_PROTOCOL, seed=6)
    assert summary(m, again, ev, 0, 6)["scores"] == out["scores"]
    other = learn(m, PAPER_R, WorldConfig(), replace(SMALL, table_steps=50_000), seed=7)
    key = "table" if name == "q-table" else "net_W1"
    assert not np.array_equal(learnt.extra[key], other.extra[key])


# Margins in points per 100 steps over `random` on the same houses, at the quick scale (q-table:
# 2 million steps). Measured over seeds 1-3 (docs/neural.md): q +5..+8, hierarchical +7..+12,
# w-learning-full +5..+25, q-table at 2M steps +6.
MARGINS = {"q": 3.0, "hierarchical": 4.0, "w-learning-full": 3.0, "q-table": 3.0}


@pytest.mark.parametrize("name", FULL)
def test_a_short_run_beats_random(name):
    world, learning = WorldConfig(), replace(QUICK_LEARN, table_steps=2_000_000)
    rand = get_method("random")
    floor = evaluate(rand, learn(rand, PAPER_R, world, learning, 1), world, QUICK_PROTOCOL, 1).scores.mean()
    m = get_method(name)
    learnt = learn(m, PAPER_R, world, learning, 1)
    score = evaluate(m, learnt, world, QUICK_PROTOCOL, 1).scores.mean()
    assert score > floor + MARGINS[name], (score, floor)


def test_a_diverging_net_stops_with_method_step_and_rate():
    m = get_method("q")
    with pytest.raises(
        WlError, match=r"q: .*NaN or infinite at update \d+ of replay sweep \d+ \(trial \d+.*net_lr=1000000.0"
    ):
        learn(m, PAPER_R, WorldConfig(), replace(SMALL, net_lr=1e6), seed=1)


def test_nan_status_is_reported_by_the_kernel():
    nets = _nets(1, 9)
    X = hot_indices(_states(np.random.default_rng(0), (1, 5)))
    R = np.array([[0.0, 0.0, np.nan, 0.0, 0.0]])
    writes, status = nets.replay_q(X, np.zeros((1, 5), np.int64), R, X, sweeps=3, lr=0.1, gamma=0.6)
    assert status[0] == 2 and writes[0] == 2  # backward: t = 4, 3 written, then t = 2 fails
    w_nets = _nets(1, 8)
    D = np.zeros((1, 5, 8))
    D[0, 1, 4] = np.inf
    writes, status = w_nets.replay_w(X, np.zeros((1, 5), np.int64), D, sweeps=3, lr=0.1)
    assert status[0] == 3 and writes[0] == 3 * 7  # t = 4, 3, 2 written, then t = 1 fails


def test_full_index_is_the_mixed_radix_of_the_state():
    obs = _states(np.random.default_rng(0), (200,))
    want = np.ravel_multi_index(tuple(obs.T), tuple(STATE_NVEC))
    got = np.array([FK.full_index(obs, b) for b in range(200)])
    assert (got == want).all() and want.max() < 1_200_000


def test_train_evaluate_cli_for_a_full_space_method(tmp_path):
    folder = tmp_path / "run"
    sets = ["--set", "learn.trials=2", "--set", "learn.sweeps=2", "--set", "learn.trial_steps=100"]
    result = runner.invoke(
        app, ["train", "-m", "q", "--scale", "quick", "--device", "cpu", "--out", str(folder), *sets]
    )
    assert result.exit_code == 0, result.output
    saved = json.loads((folder / "config.json").read_text())
    assert saved["learn"]["trials"] == 2 and saved["sets"] == sets[1::2]
    result = runner.invoke(app, ["evaluate", "--run", str(folder), "--scale", "quick", "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    # `--method q` learns with q's own recipe's [learn] (its tuned hidden units), not the bare defaults
    from wlcli.recipe import load_recipe

    h = saved["learn"]["hidden"]
    assert h == load_recipe("q").learn["hidden"]
    assert out["method"] == "q" and out["parameters"] == 9 * (57 * h + h + h + 1) and out["memory"] == 10_800_000
    assert out["replay_updates"] == 2 * 100 * 2


@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "learn.net_lr=-1"], "net_lr"),
        (["--set", "learn.activation=sigmoid"], "tanh, relu"),
        (["--set", "nosection.x=1"], "SECTION.KEY=VALUE"),
        (["--device", "warp-drive"], "torch device"),
    ],
)
def test_bad_full_space_options_exit_2(args, message):
    result = runner.invoke(app, ["evaluate", "-m", "q", "--scale", "quick", *args])
    assert result.exit_code == 2
    assert message in result.output and "Traceback" not in result.output


def test_frozen_targets_read_the_nets_as_they_stood_at_the_sweeps_start():
    rng = np.random.default_rng(8)
    C, T = 2, 80
    X, Y = hot_indices(_states(rng, (C, T))), hot_indices(_states(rng, (C, T)))
    A, R = rng.integers(0, 9, (C, T)), rng.normal(size=(C, T))
    live, frozen, reference = _nets(C, 9), _nets(C, 9), _nets(C, 9)
    live.replay_q(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.6)
    frozen.replay_q(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.6, frozen=True)
    reference._replay_q_torch(
        X, A, R, Y, sweeps=2, lr=0.05, gamma=0.6, writes=np.zeros(C, np.int64), status=np.full(C, -1), frozen=True
    )
    assert (frozen.W1 - reference.W1).abs().max() < REPLAY_TOL
    assert (frozen.W1 - live.W1).abs().max() > 100 * REPLAY_TOL
    # with gamma 0 the targets read no net: frozen or live, the same updates
    a, b = _nets(C, 9), _nets(C, 9)
    a.replay_q(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.0)
    b.replay_q(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.0, frozen=True)
    assert torch.equal(a.W1, b.W1)


def test_the_replay_memory_keeps_the_last_trials_oldest_first():
    from wlcli.families.fullspace.methods import remember

    def trial(k):
        return (np.full((2, 3, 8), k), np.full((2, 3), k), np.full((2, 3), float(k)), np.full((2, 3, 8), k))

    memory = None
    for k in range(1, 6):
        memory = remember(memory, trial(k), 3)
        assert memory[1].shape == (2, 3 * min(k, 3))
    assert list(memory[1][0]) == [3, 3, 3, 4, 4, 4, 5, 5, 5] and (memory[0][:, -3:] == 5).all()
    one = remember(memory, trial(9), 1)
    assert list(one[1][0]) == [9, 9, 9]


@pytest.mark.parametrize("n_hot", [3, 11])
def test_the_replays_take_any_number_of_hot_units(n_hot):
    # a problem's nets have a hot unit per component of its own (not the house's 8): the compiled
    # replays and values loop over them, equal to the torch reference as the house's 8 are
    rng = np.random.default_rng(n_hot)
    C, T = 2, 40

    def hot(shape):  # n_hot distinct input rows a step, as the units of n_hot components are
        return np.stack([rng.choice(N_INPUTS, n_hot, replace=False) for _ in range(int(np.prod(shape)))]).reshape(
            shape + (n_hot,)
        )

    X, Y = hot((C, T)), hot((C, T))
    A, R = rng.integers(0, 9, (C, T)), rng.normal(size=(C, T))
    for activation in ("tanh", "relu"):
        a, b = _nets(C, 9, activation=activation), _nets(C, 9, activation=activation)
        a.replay_q(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.6)
        b._replay_q_torch(X, A, R, Y, sweeps=2, lr=0.05, gamma=0.6, writes=np.zeros(C, np.int64), status=np.full(C, -1))
        for p, q in zip((a.W1, a.b1, a.w2, a.b2), (b.W1, b.b1, b.w2, b.b2)):
            assert (p - q).abs().max() < REPLAY_TOL
        assert not torch.equal(a.W1, _nets(C, 9, activation=activation).W1)  # it learnt
        assert (a.values_hot(X) - a.values_torch(torch.from_numpy(X))).abs().max() < REPLAY_TOL
        KW, D = rng.integers(0, 8, (C, T)), rng.normal(size=(C, T, 8)).astype(np.float32)
        a, b = _nets(C, 8, activation=activation), _nets(C, 8, activation=activation)
        a.replay_w(X, KW, D, sweeps=2, lr=0.05)
        b._replay_w_torch(X, KW, D, sweeps=2, lr=0.05, writes=np.zeros(C, np.int64), status=np.full(C, -1))
        for p, q in zip((a.W1, a.b1, a.w2, a.b2), (b.W1, b.b1, b.w2, b.b2)):
            assert (p - q).abs().max() < REPLAY_TOL
