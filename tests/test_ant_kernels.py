"""Ant World's compiled rules (issue 36) against the Python env they replace, number for number:
the same seed and actions give the same observations, rewards, events, worlds and generator states."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from wlcli.problems import ant_kernels as kernels
from wlcli.problems.ant import (
    CAUGHT,
    CHASE,
    COMPONENTS,
    DELIVERY,
    FOOD_SIGHT,
    MOVES,
    N_FOOD,
    NEAR,
    NEST,
    PREDATOR_SIGHT,
    SIZE,
    AntWorldEnv,
    chebyshev,
    direction,
    offset,
    program,
)


class ReferenceAntWorld(gym.Env):
    """Ant World as it was in Python before issue 36, verbatim: the reference (its direction table is
    checked against the arithmetic in tests/test_antworld.py)."""

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, render_mode: str | None = None, chase: float = CHASE) -> None:
        self.chase = chase
        self.action_space = gym.spaces.Discrete(9)
        self.observation_space = gym.spaces.MultiDiscrete(COMPONENTS)
        self.render_mode = render_mode

    # -- state ---------------------------------------------------------------------------------
    def _free_cell(self) -> tuple[int, int]:
        while True:
            cell = (int(self.np_random.integers(SIZE)), int(self.np_random.integers(SIZE)))
            if cell != NEST and cell not in self.food and cell != self.ant and cell != self.predator:
                return cell

    def observe(self) -> np.ndarray:
        seen = [offset(self.ant, f) for f in self.food if chebyshev(offset(self.ant, f)) <= FOOD_SIGHT]
        food = direction(min(seen, key=lambda d: (d[0] ** 2 + d[1] ** 2, d))) if seen else 9
        p = offset(self.ant, self.predator)
        pred = direction(p) if chebyshev(p) <= PREDATOR_SIGHT else 9
        return np.array([food, int(self.carrying), direction(offset(self.ant, NEST)), pred, int(chebyshev(p) <= NEAR)])

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.ant, self.carrying, self.food, self.predator = NEST, False, [], NEST
        for _ in range(N_FOOD):  # one by one, so that no two pieces share a cell
            self.food.append(self._free_cell())
        while chebyshev(offset(self.ant, self.predator)) < PREDATOR_SIGHT or self.predator in self.food:
            self.predator = (int(self.np_random.integers(SIZE)), int(self.np_random.integers(SIZE)))
        return self.observe(), {}

    def step(self, action):
        if not 0 <= int(action) < 9:
            raise ValueError(f"action {action!r}: allowed are 0-8")
        g = self.np_random
        events = {"picked_up": False, "delivered": False, "caught": False}
        dr, dc = MOVES[int(action)]
        self.ant = ((self.ant[0] + dr) % SIZE, (self.ant[1] + dc) % SIZE)
        reward = 0.0
        if not self.carrying and self.ant in self.food:
            self.food.remove(self.ant)
            self.carrying = True
            events["picked_up"] = True
            self.food.append(self._free_cell())
        if self.carrying and self.ant == NEST:
            self.carrying = False
            events["delivered"] = True
            reward += DELIVERY
        if self.predator != self.ant:  # an ant that walked onto the predator is caught below
            if g.random() < self.chase:
                d = offset(self.predator, self.ant)
                step = (int(np.sign(d[0])), int(np.sign(d[1])))
            else:
                step = MOVES[int(g.integers(9))]
            self.predator = ((self.predator[0] + step[0]) % SIZE, (self.predator[1] + step[1]) % SIZE)
        if self.predator == self.ant:
            events["caught"] = True
            reward += CAUGHT
            self.carrying = False
            self.ant = NEST
            if self.predator == NEST:  # it does not wait on the nest
                self.predator = self._free_cell()
        return self.observe(), reward, False, False, events

    def render(self):
        rows = []
        for r in range(SIZE):
            row = ""
            for c in range(SIZE):
                cell = (r, c)
                row += ("A" if cell == self.ant else "X" if cell == self.predator else "N" if cell == NEST
                        else "o" if cell in self.food else ".")  # fmt: skip
            rows.append(row)
        return "\n".join(rows)


# --- numpy's draws on an array ------------------------------------------------------------------
def test_the_array_draws_numpys_numbers_and_hands_back_its_state():
    bounds = (SIZE, 9, 1, 2, 3_000_000_000, 2**32 - 1)  # the env's, and ones that reject often
    for seed in range(6):
        plan = np.random.default_rng(100 + seed).integers(len(bounds) + 2, size=3000)
        g = np.random.default_rng(seed)
        rng = kernels.new_rng(seed)
        for k in plan:
            if k == len(bounds):
                assert kernels.random(rng) == g.random()
            elif k == len(bounds) + 1:
                assert kernels.next_uint64(rng) == g.bit_generator.random_raw()
            else:
                assert kernels.integers(rng, bounds[k]) == g.integers(bounds[k])
        assert kernels.rng_from(g).tolist() == rng.tolist()
        back = np.random.default_rng()
        kernels.rng_into(rng, back)  # mid-way, a 32-bit half waiting or not
        assert (
            back.bit_generator.state == g.bit_generator.state
            and back.integers(9, size=9).tolist() == g.integers(9, size=9).tolist()
        )
    with pytest.raises(ValueError, match="PCG64"):
        kernels.rng_from(np.random.Generator(np.random.MT19937(0)))


# --- the env against the reference ---------------------------------------------------------------
def _same_world(env: AntWorldEnv, ref: ReferenceAntWorld, rng: bool = True) -> None:
    assert (env.ant, env.carrying, list(env.food), env.predator) == (ref.ant, ref.carrying, ref.food, ref.predator)
    if rng:  # reading np_random hands the Generator out (copied back, and in again at the next step)
        assert env.np_random.bit_generator.state == ref.np_random.bit_generator.state


def test_the_compiled_env_is_the_python_one_step_for_step():
    seen = {"picked_up": 0, "delivered": 0, "caught": 0, "moved_off_the_nest": 0}
    for seed in range(20):
        chase = (CHASE, 1.0, 0.0)[seed % 3]
        env, ref = AntWorldEnv(chase=chase), ReferenceAntWorld(chase=chase)
        obs, _ = env.reset(seed=seed)
        want, _ = ref.reset(seed=seed)
        assert obs.dtype == want.dtype and obs.tolist() == want.tolist()
        _same_world(env, ref)
        acting = np.random.default_rng(1000 + seed)
        for t in range(400):
            # half the time the strict hierarchy (it delivers), else a random action (it gets caught)
            a = program(tuple(obs)) if acting.random() < 0.5 else int(acting.integers(9))
            before = ref.ant
            obs, reward, term, trunc, info = env.step(a)
            want, want_reward, *_, want_info = ref.step(a)
            assert (obs.tolist(), reward, term, trunc, info) == (want.tolist(), want_reward, False, False, want_info)
            assert type(reward) is float and all(type(v) is bool for v in info.values())
            _same_world(env, ref, rng=t % 50 == 0)
            for k in ("picked_up", "delivered", "caught"):
                seen[k] += info[k]
            landed = ((before[0] + MOVES[a][0]) % SIZE, (before[1] + MOVES[a][1]) % SIZE)
            seen["moved_off_the_nest"] += info["caught"] and landed == NEST  # caught on the nest: moved off
            if t % 200 == 0:
                assert env.render() == ref.render()
    assert min(seen.values()) >= 5, seen  # every rule ran (a piece of food is drawn at each pick-up)


def test_hand_built_worlds_step_as_in_python():
    # any cells, food on the nest or on the ant, two pieces on one cell, the predator next to the ant
    draw = np.random.default_rng(7)
    for seed in range(1500):
        cells = [tuple(int(v) for v in draw.integers(SIZE, size=2)) for _ in range(2 + N_FOOD)]
        if seed % 4 == 0:
            cells[1] = NEST
        if seed % 5 == 0:
            cells[2] = cells[3]
        carrying, chase, a = bool(draw.integers(2)), float(draw.random()), int(draw.integers(9))
        env, ref = AntWorldEnv(chase=chase), ReferenceAntWorld(chase=chase)
        env.reset(seed=seed)
        ref.reset(seed=seed)
        for world in (env, ref):
            world.ant, world.food, world.predator, world.carrying = cells[0], cells[1:-1], cells[-1], carrying
        assert env.observe().tolist() == ref.observe().tolist()
        got, want = env.step(a), ref.step(a)
        assert (got[0].tolist(), *got[1:]) == (want[0].tolist(), *want[1:])
        _same_world(env, ref)


def test_the_state_is_set_in_place_and_checked():
    env = AntWorldEnv()
    env.reset(seed=0)
    env.food = [(0, 0), (1, 1), (2, 2)]
    env.food[1] = (5, 5)
    assert env.food == [(0, 0), (5, 5), (2, 2)] and (5, 5) in env.food and env.food[-1] == (2, 2)
    assert env._state[kernels.FOOD + 1] == 5 * SIZE + 5
    with pytest.raises(ValueError, match="0-11"):
        env.ant = (12, 0)
    with pytest.raises(ValueError, match="exactly 3"):
        env.food = [(0, 0)]
    assert env.food == [(0, 0), (5, 5), (2, 2)]  # a refused setting leaves the world as it was


# --- the compiled loop ---------------------------------------------------------------------------
def test_run_random_is_random_actions_in_the_python_env():
    totals, checksum = kernels.run_random(1200, seed=3, episode_steps=300)
    world, acting = (np.random.default_rng(s) for s in np.random.SeedSequence(3).spawn(2))
    ref = ReferenceAntWorld()
    ref.np_random = world
    want = {"reward": 0.0, "picked_up": 0, "delivered": 0, "caught": 0}
    for t in range(1200):
        if t % 300 == 0:
            ref.reset()
        _, reward, _, _, info = ref.step(int(acting.integers(9)))
        want["reward"] += reward
        for k in info:
            want[k] += info[k]
    assert totals == want and want["caught"] > 0
    assert kernels.run_random(1200, seed=3, episode_steps=300) == (totals, checksum)
    assert kernels.run_random(1200, seed=4, episode_steps=300)[1] != checksum
