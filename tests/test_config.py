"""WorldConfig: docs/spec.md's defaults, range checks with messages that name the field and the range, from_dict."""

from __future__ import annotations

import dataclasses
import math

import pytest

from wlcli.config import GlobalReward, WorldConfig
from wlcli.errors import ConfigError, WlError
from wlcli.world.engine import HouseBatch

PROBABILITIES = ("p_enter", "p_family", "p_path", "p_dirt", "p_ignite", "p_grow")


def test_defaults_are_the_spec():
    cfg = WorldConfig()
    assert (cfg.height, cfg.width) == (16, 16)
    assert (cfg.doors_min, cfg.doors_max) == (2, 4)
    assert (cfg.internal_walls, cfg.wall_length_min, cfg.wall_length_max) == (3, 3, 7)
    assert (cfg.initial_dirt, cfg.bag_capacity, cfg.max_humans) == (5, 8, 2)
    assert (cfg.p_enter, cfg.p_family, cfg.p_path, cfg.p_dirt) == (0.04, 0.5, 0.75, 0.3)
    assert (cfg.p_ignite, cfg.p_grow, cfg.large_fire) == (0.01, 0.2, 5)  # p_grow moved by calibration
    assert (cfg.vision_radius, cfg.smoke_radius, cfg.id_distance) == (5, 10, 1)
    assert dataclasses.astuple(cfg.reward)[:7] == (-1.0, 1.0, 5.0, 0.1, -0.1, -0.1, -0.5)
    # Beyond SPEC §4: issue 24's burn-down, off by default (its points count only where it is on).
    assert (cfg.burn_after, cfg.reward.burnt_down) == (0, -25.0)


def test_config_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        WorldConfig().p_enter = 0.5  # type: ignore[misc]


def raises(match_all: list[str], **kwargs) -> str:
    with pytest.raises(ConfigError) as info:
        WorldConfig(**kwargs)
    message = str(info.value)
    for part in match_all:
        assert part in message, (part, message)
    return message


# --- probabilities -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", PROBABILITIES)
@pytest.mark.parametrize("value", [-0.01, 1.01, 2.0, -1.0, math.nan])
def test_probability_out_of_range(name, value):
    raises([f"world.{name}", "[0, 1]", "out of range"], **{name: value})


@pytest.mark.parametrize("name", PROBABILITIES)
@pytest.mark.parametrize("value", [0.0, 1.0, 0.5])
def test_probability_bounds_are_allowed(name, value):
    assert getattr(WorldConfig(**{name: value}), name) == value


# --- the grid against its doors and walls ------------------------------------------------------
def test_grid_below_5():
    raises(["world.height", "5 to 1024"], height=4, wall_length_max=2)
    raises(["world.width", "5 to 1024"], width=3, wall_length_max=1)


def test_more_doors_than_the_ring_holds():
    # A 5x5 grid's ring has 12 non-corner cells.
    raises(["world.doors_max", "12 non-corner ring cells", "5x5"], height=5, width=5, wall_length_max=3, doors_max=13)
    cfg = WorldConfig(height=5, width=5, wall_length_max=3, internal_walls=0, doors_min=12, doors_max=12)
    assert cfg.doors_max == 12


def test_door_counts():
    raises(["world.doors_min", "at least 2"], doors_min=1)
    raises(["world.doors_max", "between doors_min (3)"], doors_min=3, doors_max=2)


def test_walls_longer_than_the_interior():
    # An 8x8 grid has an interior side of 6: the default segments of up to 7 do not fit.
    raises(["world.wall_length_max", "interior side 6", "8x8"], height=8, width=8)
    assert WorldConfig(height=8, width=8, wall_length_max=6).wall_length_max == 6
    raises(["world.wall_length_max", "between wall_length_min (4)"], wall_length_min=4, wall_length_max=3)
    raises(["world.wall_length_min", "at least 1"], wall_length_min=0)


def test_walls_that_leave_no_room():
    # 6x6: 16 interior cells; 3 walls of up to 4 leave 4, too few for the plug and 5 dirt cells.
    raises(["world.internal_walls", "room for the plug and 5 dirt cells"], height=6, width=6, wall_length_max=4)
    raises(["world.internal_walls", "0 or more"], internal_walls=-1)


# --- radii and counts --------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0, -1, 16])
def test_vision_radius(value):
    raises(["world.vision_radius", "between 1 and 15"], vision_radius=value)


@pytest.mark.parametrize("value", [1, 15])
def test_vision_radius_bounds_are_allowed(value):
    assert WorldConfig(vision_radius=value).vision_radius == value


