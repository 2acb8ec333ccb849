"""Gymnasium registration of the house robot, without importing the engine (which loads numba).

`import wlcli` registers "wl/HouseRobot-v0" with string entry points, so `gymnasium.make`
imports `wlcli.world.env` only when an env is made, and `wl --help` stays fast.
"""

from __future__ import annotations

ENV_ID = "wl/HouseRobot-v0"
"""The Gymnasium id of the house robot (the single env and its vector entry point)."""

MAX_EPISODE_STEPS = 1000
"""Truncation of `gymnasium.make(ENV_ID)` and `make_vec`: the world itself never ends (SPEC §2).

The limit exists so that Gymnasium's generic loops keep drawing new houses, as the paper
randomises the house on each run. 1000 steps hold, at the default rates, about ten waits for a
fire (p_ignite = 0.01) and forty for a human (p_enter = 0.04), so an episode meets every event.
The paper's protocols set their own lengths (20,000 steps over 30 houses; trials of 1,400
steps): pass `max_episode_steps=` to `make`/`make_vec`, or use `HouseBatch` directly.
"""


def register_envs() -> None:
    """Register `ENV_ID` with Gymnasium (once; later calls do nothing)."""
    import gymnasium as gym

    if ENV_ID in gym.registry:
        return
    gym.register(
        ENV_ID,
        entry_point="wlcli.world.env:HouseRobotEnv",
        vector_entry_point="wlcli.world.env:HouseRobotVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
