"""The batched engine: B independent house robot worlds stepped by one call.

    batch = HouseBatch(WorldConfig(), batch=64, seed=7)
    obs = batch.reset()                       # obs[B, 8]: the state x of SPEC §3
    out = batch.step(actions)                 # actions[B] in 0..8
    out.obs, out.reward, out.events           # [B, 8], [B], [B, N_EVENTS]

World b is seeded by child b of `SeedSequence(seed).spawn(B)`; its house and every random draw
after it come from that child alone, so world b of a batch, stepped with the same actions,
matches the same world stepped alone (`HouseBatch(config, seeds=[child_b])`). B = 1 is the same
code path with a batch of one.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import astuple, dataclass, fields

import numba
import numpy as np

from wlcli.config import GlobalReward, WorldConfig
from wlcli.errors import ConfigError
from wlcli.timing import stage
from wlcli.world import kernels as K
from wlcli.world.layout import Params, WorldArrays, Worlds

EVENT_NAMES = (
    "picked_up_dirt",
    "put_out_fire",
    "arrived_at_plug",
    "emptied_bag",
    "in_way_of_family",
    "made_id",
    "lost_sight_of_wall",
    "wall_same_direction",
    "stranger_visible",
    "family_here",
    "stranger_unseen",
    "fire_exists",
    "fire_large",
    "stuck",
    "stayed",
    "burnt_down",
)
"""Column names of `events`, in column order (the E_* constants of `kernels`)."""

REWARD_TERMS = (
    ("family_in_the_way", "in_way_of_family", "in_way_of_family"),
    ("dirt", "picked_up_dirt", "picked_up_dirt"),
    ("fire_put_out", "put_out_fire", "put_out_fire"),
    ("plug", "arrived_at_plug", "emptied_bag"),
    ("stranger_unseen", "stranger_unseen", "stranger_unseen"),
    ("fire_exists", "fire_exists", "fire_exists"),
    ("fire_large", "fire_large", "fire_large"),
    ("burnt_down", "burnt_down", "burnt_down"),
)
"""The global reward's terms (SPEC §4, and the burn-down of issue 24): (term, its `GlobalReward`
field, the event that earns it)."""


def breakdown(event_totals: np.ndarray, steps: int, reward: GlobalReward, burns: bool = False) -> dict:
    """Where the score comes from: per reward term, events and points per 100 steps.

    `event_totals` [N_EVENTS] sums a run's events (columns EVENT_NAMES) over `steps` steps; the
    terms' points add up to the run's score per 100 steps; the burn-down's term only where the
    world has the rule (`burns`, `WorldConfig.burn_after` > 0). Also `stuck_rate` (steps whose chosen
    move left the animat where it was) and `stay_rate` (steps whose chosen action was stay).
    """
    per_100 = 100.0 / max(1, steps)
    terms = {}
    for term, field_name, event in REWARD_TERMS:
        if term == "burnt_down" and not burns:
            continue
        rate = float(event_totals[EVENT_NAMES.index(event)]) * per_100
        terms[term] = {"events_per_100": rate, "points_per_100": rate * getattr(reward, field_name)}
    return {
        "breakdown": terms,
        "stuck_rate": float(event_totals[EVENT_NAMES.index("stuck")]) / max(1, steps),
        "stay_rate": float(event_totals[EVENT_NAMES.index("stayed")]) / max(1, steps),
    }


STATE_NAMES = ("d", "i", "p", "w", "h", "c", "f", "w_f")
STATE_NVEC = K.STATE_NVEC
N_ACTIONS = K.N_ACTIONS
N_EVENTS = K.N_EVENTS

WORLDS_PER_THREAD = 256
"""A batch uses one thread per this many worlds, up to the machine's cores (see docs/engine.md)."""

_POOL: ThreadPoolExecutor | None = None


def cores() -> int:
    """The cores a process may use: WL_THREADS when set (a Ray task sets it to the CPUs it was
    given, so tasks side by side do not each take the whole machine), else all of them."""
    value = os.environ.get("WL_THREADS", "")
    return max(1, int(value)) if value.isdigit() else (os.cpu_count() or 1)


