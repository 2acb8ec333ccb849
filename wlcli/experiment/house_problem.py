"""The house robot behind the problem interface (issue 25): the paper's world, agents and program as a
`Problem` over `wl/HouseRobot-v0`, learnt by the interface's Python loops.

    wl problem wlcli/experiment/house_problem.py --method w-learning --seeds 1 --max-steps 1000
    from wlcli.experiment.house_problem import house_problem; learn(house_problem(), "negotiated", seed=1)

This is the same problem the compiled engine runs (`wlcli.world`, `wlcli.families`): the
components are the state x of SPEC §3, each agent senses the subspace and is rewarded for the
event SPEC §5 gives it, read from the env's `info`. The commands' `--problem house` (the default)
keeps the compiled path: the paper's tables come from it, about a thousand times faster. A learning
here from a seed draws from numpy's Generator and Gymnasium's seeding, not the engine's streams, so
it is another learning of the same problem. Given the engine's streams (`engine_learning`,
`engine_episodes`: its houses, its SplitMix64 draws, its starting tables), the problem interface's
Python driver learns the engine's tables and scores its episodes to the bit, for every tabular method
(tests/test_house_drivers.py).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from wlcli.agents.collection import AGENT_NAMES, HOUSE, SENSES
from wlcli.learning import child
from wlcli.problems.core import Agent, Problem, ProblemError, Streams
from wlcli.selection import agent_hierarchy
from wlcli.selection import hand_coded as _hand_coded
from wlcli.world import kernels as K
from wlcli.world.engine import EVENT_NAMES, STATE_NVEC
from wlcli.world.env import HouseRobotEnv

COMPONENT_NAMES = ("d", "i", "p", "w", "h", "c", "f", "w_f")
"""The state x of SPEC §3, in the env's observation order."""


def _condition(event: str, on_zero: bool):
    """A reward function of a Step: whether the env's `info` counted `event` (its absence where `on_zero`)."""
    return lambda s: (s.info[event] > 0) != on_zero


CONDITIONS = {
    name: _condition(EVENT_NAMES[int(e)], bool(z))
    for name, e, z in zip(AGENT_NAMES, HOUSE.event, HOUSE.on_zero, strict=True)
}
"""Each agent's reward condition (SPEC §5), read from the house's layout (`collection.HOUSE`: its event, or
that event's absence for A_m), the compiled loops' own: its reward is r_i when it holds, else 0."""


def hand_coded(x: tuple[int, ...], rng: np.random.Generator) -> tuple[int, int]:
    """The paper's strict hierarchy (§3.2, SPEC §8): fire, then humans (away from family), then the plug
    with a full bag, then dirt; else a uniform move, drawn from the evaluation's `rng`. Returns (action,
    the agent whose goal it serves, or -1), as the compiled loops count the program's wins. The rule is
    the compiled loops' own (`wlcli.selection.hand_coded.rule`), written once."""
    action, goal = _hand_coded.rule(np.asarray(x, dtype=np.int64)[None], 0)
    return (int(rng.integers(8)) if action == _hand_coded.UNIFORM else int(action)), int(goal)


def agent_order(x: tuple[int, ...]) -> int:
    """The plain hierarchy's order as a fixed switch (`agent-hierarchy`): fire sensed: A_f; else a human
    visible: A_m if identified family, else A_s; else the bag full: A_p; else A_d
    (`wlcli.selection.agent_hierarchy.winner`, the compiled loops' own)."""
    return int(agent_hierarchy.winner(np.asarray(x, dtype=np.int64)[None], 0))


