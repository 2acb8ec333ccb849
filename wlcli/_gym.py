"""Gymnasium registration of the house robot, without importing the engine (which loads numba).

`import wlcli` registers "wl/HouseRobot-v0" with string entry points, so `gymnasium.make`
imports `wlcli.world.env` only when an env is made. Gymnasium itself is not imported by
`import wlcli` (it costs about half of `wl --help`): if it is already imported the env is
registered at once, else a finder on `sys.meta_path` registers it right after Gymnasium's own
import, whichever code imports it first.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys

ENV_ID = "wl/HouseRobot-v0"
"""The Gymnasium id of the house robot (the single env and its vector entry point)."""

ANT_ENV_ID = "wl/AntWorld-v0"
"""The Gymnasium id of Ant World (`wlcli.problems.ant`, docs/antworld.md; 500 steps an episode)."""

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

    if ANT_ENV_ID not in gym.registry:
        gym.register(ANT_ENV_ID, entry_point="wlcli.problems.ant:AntWorldEnv", max_episode_steps=500)
    if ENV_ID in gym.registry:
        return
    gym.register(
        ENV_ID,
        entry_point="wlcli.world.env:HouseRobotEnv",
        vector_entry_point="wlcli.world.env:HouseRobotVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )


class _RegisterAfterImport(importlib.abc.MetaPathFinder):
    """Finds nothing itself: wraps Gymnasium's loader so that `register_envs` runs after it."""

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)  # once, and so that the real finders answer below
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run = spec.loader.exec_module

        def exec_module(module):
            run(module)
            register_envs()

        spec.loader.exec_module = exec_module
        return spec


def register_when_imported() -> None:
    """Register now if Gymnasium is imported, else as soon as it is."""
    if "gymnasium" in sys.modules:
        register_envs()
    elif not any(isinstance(f, _RegisterAfterImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterAfterImport())
