"""The house robot world behind Gymnasium's interfaces: one world, or a batch of them.

    import gymnasium, wlcli                   # importing wlcli registers the id
    env = gymnasium.make("wl/HouseRobot-v0", render_mode="ansi")
    envs = gymnasium.make_vec("wl/HouseRobot-v0", num_envs=64)   # a HouseRobotVectorEnv

Both wrap the batched engine (`HouseBatch`): the single env is a batch of one world, the vector
env one batch of `num_envs` worlds stepped by a single call, not copies of the single env.
World b of the vector env, reset with `seed=s`, is the house drawn from child b of
`SeedSequence(s).spawn(num_envs)`; the single env reset with
`options={"seed_sequence": SeedSequence(s).spawn(num_envs)[b]}` is the same world, step for
step, and so are the houses that follow when both are reset without a seed.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from wlcli._gym import ENV_ID, MAX_EPISODE_STEPS  # noqa: F401  (re-exported: the env's id and truncation)
from wlcli._gym import register_envs as _register
from wlcli.config import WorldConfig
from wlcli.world.engine import EVENT_NAMES, N_ACTIONS, STATE_NVEC, HouseBatch
from wlcli.world.render import format_state, render_ansi, render_rgb, status_line

RENDER_MODES = ("ansi", "rgb_array")
RENDER_FPS = 4
STAY = 8
"""The action that stands still; an autoresetting world of the vector env is given it."""


def _copy_seed(seed: np.random.SeedSequence) -> np.random.SeedSequence:
    """A private copy, so that spawning from it leaves the caller's SeedSequence as it was."""
    if not isinstance(seed, np.random.SeedSequence):
        raise TypeError(f"seed_sequence must be a numpy.random.SeedSequence, got {type(seed).__name__}")
    return copy.deepcopy(seed)


def _check_render_mode(render_mode: str | None) -> str | None:
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode = {render_mode!r} is not supported: allowed is None or one of {RENDER_MODES}")
    return render_mode


def _event_dict(events: np.ndarray) -> dict[str, int]:
    """events [N_EVENTS] -> {event name: int} (tolist gives Python ints in one call: a fifth of a step)."""
    return dict(zip(EVENT_NAMES, events.tolist(), strict=True))