def house_problem(strengths=None, world=None, learning=None) -> Problem:
    """The house robot as a Problem: `strengths` r_1..r_8 (default: W-learning's as this project knows
    it, `wl evaluate --method w-learning`'s collection) and the world of `WorldConfig` `world` (default:
    the calibrated default world). `learning`, a `LearnConfig`, gives the Q and W phases, rates and
    starting values instead of W-learning's recipe (as the engine would learn with it).

    Its learning is the project's tuned one where the interface has the same knob: the Q and W phases,
    rates and starting values of W-learning's recipe (recipes/found/w-learning.toml), the nets of q's
    (recipes/found/q.toml: hidden units, learning rate, exploration, 1,400-step trials, replays), and
    hierarchical's switch among the five agents of §4. The interface gives its full-space learners one
    budget, q's 100 trials x 1,400 steps, where the compiled house robot gives q-table 20 million random
    steps and w-learning-full 30,000 steps replayed 20 times: those two are not the house robot's here."""
    from wlcli.agents.collection import HIERARCHICAL_AGENTS
    from wlcli.experiment.plan import resolve

    plan, nets = resolve("w-learning", seed=0, scale="paper"), resolve("q", seed=0, scale="paper").learn
    r = plan.weights if strengths is None else np.asarray(strengths, dtype=float)
    index = {name: j for j, name in enumerate(COMPONENT_NAMES)}
    agents = tuple(
        Agent(name, senses=tuple(index[c] for c in senses), reward=CONDITIONS[name], strength=float(r[i]))
        for i, (name, senses) in enumerate(zip(AGENT_NAMES, SENSES, strict=True))
    )
    lc = plan.learn if learning is None else learning
    return Problem(
        name="house",
        make_env=lambda: gym.make("wl/HouseRobot-v0", config=world),
        components=tuple(int(n) for n in STATE_NVEC),
        observe=lambda obs, env: tuple(int(v) for v in obs),
        agents=agents,
        gamma=lc.gamma,
        episode_steps=1000,
        q_steps=lc.q_steps,
        w_steps=lc.w_steps,
        alpha=lc.alpha,
        beta=lc.beta,
        q_init=lc.q_init,
        w_init=lc.w_init,
        program=hand_coded,
        hierarchy=agent_order,
        switch_agents=tuple(HIERARCHICAL_AGENTS),
        full_steps=nets.trials * nets.trial_steps,
        epsilon=nets.epsilon,
        net_hidden=nets.hidden,
        net_lr=nets.net_lr,
        trial_steps=nets.trial_steps,
        sweeps=nets.sweeps,
    )


class EngineDraws:
    """The draws of one world's stream of the compiled engine (SplitMix64: `wlcli.world.kernels.rand_int`
    and `rand_float`), behind the two Generator methods the problem's Python driver calls: the engine
    draws the Q phase's moves, negotiated's first leaders, random's and the plain program's moves so."""

    def __init__(self, seq: np.random.SeedSequence) -> None:
        self.state = np.array([seq.generate_state(1, np.uint64)[0]], dtype=np.uint64)

    def integers(self, n) -> int:
        return int(K.rand_int(self.state, 0, int(n)))

    def random(self) -> float:
        return float(K.rand_float(self.state, 0))


class EngineHouses(gym.Wrapper):
    """The house robot's env whose houses are the engine's: `reset(seed=j)` starts world j of `seeds` (its
    stream as `HouseBatch(seeds=...)` starts it), and a reset without a seed draws the next house from the
    world's stream as it stands, as the engine's learning draws a new house every `house_steps`. (The env's
    own reset without a seed draws from a fresh SeedSequence spawn, as its vector env does.)"""

    def __init__(self, env: HouseRobotEnv, seeds: list[np.random.SeedSequence]) -> None:
        super().__init__(env)
        self.seeds, self.started = list(seeds), False

    def reset(self, *, seed=None, options=None):
        if seed is None and self.started:
            batch = self.env.unwrapped.batch
            if not K.reset_world(0, *batch.kernel_args, batch.obs):
                raise ProblemError("problem house: no connected house found (the world's house_attempts)")
            return batch.obs[0].copy(), {}
        if seed is None or not 0 <= seed < len(self.seeds):
            raise ProblemError(f"EngineHouses: reset(seed={seed!r}); allowed is a world index 0-{len(self.seeds) - 1}")
        self.started = True
        return self.env.reset(options={"seed_sequence": self.seeds[seed]})