@pytest.mark.parametrize(
    "name, value, allowed",
    [
        ("smoke_radius", 0, "between 1 and 30"),
        ("smoke_radius", 31, "between 1 and 30"),
        ("id_distance", 0, "at least 1"),
        ("bag_capacity", 0, "at least 1"),
        ("max_humans", -1, "between 0 and 8"),
        ("max_humans", 9, "between 0 and 8"),
        ("large_fire", 0, "at least 1"),
        ("initial_dirt", -1, "0 or more"),
        ("house_attempts", 0, "at least 1"),
    ],
)
def test_other_ranges(name, value, allowed):
    message = raises([f"world.{name}", allowed], **{name: value})
    assert repr(value) in message


def test_config_error_is_a_user_error():
    with pytest.raises(WlError):
        WorldConfig(p_grow=7.0)


# --- from_dict ---------------------------------------------------------------------------------
def test_from_dict_builds_the_config():
    cfg = WorldConfig.from_dict({"p_enter": 0.1, "height": 12, "reward": {"put_out_fire": 4.0}})
    assert cfg == WorldConfig(p_enter=0.1, height=12, reward=GlobalReward(put_out_fire=4.0))
    assert cfg.reward.fire_large == -0.5  # the rest of the table keeps its defaults


def test_from_dict_round_trip():
    cfg = WorldConfig(p_dirt=0.2, smoke_radius=7, reward=GlobalReward(fire_large=-1.0))
    assert WorldConfig.from_dict(cfg.to_dict()) == cfg


def test_from_dict_takes_an_int_for_a_float():
    cfg = WorldConfig.from_dict({"p_enter": 0, "p_path": 1})
    assert cfg.p_enter == 0.0 and isinstance(cfg.p_enter, float) and isinstance(cfg.p_path, float)


@pytest.mark.parametrize("key", ["p_enterr", "Height", "grid"])
def test_from_dict_rejects_unknown_keys(key):
    with pytest.raises(ConfigError, match=f"unknown key '{key}'") as info:
        WorldConfig.from_dict({key: 1})
    assert "p_enter" in str(info.value)  # it lists the allowed keys


def test_from_dict_rejects_unknown_reward_keys():
    with pytest.raises(ConfigError, match=r"world\.reward: unknown key 'dirt'"):
        WorldConfig.from_dict({"reward": {"dirt": 1.0}})


@pytest.mark.parametrize(
    "key, value, expected",
    [
        ("height", "16", "int"),
        ("height", 16.0, "int"),
        ("height", True, "int"),
        ("p_enter", "0.1", "float"),
        ("p_enter", True, "float"),
        ("p_enter", None, "float"),
        ("vision_radius", [5], "int"),
    ],
)
def test_from_dict_rejects_wrong_types(key, value, expected):
    with pytest.raises(ConfigError) as info:
        WorldConfig.from_dict({key: value})
    message = str(info.value)
    assert f"world.{key}" in message and "wrong type" in message and f"expected {expected}" in message


def test_from_dict_rejects_a_reward_that_is_no_table():
    with pytest.raises(ConfigError, match=r"world\.reward must be a table"):
        WorldConfig.from_dict({"reward": 1.0})
    with pytest.raises(ConfigError, match=r"world\.reward\.put_out_fire .*wrong type"):
        WorldConfig.from_dict({"reward": {"put_out_fire": "5"}})


def test_from_dict_checks_ranges_and_names_where():
    with pytest.raises(ConfigError, match=r"world\.p_grow = 1\.5 is out of range"):
        WorldConfig.from_dict({"p_grow": 1.5})
    with pytest.raises(ConfigError, match=r"recipe\.world: unknown key 'x'"):
        WorldConfig.from_dict({"x": 1}, where="recipe.world")


# --- the engine's own checks -------------------------------------------------------------------
def test_batch_of_zero_worlds():
    with pytest.raises(ConfigError, match="batch = 0 is out of range"):
        HouseBatch(WorldConfig(), batch=0)


def test_a_house_that_cannot_be_drawn_is_a_config_error():
    # Three walls of 5 across a 5x5 interior: nearly every layout cuts the house in two.
    cfg = WorldConfig(
        height=7, width=7, internal_walls=3, wall_length_min=5, wall_length_max=5, initial_dirt=0, house_attempts=1
    )
    with pytest.raises(ConfigError, match="no connected house found in 1 layouts"):
        HouseBatch(cfg, seed=0)