class HouseRobotEnv(gym.Env[np.ndarray, np.int64]):
    """The house robot of Humphrys (1996), one world.

    ## Description
    A 16x16 house with 2-4 doors, three random internal walls and a plug (SPEC §1). The animat
    picks up dirt, puts out fires, identifies humans, and returns to the plug to empty its bag,
    while humans wander between doors leaving dirt and fires start and grow (SPEC §2). A new
    house is drawn on every reset.

    ## Action Space
    `Discrete(9)`: 0-7 move one cell in compass direction N, NE, E, SE, S, SW, W, NW (rows grow
    southwards); 8 stays still. A move into a wall leaves the animat where it is.

    ## Observation Space
    `MultiDiscrete([10, 2, 10, 10, 10, 3, 10, 2])`, int64: the state x = (d, i, p, w, h, c, f,
    w_f) of SPEC §3 / the paper's §2. Direction codes are 0-7 (compass sector), 8 (on the
    animat's cell), 9 (none visible); i is "bag full"; c is 0 unknown, 1 family, 2 stranger;
    w_f is "smoke seen through a wall".

    ## Starting State
    The animat on the plug, bag empty, five dirt cells, no fire, no humans (SPEC §1).

    ## Rewards
    The global reward of SPEC §4 (the paper's §3.1), as a float: -1 got in the way of family,
    +1 picked up dirt, +5 put out fire, +0.1 arrived at the plug with a non-empty bag, -0.1 per
    step a stranger is unseen, -0.1 per step a fire exists, -0.5 per step it is large. The
    points come from `config.reward`. `info` holds this step's events (`EVENT_NAMES` -> int),
    from which the agents' own rewards of SPEC §5 are computed; `reset`'s info is empty.

    ## Episode End
    Never terminated: the world has no terminal state. Truncated by Gymnasium's `TimeLimit`
    after `MAX_EPISODE_STEPS` (1000) steps when made with `gymnasium.make`.

    ## Arguments
    ```python
    gymnasium.make("wl/HouseRobot-v0", config=None, render_mode=None, house_map=None, cell_px=16)
    ```
    * `config`: a `WorldConfig` (when None, the calibrated default world, with 30% action noise:
      the executed action is then a uniform one of the 9; a preset is
      `wlcli.recipe.load_world("open").config`).
    * `render_mode`: None, "ansi" (the map and the paper's status line) or "rgb_array".
    * `house_map`: a hand-made house in `HouseBatch.from_text`'s characters; every reset then
      restores that house (its random streams still come from the seed).
    * `cell_px`: pixels per cell of the "rgb_array" picture.

    Seeding: `reset(seed=s)` draws the house from `SeedSequence(s)`; `reset()` from the next
    child spawned from the last seed's SeedSequence (fresh OS entropy before any seed), so a
    seed fixes the whole sequence of houses. `reset(options={"seed_sequence": ss})` takes a
    SeedSequence directly, e.g. a child of a vector env's seed.

    Naming the winner: an action-selection method calls `env.unwrapped.set_winner("A_d")`
    before `step`; the "ansi" render of that step then prints `[A_d]` in its status line.

    ## Version History
    * v0: Initial version (SPEC §1-§4). Since the calibration of issue 9 the default config moves
      with `action_noise` 0.3; `WorldConfig(action_noise=0.0)` gives the deterministic moves of before.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": RENDER_FPS}

    def __init__(
        self,
        config: WorldConfig | None = None,
        render_mode: str | None = None,
        house_map: str | Sequence[str] | None = None,
        cell_px: int = 16,
    ) -> None:
        self.config = config or WorldConfig()
        self.render_mode = _check_render_mode(render_mode)
        self.house_map = house_map
        self.cell_px = cell_px
        self.observation_space = spaces.MultiDiscrete(STATE_NVEC, dtype=np.int64)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self._root = np.random.SeedSequence()
        self.batch = self._new_batch(self._root)
        self._winner: str | None = None
        self._t = 0
        self._last_step: tuple | None = None

    def _new_batch(self, seed: np.random.SeedSequence) -> HouseBatch:
        if self.house_map is None:
            return HouseBatch(self.config, seeds=[seed])
        # from_text takes an int seed: 128 bits drawn from the SeedSequence stand for it.
        seed_int = int.from_bytes(seed.generate_state(4, np.uint32).tobytes(), "little")
        return HouseBatch.from_text(self.house_map, self.config, seed=seed_int)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new house. Returns (obs [8] int64, {}); see the class docstring for the seeds."""
        super().reset(seed=seed)
        seed_sequence = (options or {}).get("seed_sequence")
        if seed_sequence is not None and seed is not None:
            raise ValueError("reset: give either seed or options['seed_sequence'], not both")
        if seed_sequence is not None:
            self._root = _copy_seed(seed_sequence)
            house_seed = self._root
        elif seed is not None:
            self._root = np.random.SeedSequence(seed)
            house_seed = self._root
        else:
            house_seed = self._root.spawn(1)[0]
        if self.house_map is None:
            self.batch.reset(seeds=[house_seed])
        else:
            self.batch = self._new_batch(house_seed)
        self._winner = None
        self._t = 0
        self._last_step = None
        return self.batch.obs[0].copy(), {}

    def set_winner(self, name: str | None) -> None:
        """Name the agent whose action the next `step` takes, for that step's status line (None: none)."""
        self._winner = name

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, int]]:
        """One time step: (obs [8] int64, global reward, False, False, {event name: int})."""
        if not (0 <= action < N_ACTIONS if type(action) is int else self.action_space.contains(action)):
            raise ValueError(f"action {action!r} is not in the action space: allowed is an integer in 0..8")
        before = self.batch.obs[0].copy()
        out = self.batch.step(np.array([action], dtype=np.int64))
        obs = out.obs[0].copy()
        self._last_step = (self._t, before, int(action), obs.copy(), self._winner)
        self._t += 1
        self._winner = None
        return obs, float(out.reward[0]), False, False, _event_dict(out.events[0])

    def render(self) -> str | np.ndarray | None:
        """The picture of `render_mode`.

        "ansi": the map and the status line of the last step (after a reset, `t (x)`).
        "rgb_array": uint8 [H * cell_px, W * cell_px, 3].
        """
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                f'Make the env with a render mode, e.g. gymnasium.make("{ENV_ID}", render_mode="ansi")'
            )
            return None
        snapshot = self.batch.snapshot(0)
        if self.render_mode == "ansi":
            if self._last_step is None:
                return render_ansi(snapshot, f"{self._t} {format_state(self.batch.obs[0])}")
            return render_ansi(snapshot, status_line(*self._last_step))
        return render_rgb(snapshot, self.cell_px)