def _on_engine_houses(problem: Problem, seeds, limit: int, world) -> Problem:
    import dataclasses

    def make_env():
        return gym.wrappers.TimeLimit(EngineHouses(HouseRobotEnv(config=world), seeds), max_episode_steps=limit)

    return dataclasses.replace(problem, make_env=make_env)


def engine_learning(problem: Problem, seed: np.random.SeedSequence, *, house_steps: int, world=None):
    """(the problem on the engine's houses, its `Streams`) for the Python driver to learn as the engine's
    tabular family learns collection c from seeds[c] = `seed` (`wlcli.families.tabular.learn`): its houses
    from child 0 of the seed, a new one every `house_steps`; its moves from child 1's SplitMix64 stream;
    its starting tables from a Generator of child 2. Pass both to `wlcli.problems.learn(..., given=)`."""
    p = _on_engine_houses(problem, [child(seed, 0)], house_steps, world)
    return p, Streams(0, EngineDraws(child(seed, 1)), np.random.default_rng(child(seed, 2)))


def engine_episodes(problem: Problem, seed: np.random.SeedSequence, houses: int, *, steps: int, world=None):
    """(the problem on the engine's scoring houses, and for each house j (its steps, its `play(..., given=)`
    pair)) as the engine's tabular family scores one repetition of `houses` houses and `steps` steps from
    `seed` (`wlcli.families.tabular.evaluate`): house j from child (1, j) of the seed, its draws from that
    house's child 0, its share of the steps as `split_steps` gives it (a house is never redrawn while scored)."""
    from wlcli.results.stats import split_steps

    seeds, shares = [child(seed, 1, j) for j in range(houses)], [int(n) for n in split_steps(steps, houses)]
    p = _on_engine_houses(problem, seeds, max(shares), world)
    return p, [(n, ([j], EngineDraws(child(h, 0)))) for j, (h, n) in enumerate(zip(seeds, shares, strict=True))]


def bench_engine(problem: Problem, steps: int = 20_000, repeats: int = 3, factor: int = 50) -> dict:
    """The house robot's learning by both drivers (`wl bench --problem house`): W=Q's Q phase of `steps`
    steps through the problem interface's Python driver and `factor` x `steps` through the compiled engine
    (`families.tabular.learn`, one world), steps per second, the medians of `repeats`; each repeat first
    requires both to learn the same tables from the same streams over `steps` (`engine_learning`)."""
    import dataclasses
    import statistics
    import time

    from wlcli.agents.layout import flat
    from wlcli.config import WorldConfig
    from wlcli.families import tabular
    from wlcli.learning import LearnConfig
    from wlcli.problems.core import learn
    from wlcli.selection.registry import get_method

    wq, world, r = get_method("wq"), WorldConfig(), np.array([a.strength for a in problem.agents])[None]
    p = dataclasses.replace(problem, q_steps=steps, w_steps=0)

    def config(n: int) -> LearnConfig:
        return LearnConfig(q_steps=n, w_steps=0, alpha=p.alpha, gamma=p.gamma, q_init=p.q_init, w_init=p.w_init)

    tabular.learn(wq, r, world, config(10), [np.random.SeedSequence(0)])  # compiled (or loaded) before timing
    python, engine = [], []
    for k in range(repeats):
        seq = np.random.SeedSequence(k)
        pp, given = engine_learning(p, seq, house_steps=1000)
        start = time.perf_counter()
        ours = learn(pp, "wq", driver="python", given=given)
        python.append(steps / (time.perf_counter() - start))
        if not np.array_equal(flat(ours.q), tabular.learn(wq, r, world, config(steps), [seq]).q):
            raise ProblemError("problem house: the Python driver and the engine learnt different tables")
        start = time.perf_counter()
        tabular.learn(wq, r, world, config(steps * factor), [seq])
        engine.append(steps * factor / (time.perf_counter() - start))
    py, en = statistics.median(python), statistics.median(engine)
    return {"steps": steps, "engine_steps": steps * factor, "python_steps_per_s": py, "engine_steps_per_s": en,
            "engine_over_python": en / py, "same_tables": True}  # fmt: skip


PROBLEM = house_problem()
"""As `wl problem wlcli/experiment/house_problem.py` looks for it."""
