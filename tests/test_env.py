"""The Gymnasium front ends (wlcli.world.env) and the pictures (wlcli.world.render)."""

from __future__ import annotations

import dataclasses
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import wlcli  # noqa: F401  (registers the id)
from wlcli.world.engine import EVENT_NAMES, Snapshot
from wlcli.world.env import ENV_ID, MAX_EPISODE_STEPS, HouseRobotEnv, HouseRobotVectorEnv, register_envs
from wlcli.world.render import COLOURS, render_ansi, render_rgb, status_line

# A hand-made house in HouseBatch.from_text's characters: 'f' an identified family member,
# 'S' a stranger not yet identified.
HOUSE = [
    "#####D#####",
    "#P..o.....#",
    "#.A..*..#.#",
    "#.......#.#",
    "#.f.....#.#",
    "#...S.....D",
    "###########",
]
# The same house as render_ansi draws it: identified family 'F', an unidentified human 'H'.
HOUSE_DRAWN = [row.replace("f", "F").replace("S", "H") for row in HOUSE]


@pytest.fixture
def no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def rollout(env: gym.Env, seed: int, actions: np.ndarray) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    for a in actions:
        seen.append(env.step(int(a))[0])
    return np.array(seen)


def house_key(env: HouseRobotEnv) -> tuple:
    snap = env.unwrapped.batch.snapshot(0)
    return snap.walls.tobytes(), snap.doors.tobytes(), snap.plug


# --- Gymnasium's own checks -------------------------------------------------------------
def test_check_env_passes_without_warnings(no_warnings):
    env = gym.make(ENV_ID)
    check_env(env.unwrapped)  # also makes the env once per render mode, through its spec
    env.close()


def test_make_truncates_at_the_registered_limit(no_warnings):
    env = gym.make(ENV_ID)
    assert env.spec.max_episode_steps == MAX_EPISODE_STEPS
    env.reset(seed=0)
    for t in range(1, MAX_EPISODE_STEPS + 1):
        _, reward, terminated, truncated, info = env.step(t % 9)
        assert not terminated
        assert truncated == (t == MAX_EPISODE_STEPS)
    assert isinstance(reward, float)
    assert list(info) == list(EVENT_NAMES) and all(isinstance(v, int) for v in info.values())


def test_register_envs_twice_is_quiet(no_warnings):
    register_envs()
    register_envs()
    assert gym.spec(ENV_ID).vector_entry_point == "wlcli.world.env:HouseRobotVectorEnv"


def test_invalid_action_is_refused():
    env = HouseRobotEnv()
    env.reset(seed=0)
    for bad in (9, -1, 3.0, "3", np.int64(9)):  # refused by the env's own check, before any step
        with pytest.raises(ValueError, match="not in the action space"):
            env.step(bad)
    # Python ints take a fast check, numpy integers gym's own; both step alike
    a, b = HouseRobotEnv(), HouseRobotEnv()
    a.reset(seed=3), b.reset(seed=3)
    for t in range(50):
        oa, ra, *_, ia = a.step(t % 9)
        ob, rb, *_, ib = b.step(np.int64(t % 9))
        assert (oa == ob).all() and ra == rb and ia == ib
        assert all(type(v) is int for v in ia.values())


