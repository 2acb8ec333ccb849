"""The peer row (issue 21): Stable-Baselines3's DQN on wl/HouseRobot-v0, at a tiny budget."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.families.fullspace.nets import N_INPUTS, hot_indices
from wlcli.learning import Protocol

pytest.importorskip("stable_baselines3")  # `make test` installs the [peers] extra; a bare install skips

from wlcli.peers import sb3  # noqa: E402

runner = CliRunner()
TINY = Protocol(steps=300, houses=5, repeats=2)


def test_the_one_hot_code_is_the_one_our_nets_read():
    obs = np.array([[0, 1, 9, 8, 3, 2, 9, 1], [9, 0, 0, 0, 0, 0, 0, 0]])
    code = sb3.one_hot(obs)
    assert code.shape == (2, N_INPUTS) and code.dtype == np.float32
    assert (code.sum(axis=1) == 8).all()
    for row, idx in zip(code, hot_indices(obs)):
        assert set(np.flatnonzero(row)) == set(idx)


def test_the_env_gives_one_hot_observations_and_episodes_of_trial_length():
    env = sb3.make_env(WorldConfig(), episode_steps=7)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (N_INPUTS,) and obs.sum() == 8
    for _t in range(7):
        obs, reward, terminated, truncated, _ = env.step(8)
    assert truncated and not terminated


def test_same_seed_same_row_and_another_seed_another():
    world = WorldConfig()
    a = sb3.score_dqn(sb3.train_dqn(world, 300, seed=1, learning_starts=50), world, TINY, 1)
    b = sb3.score_dqn(sb3.train_dqn(world, 300, seed=1, learning_starts=50), world, TINY, 1)
    c = sb3.score_dqn(sb3.train_dqn(world, 300, seed=2, learning_starts=50), world, TINY, 2)
    assert a["scores"] == b["scores"] and a["scores"] != c["scores"]
    assert len(a["scores"]) == TINY.repeats and a["ci95"][0] <= a["score_per_100"] <= a["ci95"][1]
    assert a["parameters"] == (N_INPUTS * 64 + 64) + (64 * 64 + 64) + (64 * 9 + 9)  # MlpPolicy 64-64


def test_training_writes_nothing_to_the_temp_dir(tmp_path, monkeypatch):
    import tempfile

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    # torch keeps its compile cache under the temp dir too, made by whichever test first touches it:
    # give it its own, so this test sees SB3's writes alone, in any order the suite runs in
    monkeypatch.setenv("TORCHINDUCTOR_CACHE_DIR", str(tmp_path / "inductor"))
    assert tempfile.gettempdir() == str(scratch)
    sb3.train_dqn(WorldConfig(), 100, seed=1, learning_starts=50)
    assert list(scratch.iterdir()) == []  # SB3's default logger would leave an SB3-<time> folder


def test_wl_peer_writes_one_record_per_seed(tmp_path):
    args = ["peer", "--seeds", "1", "--budget", "200", "--repeats", "2", "--steps", "300", "--houses", "5"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    rec = json.loads((tmp_path / "sb3-dqn" / "seed-1" / "result.json").read_text())
    assert rec["kind"] == "peer" and rec["config"]["budget"] == 200 and rec["config"]["gamma"] == 0.6
    assert rec["config"]["world_name"] == "default" and rec["summary"]["repeats"] == 2


@pytest.mark.parametrize(
    "args, message", [(["--algo", "ppo"], "allowed are dqn"), (["--budget", "0"], "--budget 0 is out of range")]
)
def test_bad_input_to_wl_peer_is_one_line_and_exit_2(tmp_path, args, message):
    result = runner.invoke(app, ["peer", "--out", str(tmp_path), *args])
    assert result.exit_code == 2 and message in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_without_the_library_the_message_says_how_to_get_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import raises ImportError
    with pytest.raises(WlError, match=r"pip install -e '\.\[peers\]'"):
        sb3._sb3()
