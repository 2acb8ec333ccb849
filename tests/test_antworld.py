"""Ant World's rules on hand-built states (issue 25; docs/antworld.md)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wlcli  # noqa: F401  (registers the envs)
from wlcli.problems import learn
from wlcli.problems.ant import (
    ANT,
    CARRYING,
    FOOD_DIR,
    NEST,
    NEST_DIR,
    PREDATOR_DIR,
    PREDATOR_NEAR,
    SIZE,
    AntWorldEnv,
    direction,
    offset,
    program,
)


def world(ant, food, predator, carrying=False, chase=0.0, seed=0) -> AntWorldEnv:
    env = AntWorldEnv(chase=chase)
    env.reset(seed=seed)
    env.ant, env.food, env.predator, env.carrying = ant, list(food), predator, carrying
    return env


def test_the_torus_offsets_and_directions():
    assert offset((0, 0), (SIZE - 1, 0)) == (-1, 0)  # one step north, across the edge
    assert direction((-1, 0)) == 0 and direction((0, 1)) == 2 and direction((1, -1)) == 5
    assert direction((0, 0)) == 8


def test_stepping_on_food_picks_it_up_and_a_new_piece_appears():
    env = world(ant=(3, 3), food=[(3, 4), (9, 9), (1, 10)], predator=(10, 0))
    obs, reward, _, _, info = env.step(2)  # east onto (3, 4)
    assert info["picked_up"] and env.carrying and reward == 0.0 and obs[CARRYING] == 1
    assert (3, 4) not in env.food and len(env.food) == 3
    _, _, _, _, info = env.step(6)  # back west, carrying: a full ant picks up nothing
    assert not info["picked_up"]


def test_a_carried_piece_is_delivered_at_the_nest():
    env = world(ant=(NEST[0] + 1, NEST[1]), food=[(0, 0), (1, 1), (2, 2)], predator=(0, 11), carrying=True)
    assert env.observe()[NEST_DIR] == 0  # the nest is north
    _, reward, _, _, info = env.step(0)
    assert info["delivered"] and reward == 1.0 and not env.carrying and env.ant == NEST
    _, reward, _, _, info = env.step(8)  # on the nest with nothing: nothing
    assert not info["delivered"] and reward == 0.0


def test_the_predator_catches_an_ant_it_reaches():
    env = world(ant=(3, 3), food=[(0, 0), (1, 1), (2, 2)], predator=(3, 5), carrying=True, chase=1.0)
    obs = env.observe()
    assert obs[PREDATOR_DIR] == 2 and obs[PREDATOR_NEAR] == 1
    _, reward, _, _, info = env.step(8)  # stays; the predator steps to (3, 4)
    assert not info["caught"] and env.predator == (3, 4)
    _, reward, _, _, info = env.step(8)  # and onto it
    assert info["caught"] and reward == -10.0 and env.ant == NEST and not env.carrying


def test_walking_onto_the_predator_is_caught():
    env = world(ant=(3, 3), food=[(0, 0), (1, 1), (2, 2)], predator=(3, 4), chase=1.0)
    _, reward, _, _, info = env.step(2)
    assert info["caught"] and reward == -10.0


def test_sight_limits():
    env = world(ant=(0, 0), food=[(6, 6), (0, 6), (6, 0)], predator=(0, 5))  # food 6 away, predator 5
    obs = env.observe()
    assert obs[FOOD_DIR] == 9 and obs[PREDATOR_DIR] == 9 and obs[PREDATOR_NEAR] == 0
    env.food[0] = (0, 5)
    assert env.observe()[FOOD_DIR] == 2


def test_the_program_flees_then_goes_home_then_forages():
    assert program((2, 0, 4, 2, 1)) == 6  # a predator near to the east: west
    assert program((2, 1, 4, 9, 0)) == 4  # carrying: toward the nest
    assert program((3, 0, 4, 9, 0)) == 3  # food to the south-east
    assert program((9, 0, 4, 9, 0)) == 0  # nothing seen: north


def test_the_gymnasium_id_passes_the_env_checker_and_repeats_by_seed():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("wl/AntWorld-v0")
    check_env(env.unwrapped, skip_render_check=True)
    runs = []
    for _ in range(2):
        e = gym.make("wl/AntWorld-v0")
        obs, _ = e.reset(seed=4)
        rng = np.random.default_rng(0)
        seen = [obs.tolist()]
        for _t in range(200):
            obs, r, *_ = e.step(int(rng.integers(9)))
            seen.append(obs.tolist() + [r])
        runs.append(seen)
    assert runs[0] == runs[1]
    with pytest.raises(ValueError, match="0-8"):
        env.unwrapped.step(9)


def test_every_method_runs_on_ant_world_and_the_program_beats_random():
    import dataclasses

    from wlcli.experiment.problem_compare import compare
    from wlcli.problems import METHODS

    small = dataclasses.replace(ANT, q_steps=2000, w_steps=500, full_steps=2000)
    tidy = compare(small, METHODS, seeds=(1,), episodes=2, max_steps=200)
    got = dict(zip(tidy.method, tidy.mean_return, strict=True))
    assert set(got) == set(METHODS) and got["program"] > got["random"]
    assert learn(small, "w-learning", seed=2).w[2].shape == (20,)


def test_a_fresh_world_has_distinct_food_and_a_distant_predator_off_the_food():
    env = AntWorldEnv()
    for seed in range(400):
        env.reset(seed=seed)
        assert len(set(env.food)) == 3 and NEST not in env.food
        assert env.predator not in env.food and max(map(abs, offset(NEST, env.predator))) >= 4


def test_a_delivery_and_a_catch_on_one_step_count_both():
    env = world(ant=(NEST[0] + 1, NEST[1]), food=[(0, 0), (1, 1), (2, 2)], predator=(NEST[0] - 1, NEST[1]),
                carrying=True, chase=1.0)  # fmt: skip
    _, reward, _, _, info = env.step(0)  # onto the nest; the predator steps onto it too
    assert info["delivered"] and info["caught"] and reward == -9.0
    assert env.predator != NEST  # it does not wait on the nest


def test_the_looked_up_directions_are_the_arithmetic():
    # direction() reads a table built once by _direction's arithmetic, for every torus offset.
    from wlcli.problems.ant import _direction

    half = SIZE // 2
    for dr in range(-half, half):
        for dc in range(-half, half):
            assert direction((dr, dc)) == _direction((dr, dc))
    assert _direction((0, 0)) == 8 and _direction((-3, 1)) == 0 and _direction((2, -2)) == 5