def default_threads(batch: int) -> int:
    """Threads for a batch: one per WORLDS_PER_THREAD worlds, at most the cores, at least one."""
    return max(1, min(cores(), batch // WORLDS_PER_THREAD))


def world_ranges(batch: int, threads: int) -> list[tuple[int, int]]:
    """Split worlds 0..batch-1 into `threads` contiguous (lo, hi) ranges of near-equal size."""
    edges = np.linspace(0, batch, max(1, min(threads, batch)) + 1).round().astype(int)
    return [(int(lo), int(hi)) for lo, hi in zip(edges[:-1], edges[1:])]


def run_split(entry, ranges: list[tuple[int, int]], args: tuple) -> int:
    """Call entry(lo, hi, *args) for every range, concurrently; the kernels release the GIL.

    Returns the first non-negative result (an error index from a kernel), or -1.
    """
    global _POOL
    if len(ranges) == 1:
        return entry(ranges[0][0], ranges[0][1], *args)
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=cores(), thread_name_prefix="wl-world")
    futures = [_POOL.submit(entry, lo, hi, *args) for lo, hi in ranges[1:]]
    results = [entry(ranges[0][0], ranges[0][1], *args)] + [f.result() for f in futures]
    return next((r for r in results if r >= 0), -1)


def make_params(config: WorldConfig) -> Params:
    """Kernel parameters from a config."""
    values = {f.name: getattr(config, f.name) for f in fields(config) if f.name in Params._fields}
    values["code_radius"] = max(config.vision_radius, config.smoke_radius)
    values["row_magic"] = K.row_magic(config.width)
    for name in ("p_enter", "p_family", "p_path", "p_dirt", "p_ignite", "p_grow", "action_noise"):
        values[name] = float(values[name])
    values["wall_slide"] = bool(values["wall_slide"])  # one compiled signature whatever the user typed
    return Params(**values)


def compiled_entry(dispatcher, args: tuple):
    """The compiled entry of `dispatcher` for these argument types, skipping per-call type dispatch.

    A numba call with ~20 arguments spends ~9 µs finding its types; the entry point takes
    ~2 µs. It is only called with arguments of the same types (the batch's own buffers).
    """
    signature = tuple(numba.typeof(a) for a in args)
    with stage("compile"):
        dispatcher.compile(signature)
    return dispatcher.overloads[signature].entry_point


def reward_points(reward: GlobalReward) -> np.ndarray:
    """The global reward's points as the kernels read them (field order of GlobalReward)."""
    return np.array(astuple(reward), dtype=np.float64)


@dataclass
class StepResult:
    """What one batched step returns. Arrays are the batch's own buffers: copy to keep them."""

    obs: np.ndarray
    """[B, 8] int64: the new state x of each world."""
    reward: np.ndarray
    """[B] float64: the global reward of SPEC §4."""
    events: np.ndarray
    """[B, N_EVENTS] int8: the events of this step, columns named by EVENT_NAMES."""


@dataclass(frozen=True)
class Snapshot:
    """One world's full state, for rendering and tests (copies, not views)."""

    height: int
    width: int
    walls: np.ndarray  # [H, W] bool
    doors: np.ndarray  # [H, W] bool
    dirt: np.ndarray  # [H, W] bool
    fire: np.ndarray  # [H, W] bool
    plug: tuple[int, int]
    animat: tuple[int, int]
    bag: int
    step: int
    humans: tuple[dict, ...]  # each: row, col, family, identified, target_door


def _seed_sequences(seed: int | np.random.SeedSequence, batch: int) -> list[np.random.SeedSequence]:
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return root.spawn(batch)


class HouseBatch:
    """B house robot worlds, each with its own house and random stream."""

    def __init__(
        self,
        config: WorldConfig | None = None,
        batch: int = 1,
        seed: int | np.random.SeedSequence = 0,
        *,
        seeds: Sequence[np.random.SeedSequence] | None = None,
        threads: int | None = None,
        _draw_houses: bool = True,
    ) -> None:
        self.config = config or WorldConfig()
        if seeds is None:
            if batch < 1:
                raise ConfigError(f"batch = {batch} is out of range: allowed is at least 1")
            seeds = _seed_sequences(seed, batch)
        self.seeds = list(seeds)
        self.batch = len(self.seeds)
        cfg = self.config
        n = cfg.height * cfg.width
        self.params = make_params(cfg)
        self.points = reward_points(cfg.reward)
        self.off_dr, self.off_dc, self.off_index, self.dir_code = K.offset_tables(
            cfg.vision_radius, self.params.code_radius
        )
        words = (len(self.off_dr) + 63) // 64
        B = self.batch
        self.arrays = WorldArrays(
            cells=np.zeros((B, n), np.uint8),
            ws=np.zeros((B, K.WS_FIELDS), np.int32),
            hum=np.zeros((B, cfg.max_humans, K.H_FIELDS), np.int32),
            fire_list=np.zeros((B, n), np.int32),
            doors=np.zeros((B, cfg.doors_max), np.int32),
            door_dist=np.zeros((B, cfg.doors_max, n), np.int16),
            vis=np.zeros((B, n, words), np.uint64),
            wall_code=np.zeros((B, n), np.int8),
            plug_code=np.zeros((B, n), np.int8),
            ign_list=np.zeros((B, n), np.int32),
            ign_index=np.zeros((B, n), np.int32),
            rng=np.zeros(B, np.uint64),
            scratch=np.zeros((B, 4, n), np.int64),
            sight_walls=np.zeros((B, words), np.uint64),
            sight_paths=K.sight_paths(self.off_dr, self.off_dc, cfg.vision_radius),
        )
        self.obs = np.zeros((B, 8), np.int64)
        self.reward = np.zeros(B, np.float64)
        self.events = np.zeros((B, K.N_EVENTS), np.int8)
        self._actions = np.zeros(B, np.int64)
        self.ranges = world_ranges(B, threads or default_threads(B))
        self.house_threads = cores()
        """Threads that draw new houses (`reset`): all cores, whatever `threads` says for the
        steps; a house costs ~0.1 ms, so even two are worth a thread each. Each world draws from
        its own stream, so the houses do not depend on it."""
        if _draw_houses:
            self.reset()
        self._step_args = (self._actions, *self.kernel_args, self.obs, self.events, self.points, self.reward)
        self._step_entry = None
        self._result = StepResult(self.obs, self.reward, self.events)

    # -- the kernels' argument tuple, in their order --
    @property
    def worlds(self) -> Worlds:
        """The batch as one bundle for the compiled loops (the arrays are shared, not copied)."""
        return Worlds(*self.kernel_args, self.obs, self.events, self.points)

    @property
    def kernel_args(self) -> tuple:
        """(w, prm, off_dr, off_dc, off_index, dir_code): what every world kernel takes."""
        return (self.arrays, self.params, self.off_dr, self.off_dc, self.off_index, self.dir_code)

    def reset(self, seeds: Sequence[np.random.SeedSequence] | None = None, worlds=None) -> np.ndarray:
        """New houses. With `seeds`, world b takes seeds[b]; without, each keeps its own.

        `worlds` limits the reset to those indices (seeds then pairs with them). Returns obs [B, 8].
        """
        idx = np.arange(self.batch) if worlds is None else np.asarray(worlds, dtype=np.int64)
        if seeds is not None:
            if len(seeds) != len(idx):
                raise ValueError(f"{len(seeds)} seeds for {len(idx)} worlds")
            for j, b in enumerate(idx):
                self.seeds[b] = seeds[j]
        for b in idx:
            self.arrays.rng[b] = self.seeds[b].generate_state(1, np.uint64)[0]
        # A house is drawn from its world's stream alone, so worlds whose streams start alike get the
        # same house: each is drawn once and copied to the others (a search's evaluation gives every
        # collection the same houses, 60 copies of each).
        _, first, inverse = np.unique(self.arrays.rng[idx], return_index=True, return_inverse=True)
        source = idx[first[inverse.ravel()]]
        draw = idx[np.sort(first)]
        with stage("houses: drawing and checking new houses"):
            shares = world_ranges(len(draw), self.house_threads)
            failed = run_split(K.reset_range, shares, (draw, *self.kernel_args, self.obs))
            copies = source != idx
            if failed < 0 and copies.any():
                to, frm = idx[copies], source[copies]
                for name, array in self.arrays._asdict().items():
                    if name != "sight_paths":  # the one table shared by every world
                        array[to] = array[frm]
                self.obs[to] = self.obs[frm]
        if failed >= 0:
            raise ConfigError(
                f"world {failed}: no connected house found in {self.config.house_attempts} layouts; "
                "use fewer or shorter internal walls, or more house_attempts"
            )
        return self.obs

    def step(self, actions: np.ndarray) -> StepResult:
        """Step every world once; actions [B] ints in 0..8 (any integer array or sequence of B).

        Copies `actions`, checks them (a bad one steps no world and says which) and steps
        `self.ranges` through numba's compiled entry, one range a thread.
        """
        try:
            self._actions[:] = actions
        except (ValueError, TypeError) as err:
            raise ValueError(f"actions must be {self.batch} integers in 0..{N_ACTIONS - 1}: {err}") from None
        if self._step_entry is None:
            self._step_entry = compiled_entry(K.step_range, (0, self.batch, *self._step_args))
        bad = -1 if len(self.ranges) == 1 else K.first_bad_action(self._actions)
        if bad < 0:  # one thread checks inside the step; several check first, so none steps
            bad = run_split(self._step_entry, self.ranges, self._step_args)
        if bad >= 0:
            raise ValueError(f"actions must lie in 0..{N_ACTIONS - 1}; world {bad} got {self._actions[bad]}")
        return self._result

    def run_random(self, steps: int, seed: int = 0) -> np.ndarray:
        """`steps` steps of every world with uniform random actions, in one compiled loop.

        Returns the total global reward per world [B]. The actions' generator is its own
        (seeded from `seed`), so the worlds' streams are those of `step`.
        """
        act_rng = np.array(
            [s.generate_state(1, np.uint64)[0] for s in np.random.SeedSequence(seed).spawn(self.batch)],
            dtype=np.uint64,
        )
        total = np.zeros(self.batch, np.float64)
        args = (int(steps), self.worlds, total, act_rng)
        run_split(K.run_random_range, self.ranges, args)
        return total

    @classmethod
    def from_text(
        cls, rows: Sequence[str] | str, config: WorldConfig | None = None, seed: int | np.random.SeedSequence = 0
    ) -> HouseBatch:
        """A batch of one world with a hand-made house, for tests and examples.

        Characters: '#' wall, 'D' door, '.' free, 'P' plug, 'A' animat (on a free cell; on the
        plug when there is no 'A'), 'o' dirt, '*' fire, 'F'/'S' an unidentified family member /
        stranger, 'f'/'s' an identified one. Humans head for the first door that is not their
        own cell. The grid size comes from the map; `config` gives everything else.
        """
        if isinstance(rows, str):
            rows = [line.strip() for line in rows.strip().splitlines()]
        height, width = len(rows), len(rows[0])
        if any(len(r) != width for r in rows):
            raise ConfigError("every row of a house map must have the same length")
        cells = [(r, c, ch) for r, row in enumerate(rows) for c, ch in enumerate(row)]
        n_doors = sum(ch == "D" for _, _, ch in cells)
        if n_doors < 2:
            raise ConfigError(f"house map: {n_doors} doors; allowed is at least 2 (a human leaves by another door)")
        base = config or WorldConfig()
        cfg = dataclasses.replace(
            base,
            height=height,
            width=width,
            doors_min=2,
            doors_max=max(2, n_doors),
            internal_walls=0,
            initial_dirt=0,
            wall_length_min=1,
            wall_length_max=1,
        )
        seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        batch = cls(cfg, seeds=[seq], _draw_houses=False)
        w = batch.arrays
        w.rng[0] = batch.seeds[0].generate_state(1, np.uint64)[0]
        flags = {"#": K.WALL, "D": K.DOOR, "P": K.PLUG, "o": K.DIRT, "*": K.FIRE}
        doors, fires, humans, animat, plug = [], [], [], None, None
        for r, c, ch in cells:
            cell = r * width + c
            if ch not in "#D.PAoo*FSfs":
                raise ConfigError(f"house map: unknown character {ch!r} at row {r}, column {c}")
            w.cells[0, cell] = flags.get(ch, 0)
            if ch == "D":
                doors.append(cell)
            elif ch == "*":
                fires.append(cell)
            elif ch == "P":
                plug = cell
            elif ch == "A":
                animat = cell
            elif ch in "FSfs":
                humans.append((cell, ch in "Ff", ch in "fs"))
        if plug is None:
            raise ConfigError("house map: no plug 'P'")
        if len(humans) > cfg.max_humans:
            raise ConfigError(f"house map: {len(humans)} humans, but max_humans is {cfg.max_humans}")
        w.doors[0, : len(doors)] = doors
        w.ws[0, K.WS_N_DOORS] = len(doors)
        w.ws[0, K.WS_PLUG] = plug
        K.precompute_house(0, w, batch.params, batch.off_dr, batch.off_dc, batch.off_index, batch.dir_code)
        w.ws[0, K.WS_ANIMAT] = plug if animat is None else animat
        w.fire_list[0, : len(fires)] = fires
        w.ws[0, K.WS_FIRE_N] = len(fires)
        w.ws[0, K.WS_LAST_ACTION] = -1
        for slot, (cell, family, ident) in enumerate(humans):
            target = next((j for j, d in enumerate(doors) if d != cell), 0)
            w.hum[0, slot] = (1, cell, int(family), target, int(ident))
        K.sense_world(0, *batch.kernel_args, batch.obs)
        w.ws[0, K.WS_PREV_W] = batch.obs[0, K.S_W]
        return batch

    def snapshot(self, b: int = 0) -> Snapshot:
        """A copy of world b's full state."""
        cfg = self.config
        shape = (cfg.height, cfg.width)
        cells = self.arrays.cells[b].reshape(shape)
        ws = self.arrays.ws[b]
        humans = tuple(
            {
                "row": int(h[K.H_POS]) // cfg.width,
                "col": int(h[K.H_POS]) % cfg.width,
                "family": bool(h[K.H_FAMILY]),
                "identified": bool(h[K.H_IDENT]),
                "target_door": int(self.arrays.doors[b, h[K.H_TARGET]]),
            }
            for h in self.arrays.hum[b]
            if h[K.H_PRESENT]
        )
        return Snapshot(
            height=cfg.height,
            width=cfg.width,
            walls=(cells & K.WALL) != 0,
            doors=(cells & K.DOOR) != 0,
            dirt=(cells & K.DIRT) != 0,
            fire=(cells & K.FIRE) != 0,
            plug=divmod(int(ws[K.WS_PLUG]), cfg.width),
            animat=divmod(int(ws[K.WS_ANIMAT]), cfg.width),
            bag=int(ws[K.WS_BAG]),
            step=int(ws[K.WS_STEP]),
            humans=humans,
        )


def one_hot(obs: np.ndarray) -> np.ndarray:
    """The 57 binary inputs of SPEC §3 / the paper's §3.2: one-hot per component.

    obs [..., 8] ints -> [..., 57] float32 with exactly one 1 in each component's block.
    """
    obs = np.asarray(obs)
    offsets = np.concatenate([[0], np.cumsum(STATE_NVEC)[:-1]])
    out = np.zeros(obs.shape[:-1] + (int(STATE_NVEC.sum()),), dtype=np.float32)
    np.put_along_axis(out, obs + offsets, 1.0, axis=-1)
    return out
