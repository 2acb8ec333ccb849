"""Typed configs. Every number that docs/spec.md marks [ours] is a default here, not a constant in code.

`WorldConfig` describes the house robot world (SPEC §1-§4). It is frozen; build a changed
copy with `dataclasses.replace` or `WorldConfig.from_dict`. `validate()` runs on creation and
refuses values outside their range with a message naming the field and what is allowed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from typing import Any

from wlcli.errors import ConfigError


@dataclass(frozen=True)
class GlobalReward:
    """Points of the global reward (SPEC §4, the paper's §3.1)."""

    in_way_of_family: float = -1.0
    """Got in the way of a family member (once-off)."""
    picked_up_dirt: float = 1.0
    """Picked up one dirt cell (once-off)."""
    put_out_fire: float = 5.0
    """Per burning cell put out (once-off)."""
    arrived_at_plug: float = 0.1
    """Arrived at the plug with a non-empty bag [ours: the condition]."""
    stranger_unseen: float = -0.1
    """Per step while a stranger is in the house and not visible."""
    fire_exists: float = -0.1
    """Per step while anything burns."""
    fire_large: float = -0.5
    """Per step while the fire is large."""
    burnt_down: float = -25.0
    """Once, when the house burns down (only with `WorldConfig.burn_after` > 0) [ours, issue 24]."""


@dataclass(frozen=True)
class WorldConfig:
    """The house robot world. Defaults are SPEC §1-§4; rates may move only by calibration (SPEC §8)."""

    height: int = 16
    """Rows of the grid, outer ring included [ours]."""
    width: int = 16
    """Columns of the grid, outer ring included [ours]."""
    doors_min: int = 2
    """Fewest doors on the outer ring [ours]."""
    doors_max: int = 4
    """Most doors on the outer ring [ours]."""
    internal_walls: int = 3
    """Straight internal wall segments [ours]."""
    wall_length_min: int = 3
    """Shortest internal wall segment [ours]."""
    wall_length_max: int = 7
    """Longest internal wall segment [ours]."""
    initial_dirt: int = 5
    """Dirt cells scattered at the start [ours]."""
    bag_capacity: int = 8
    """Dirt the bag holds before it is full [ours]."""
    max_humans: int = 2
    """Most humans in the house at once [ours]."""
    p_enter: float = 0.04
    """Chance per step that a human enters, when fewer than max_humans are in [ours]."""
    p_family: float = 0.5
    """Chance that an entering human is family rather than a stranger [ours]."""
    p_path: float = 0.75
    """Chance that a human steps along a shortest path to its door, else a random move [ours]."""
    p_dirt: float = 0.3
    """Chance that a human leaves dirt on the cell it moves off [ours]."""
    p_ignite: float = 0.01
    """Chance per step that a fire starts, when none burns [ours]."""
    p_grow: float = 0.2
    """Chance per step that the fire spreads one cell [ours; SPEC's 0.15, moved by calibration, docs/calibration.md]."""
    large_fire: int = 5
    """Burning cells from which the fire counts as large [ours]."""
    vision_radius: int = 5
    """Chebyshev radius within which things can be seen [ours]."""
    smoke_radius: int = 10
    """Chebyshev radius within which smoke is sensed, through walls [ours]."""
    id_distance: int = 1
    """Chebyshev distance at which a visible human is identified [ours]."""
    action_noise: float = 0.3
    """Chance that a uniform one of the 9 actions is executed, not the chosen [ours, SPEC §2.1; calibrated]."""
    wall_slide: bool = False
    """A diagonal move blocked by a wall moves along its free axis instead, if one is free [ours, SPEC §2.1]."""
    burn_after: int = 0
    """A fire large for this many steps in a row burns the house down: the `burnt_down` points, and
    the house starts again from its start state; 0 never [ours, issue 24, docs/further.md]."""
    house_attempts: int = 1000
    """Layouts drawn before giving up on a house that passes the connectivity check."""
    reward: GlobalReward = field(default_factory=GlobalReward)
    """Points of the global reward."""

    def __post_init__(self) -> None:
        if isinstance(self.reward, dict):
            object.__setattr__(self, "reward", _from_dict(GlobalReward, self.reward, "world.reward"))
        self.validate()

    def validate(self) -> None:
        """Raise ConfigError naming the first field out of its allowed range."""
        for name in ("p_enter", "p_family", "p_path", "p_dirt", "p_ignite", "p_grow", "action_noise"):
            value = getattr(self, name)
            _check(0.0 <= value <= 1.0, name, value, "a probability in [0, 1]")
        _check(5 <= self.height <= 1024, "height", self.height, "5 to 1024")
        _check(5 <= self.width <= 1024, "width", self.width, "5 to 1024 (the step's row arithmetic)")
        ring_cells = 2 * (self.height - 2) + 2 * (self.width - 2)
        _check(self.doors_min >= 2, "doors_min", self.doors_min, "at least 2 (a human leaves by another door)")
        _check(
            self.doors_min <= self.doors_max <= ring_cells,
            "doors_max",
            self.doors_max,
            f"between doors_min ({self.doors_min}) and the {ring_cells} non-corner ring cells of a "
            f"{self.height}x{self.width} grid",
        )
        _check(self.internal_walls >= 0, "internal_walls", self.internal_walls, "0 or more")
        _check(self.wall_length_min >= 1, "wall_length_min", self.wall_length_min, "at least 1")
        interior = min(self.height, self.width) - 2
        _check(
            self.wall_length_min <= self.wall_length_max <= interior,
            "wall_length_max",
            self.wall_length_max,
            f"between wall_length_min ({self.wall_length_min}) and the interior side {interior} of a "
            f"{self.height}x{self.width} grid",
        )
        free_min = (self.height - 2) * (self.width - 2) - self.internal_walls * self.wall_length_max
        _check(
            free_min >= self.initial_dirt + 4,
            "internal_walls",
            self.internal_walls,
            f"few enough that the interior keeps room for the plug and {self.initial_dirt} dirt cells",
        )
        _check(self.initial_dirt >= 0, "initial_dirt", self.initial_dirt, "0 or more")
        _check(self.bag_capacity >= 1, "bag_capacity", self.bag_capacity, "at least 1")
        _check(0 <= self.max_humans <= 8, "max_humans", self.max_humans, "between 0 and 8")
        _check(self.large_fire >= 1, "large_fire", self.large_fire, "at least 1")
        _check(1 <= self.vision_radius <= 15, "vision_radius", self.vision_radius, "between 1 and 15")
        _check(1 <= self.smoke_radius <= 30, "smoke_radius", self.smoke_radius, "between 1 and 30")
        _check(self.id_distance >= 1, "id_distance", self.id_distance, "at least 1")
        _check(self.burn_after >= 0, "burn_after", self.burn_after, "0 (never) or a number of steps")
        _check(self.house_attempts >= 1, "house_attempts", self.house_attempts, "at least 1")

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "world") -> WorldConfig:
        """Build from a mapping (a recipe's [world] table); unknown keys and wrong types are errors."""
        return _from_dict(cls, data, where)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict, for saving beside a run."""
        return dataclasses.asdict(self)


def _check(ok: bool, name: str, value: object, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"world.{name} = {value!r} is out of range: allowed is {allowed}")


def _from_dict(cls: type, data: dict[str, Any], where: str) -> Any:
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"{where}: unknown key {unknown[0]!r}; allowed keys are {', '.join(known)}")
    values: dict[str, Any] = {}
    for name, value in data.items():
        default = getattr(cls(), name) if name != "reward" else None
        if name == "reward":
            if not isinstance(value, dict):
                raise ConfigError(f"{where}.reward must be a table of points")
            values[name] = _from_dict(GlobalReward, value, f"{where}.reward")
            continue
        values[name] = _coerce(value, type(default), f"{where}.{name}")
    return cls(**values)


def _coerce(value: Any, kind: type, where: str) -> Any:
    if kind is bool:
        if isinstance(value, bool):
            return value
    elif kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif kind is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(value, kind):
        return value
    raise ConfigError(f"{where} = {value!r} has the wrong type: expected {kind.__name__}")