class HouseRobotVectorEnv(VectorEnv):
    """`num_envs` house robot worlds in one `HouseBatch`, stepped by one call.

    Spaces: observations `MultiDiscrete` [num_envs, 8] int64, actions `MultiDiscrete([9] *
    num_envs)`; `single_observation_space` / `single_action_space` are those of
    `HouseRobotEnv`. `step` returns (obs [B, 8] int64, rewards [B] float64, terminations [B]
    all False, truncations [B] bool, infos {event name: int64 [B]}).

    Arguments: `num_envs`, `config` (a `WorldConfig`), `max_episode_steps` (None: never
    truncated; `make_vec` passes the registered 1000), `render_mode` ("ansi" / "rgb_array": a
    tuple with one frame per world), `threads` (for `HouseBatch`), `cell_px`.

    Autoreset is `AutoresetMode.NEXT_STEP`: the step after a world's truncation resets it (a
    new house from the next child of its SeedSequence), ignores its action, and returns its
    first observation with reward 0, no events and no truncation.

    Seeding: `reset(seed=s)` gives world b child b of `SeedSequence(s).spawn(num_envs)`;
    `reset(seed=[s_0, ...])` gives world b `SeedSequence(s_b)` (None: its next child);
    `reset()` and autoresets give world b the next child spawned from its last SeedSequence.
    `options={"reset_mask": bool [B]}` resets only the marked worlds.

    `set_winners([name or None] * B)` names the winners of the next step for the "ansi" render.
    """

    metadata = {
        "render_modes": list(RENDER_MODES),
        "render_fps": RENDER_FPS,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        config: WorldConfig | None = None,
        *,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        threads: int | None = None,
        cell_px: int = 16,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs = {num_envs} is out of range: allowed is at least 1")
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps = {max_episode_steps} is out of range: allowed is None or >= 1")
        self.num_envs = num_envs
        self.config = config or WorldConfig()
        self.max_episode_steps = max_episode_steps
        self.render_mode = _check_render_mode(render_mode)
        self.cell_px = cell_px
        self.single_observation_space = spaces.MultiDiscrete(STATE_NVEC, dtype=np.int64)
        self.single_action_space = spaces.Discrete(N_ACTIONS)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._roots = np.random.SeedSequence().spawn(num_envs)
        self.batch = HouseBatch(self.config, seeds=self._roots, threads=threads)
        self._elapsed = np.zeros(num_envs, dtype=np.int64)
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)
        self._winners: list[str | None] = [None] * num_envs
        # The last step of each world, for the "ansi" render: state before, action, winner.
        self._stepped = np.zeros(num_envs, dtype=np.bool_)
        self._before = np.zeros((num_envs, 8), dtype=np.int64)
        self._actions = np.zeros(num_envs, dtype=np.int64)
        self._step_winners: list[str | None] = [None] * num_envs

    def _house_seeds(self, seed: int | Sequence[int | None] | None, worlds: np.ndarray) -> list:
        """The SeedSequence of each world in `worlds` for this reset; updates the worlds' roots."""
        if isinstance(seed, (int, np.integer)):
            children = np.random.SeedSequence(int(seed)).spawn(self.num_envs)
            for b in worlds:
                self._roots[b] = children[b]
            return [self._roots[b] for b in worlds]
        if seed is None:
            seed = [None] * self.num_envs
        if len(seed) != self.num_envs:
            raise ValueError(f"reset: {len(seed)} seeds for num_envs = {self.num_envs}; give one per world")
        house_seeds = []
        for b in worlds:
            if seed[b] is None:
                house_seeds.append(self._roots[b].spawn(1)[0])
            else:
                self._roots[b] = np.random.SeedSequence(seed[b])
                house_seeds.append(self._roots[b])
        return house_seeds

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """New houses for all worlds (or those of options['reset_mask']). Returns (obs [B, 8] int64, {})."""
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        mask = (options or {}).get("reset_mask")
        if mask is None:
            worlds = np.arange(self.num_envs)
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
            worlds = np.flatnonzero(mask)
        self.batch.reset(seeds=self._house_seeds(seed, worlds), worlds=worlds)
        self._elapsed[worlds] = 0
        self._autoreset[worlds] = False
        self._stepped[worlds] = False
        for b in worlds:
            self._winners[b] = None
        return self.batch.obs.copy(), {}

    def set_winners(self, names: Sequence[str | None]) -> None:
        """Name, per world, the agent whose action the next `step` takes (None: none), for the "ansi" render."""
        if len(names) != self.num_envs:
            raise ValueError(f"set_winners: {len(names)} names for num_envs = {self.num_envs}")
        self._winners = list(names)

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Step every world once with actions [B] in 0..8; see the class docstring for the returns."""
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {actions.shape}")
        resetting = np.flatnonzero(self._autoreset)
        if len(resetting):
            actions = np.where(self._autoreset, STAY, actions)  # these worlds are reset below
        before = self.batch.obs.copy() if self.render_mode == "ansi" else None
        out = self.batch.step(actions)
        if before is not None:  # kept for the status lines of the "ansi" render
            self._before, self._actions[:], self._step_winners = before, actions, self._winners
            self._stepped = ~self._autoreset
        rewards = out.reward.copy()
        events = out.events.astype(np.int64)
        self._elapsed += 1
        if len(resetting):
            self.batch.reset(seeds=[self._roots[b].spawn(1)[0] for b in resetting], worlds=resetting)
            rewards[resetting] = 0.0
            events[resetting] = 0
            self._elapsed[resetting] = 0
        obs = self.batch.obs.copy()
        terminations = np.zeros(self.num_envs, dtype=np.bool_)
        if self.max_episode_steps is None:
            truncations = np.zeros(self.num_envs, dtype=np.bool_)
        else:
            truncations = self._elapsed >= self.max_episode_steps
        self._autoreset = truncations.copy()
        self._winners = [None] * self.num_envs
        infos = {name: events[:, j].copy() for j, name in enumerate(EVENT_NAMES)}
        return obs, rewards, terminations, truncations, infos

    def render(self) -> tuple[str, ...] | tuple[np.ndarray, ...] | None:
        """One frame per world, as `HouseRobotEnv.render` draws it; None without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("You are calling render method without specifying any render mode.")
            return None
        snapshots = [self.batch.snapshot(b) for b in range(self.num_envs)]
        if self.render_mode == "ansi":
            return tuple(render_ansi(s, self._status(b)) for b, s in enumerate(snapshots))
        return tuple(render_rgb(s, self.cell_px) for s in snapshots)

    def _status(self, b: int) -> str:
        """World b's status line: its last step, or `t (x)` when it was reset since."""
        t = int(self._elapsed[b])
        obs = self.batch.obs[b]
        if not self._stepped[b]:
            return f"{t} {format_state(obs)}"
        return status_line(t - 1, self._before[b], int(self._actions[b]), obs, self._step_winners[b])


def register_envs() -> None:
    """Register `ENV_ID` with Gymnasium (once; later calls do nothing). `import wlcli` calls it."""
    _register()