# --- the vector env -----------------------------------------------------------------------
def test_make_vec_world_b_is_the_single_env_from_child_b(no_warnings):
    num_envs, seed, limit, steps = 4, 11, 60, 200
    venv = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", max_episode_steps=limit)
    assert isinstance(venv, HouseRobotVectorEnv)
    assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    actions = np.random.default_rng(0).integers(0, 9, size=(steps, num_envs))
    children = np.random.SeedSequence(seed).spawn(num_envs)
    singles = [gym.make(ENV_ID, max_episode_steps=limit) for _ in range(num_envs)]
    obs_v, _ = venv.reset(seed=seed)
    for b, env in enumerate(singles):
        obs, _ = env.reset(options={"seed_sequence": children[b]})
        np.testing.assert_array_equal(obs_v[b], obs)
    done = np.zeros(num_envs, dtype=bool)
    truncations_seen = 0
    for t in range(steps):
        obs_v, rew_v, term_v, trunc_v, info_v = venv.step(actions[t])
        assert obs_v in venv.observation_space and not term_v.any()
        truncations_seen += int(trunc_v.sum())
        for b, env in enumerate(singles):
            if done[b]:  # NEXT_STEP: this step resets world b and ignores its action
                obs, _ = env.reset()
                reward, truncated, info = 0.0, False, dict.fromkeys(EVENT_NAMES, 0)
            else:
                obs, reward, _, truncated, info = env.step(int(actions[t, b]))
            np.testing.assert_array_equal(obs_v[b], obs, err_msg=f"world {b}, step {t}")
            assert rew_v[b] == reward and trunc_v[b] == truncated
            assert {name: int(info_v[name][b]) for name in EVENT_NAMES} == info
            done[b] = truncated
    assert truncations_seen == num_envs * (steps // (limit + 1))


def test_vector_env_spaces_seeds_and_masks():
    venv = HouseRobotVectorEnv(num_envs=3)
    assert venv.single_observation_space == HouseRobotEnv().observation_space
    assert venv.single_action_space == gym.spaces.Discrete(9)
    assert venv.observation_space.shape == (3, 8) and venv.action_space == gym.spaces.MultiDiscrete([9, 9, 9])
    obs, info = venv.reset(seed=[5, None, 7])
    assert obs.dtype == np.int64 and obs in venv.observation_space and info == {}
    single = HouseRobotEnv()
    np.testing.assert_array_equal(single.reset(seed=7)[0], obs[2])
    keys = [venv.batch.snapshot(b).walls.tobytes() for b in range(3)]
    venv.reset(options={"reset_mask": np.array([False, True, False])})
    assert [venv.batch.snapshot(b).walls.tobytes() for b in range(3)][::2] == keys[::2]
    for _ in range(50):  # max_episode_steps=None: never truncated
        _, rewards, terms, truncs, infos = venv.step(venv.action_space.sample())
        assert rewards.shape == (3,) and not terms.any() and not truncs.any()
        assert set(infos) == set(EVENT_NAMES) and infos["made_id"].shape == (3,)


def test_vector_render_names_each_worlds_winner():
    venv = HouseRobotVectorEnv(num_envs=2, render_mode="ansi")
    before, _ = venv.reset(seed=3)
    venv.set_winners(["A_p", None])
    after, *_ = venv.step(np.array([3, 8]))
    frames = venv.render()
    assert frames[0].splitlines()[-1] == status_line(0, before[0], 3, after[0], "A_p")
    assert frames[1].splitlines()[-1] == status_line(0, before[1], 8, after[1])
    rgb = HouseRobotVectorEnv(num_envs=2, render_mode="rgb_array", cell_px=4)
    rgb.reset(seed=3)
    assert [f.shape for f in rgb.render()] == [(64, 64, 3)] * 2


# --- rendering ------------------------------------------------------------------------------
def test_ansi_draws_a_hand_made_house_and_the_status_line():
    env = gym.make(ENV_ID, render_mode="ansi", house_map=HOUSE)
    obs, _ = env.reset(seed=0)
    lines = env.render().splitlines()
    assert lines[:-1] == HOUSE_DRAWN
    assert lines[-1] == f"0 ({','.join(map(str, obs))})"
    env.unwrapped.set_winner("A_f")
    after, *_ = env.step(8)
    status = env.render().splitlines()[-1]
    assert status == status_line(0, obs, 8, after, "A_f")
    assert status.startswith(f"0 ({','.join(map(str, obs))}) [A_f] (8) -> (")
    env.step(8)  # no winner named for this one
    assert "[" not in env.render().splitlines()[-1]
    env.reset(seed=1)  # a hand-made house comes back on every reset
    assert env.render().splitlines()[:-1] == HOUSE_DRAWN


def test_status_line_is_figure_1s_format():
    x, y = (0, 2, 9, 9, 7, 0, 4, 0), (0, 1, 9, 9, 3, 0, 5, 0)
    assert status_line(100, x, 3, y, "A_p") == "100 (0,2,9,9,7,0,4,0) [A_p] (3) -> (0,1,9,9,3,0,5,0)"
    assert status_line(100, np.array(x), 3, np.array(y), None) == "100 (0,2,9,9,7,0,4,0) (3) -> (0,1,9,9,3,0,5,0)"


def test_ansi_precedence_where_things_share_a_cell():
    def layer(*cells):
        grid = np.zeros((3, 6), dtype=bool)
        for cell in cells:
            grid[cell] = True
        return grid

    humans = (
        {"row": 1, "col": 1, "family": True, "identified": True, "target_door": 0},
        {"row": 1, "col": 1, "family": False, "identified": False, "target_door": 0},
        {"row": 1, "col": 2, "family": False, "identified": True, "target_door": 0},
    )
    snap = Snapshot(
        height=3, width=6, walls=layer((0, 0), (0, 1)), doors=layer((0, 2)),
        dirt=layer((1, 2), (1, 3), (1, 4), (0, 2)), fire=layer((1, 2), (1, 3)),
        plug=(1, 4), animat=(1, 0), bag=0, step=0, humans=humans,
    )  # fmt: skip
    assert render_ansi(snap, None).splitlines() == ["##o...", "AFS*o.", "......"]
    on_plug = dataclasses.replace(snap, animat=(1, 4), dirt=layer(), humans=())
    assert render_ansi(on_plug, "x").splitlines() == ["##D...", "..**A.", "......", "x"]


def test_rgb_array_shape_and_colours():
    assert len(set(COLOURS.values())) == len(COLOURS)
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=4)
    frame = env.render()
    snap = env.unwrapped.batch.snapshot(0)
    assert frame.shape == (16 * 16, 16 * 16, 3) and frame.dtype == np.uint8
    free = ~(snap.walls | snap.doors | snap.dirt | snap.fire)
    free[snap.plug] = free[snap.animat] = False
    r, c = np.argwhere(free)[0]
    assert tuple(frame[0, 0]) == COLOURS["#"]  # the corner is always wall
    assert tuple(frame[r * 16 + 8, c * 16 + 8]) == COLOURS["."]
    assert tuple(frame[snap.animat[0] * 16 + 8, snap.animat[1] * 16 + 8]) == COLOURS["A"]
    assert render_rgb(snap, cell_px=1).shape == (16, 16, 3)


# --- determinism ----------------------------------------------------------------------------
def test_same_seed_same_rollout_different_seed_different_house():
    actions = np.random.default_rng(1).integers(0, 9, size=150)
    a, b = HouseRobotEnv(), HouseRobotEnv()
    np.testing.assert_array_equal(rollout(a, 5, actions), rollout(b, 5, actions))
    a.reset()
    b.reset()  # unseeded resets after a seed follow the same sequence
    assert house_key(a) == house_key(b)
    first = house_key(a)
    a.reset()
    assert house_key(a) != first  # the next child gives the next house
    keys = set()
    for seed in range(4):
        a.reset(seed=seed)
        keys.add(house_key(a))
    assert len(keys) == 4
