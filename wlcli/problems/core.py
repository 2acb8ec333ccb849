"""The problem interface and its Python loops (see `wlcli.problems`)."""

from __future__ import annotations

import inspect
import math
import numbers
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wlcli import defaults as D
from wlcli.agents import tables as agent_tables
from wlcli.agents.layout import flat, layout, places, states_of
from wlcli.problems.boundary import RESET_API, STEP_API, ProblemError, _call, _shown, objectives, open_env  # noqa: F401
from wlcli.selection import arbiters
from wlcli.selection.registry import METHODS as REGISTRY

METHODS = (
    "random",
    "program",
    "agent-hierarchy",
    "q-table",
    "q",
    "hierarchical",
    "wq",
    "w-learning",
    "w-learning-full",
    "negotiated",
    "collective-happiness",
    "collective-unhappiness",
)
"""What `learn` and `evaluate` run, named as the house robot's methods are (`wl methods`): random
actions; the problem's fixed program and its fixed switch over the learnt agents (`agent-hierarchy`,
where the problem gives one); the monolithic Q-learner over the whole observation on the env's own
reward, in a lookup table (`q-table`) and in nets (`q`, the paper's §3); Hierarchical Q-learning (§4,
its switch in nets over the whole observation); and the arbiters over the agents (§5-§10), W-learning
also over the whole observation (`w-learning-full`, §7, its W in nets as the house robot's)."""

FULL_SPACE = tuple(m for m in METHODS if m in REGISTRY and REGISTRY[m].full_space)
"""The methods that learn over the whole observation (their experience: `Problem.full_steps`), as the
registry marks them (`Method.full_space`): q-table, q, hierarchical, w-learning-full."""


MAX_STEPS = 10_000_000
"""The most steps one phase of learning (`q_steps`, `w_steps`, `full_steps`) or one learning's held-out
scoring (episodes x steps) may take: about 10 minutes at the Python loops' 16,000 steps a second
(Ant World on one core, `wl bench --problem ant`), more for a slower env."""

MAX_EPISODES = 1_000_000
"""The most held-out episodes of one scoring (each has its own seed, drawn before the first)."""

MAX_BYTES = 2_000_000_000
"""The most memory one learning's tables, W, nets and remembered steps may take (2 GB)."""


def real(value) -> float | None:
    """`value` as a float if it is one finite real number (a bool, an int, a float, a numpy scalar of
    those kinds, or an array holding one such value), else None."""
    t = type(value)
    try:
        if t is bool or t is int or t is float or isinstance(value, numbers.Real | np.bool_):
            v = float(value)
        elif isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "biuf":
            v = float(value.reshape(()))
        else:
            return None
    except (OverflowError, TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _objective(reward) -> int | None:
    """The objective an agent's `reward` names (an int, 0 or more; not a bool), else None (a function)."""
    if isinstance(reward, int | np.integer) and not isinstance(reward, bool | np.bool_) and reward >= 0:
        return int(reward)
    return None


def check_real(value, what: str, low: float, high: float, *, low_open: bool = False, high_open: bool = False):
    """Raise ProblemError unless `value` is a finite real number in the interval given: `what` is the
    part ("problem P: alpha"), named with the value and the interval allowed."""
    v = real(value) if not isinstance(value, bool | np.bool_) else None
    if v is None or v < low or v > high or (low_open and v == low) or (high_open and v == high):
        span = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open or high == math.inf else ']'}"
        if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):  # NaN and inf too
            raise ProblemError(f"{what} {value!r} is outside {span}; allowed is a finite number in it")
        raise ProblemError(f"{what} is {_shown(value)}; allowed is a finite number in {span}")
    return v


def check_scoring(episodes, steps, what: tuple[str, str] = ("episodes", "steps")) -> None:
    """Raise ProblemError unless a scoring of `episodes` episodes of at most `steps` steps is in bounds:
    whole numbers of 1 or more, episodes up to MAX_EPISODES, both together up to MAX_STEPS (`what`:
    the two names, as the command's options are spelt)."""
    e_name, s_name = what
    for name, v in ((e_name, episodes), (s_name, steps)):
        if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < 1:
            raise ProblemError(f"{name} {v!r}: allowed is a whole number, 1 or more")
    if episodes > MAX_EPISODES:
        raise ProblemError(f"{e_name} {episodes:,}: allowed are 1 to {MAX_EPISODES:,} episodes")
    if episodes * steps > MAX_STEPS:
        raise ProblemError(
            f"{e_name} {episodes:,} x {s_name} {steps:,}: up to {episodes * steps:,} steps (about "
            f"{_duration(episodes * steps)}); allowed are up to {MAX_STEPS:,} steps a scoring (fewer episodes or steps)"
        )


def _duration(steps: int) -> str:
    """How long `steps` of the Python loops take, at 16,000 a second (Ant World's)."""
    s = steps / 16_000
    return f"{s / 3600:,.1f} hours" if s >= 3600 else f"{s / 60:,.0f} minutes" if s >= 60 else f"{s:.0f} s"


def _size(n: float) -> str:
    for unit, k in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= k:
            return f"{n / k:,.1f} {unit}"
    return f"{n / 1e3:,.1f} kB"


@dataclass(frozen=True)
class Step:
    """What an agent's reward function sees of one step: the components before (x) and after (y),
    the action, the env's reward, whether the episode ended, and the env's info."""

    x: tuple[int, ...]
    action: int
    y: tuple[int, ...]
    env_reward: float
    """The env's reward; for an env with a vector reward, its objectives weighed (`Problem.weights`)."""
    terminated: bool
    truncated: bool
    info: dict
    vector: tuple[float, ...] = ()
    """The env's vector reward, one value per objective (MO-Gymnasium's `reward_space`); () for a scalar one."""


@dataclass(frozen=True)
class Agent:
    """One selfish agent: the components it senses (indices into the problem's components), the
    condition it is rewarded for (a function of a `Step`, read as 0/1 or a number; or, for an env
    with a vector reward, the index of the objective it is rewarded by), its strength."""

    name: str
    senses: tuple[int, ...]
    reward: Callable[[Step], Any] | int
    """A function of a `Step`, or an int j: objective j of the env's vector reward (`Step.vector[j]`)."""
    strength: float = 1.0


@dataclass(frozen=True)
class StepKernels:
    """A problem's rules as numba njit functions, for the compiled driver (`wlcli.problems.compiled`,
    its signatures): the same world as `make_env`'s env, number for number, so that its tabular
    methods learn and score in one compiled loop, to the bit what the Python loops give (Ant World's:
    `wlcli.problems.ant_kernels`). A world is an int64 `state` array, its randomness a PCG64 state
    (`ant_kernels.rng_from`), drawn from as the env draws from its `np_random`.

    A problem made from another (dataclasses.replace) with another env, observe, components or
    agents' rewards must give its own kernels or none (kernels=None): nothing can check that two
    pieces of code compute the same world."""

    reset: Any
    """reset(state, rng): a fresh episode, as the env's reset."""
    step: Any
    """step(state, rng, action, events) -> (the env's reward, terminated): the step's events into `events`."""
    observe: Any
    """observe(state, x): the components' values into the int64 array x, as the problem's `observe`."""
    signals: Any
    """signals(events, x, y, out): each agent's reward condition (its `reward`'s value) into out, from
    the step's events and the components before (x) and after (y)."""
    state_size: int
    """The length of a world's state array."""
    events: int = 0
    """The length of a step's events array."""
    episode_limit: int | None = None
    """The steps after which the env truncates an episode (its TimeLimit's max_episode_steps), or None."""
    program: Any = None
    """program(x, rng) -> action: the problem's fixed program compiled (it draws from rng if it draws)."""
    hierarchy: Any = None
    """hierarchy(x) -> agent index: the problem's fixed switch compiled."""


DRIVERS = ("auto", "compiled", "python")
"""`learn` and `evaluate`'s loops: the compiled one where the problem has kernels and the method is
one it covers (`wlcli.problems.compiled.COVERED`), else the Python one (auto); either, forced."""


@dataclass(frozen=True)
class Problem:
    """An env with discrete observations, split into components, and the agents over them."""

    name: str
    make_env: Callable[[], Any]
    components: tuple[int, ...]
    """The number of values of each observation component (its `nvec`)."""
    observe: Callable[[Any, Any], Sequence[int]]
    """observation, env -> the components' values (each 0 <= v < components[j])."""
    agents: tuple[Agent, ...]
    gamma: float = D.GAMMA
    episode_steps: int = 200
    """Steps at most in a held-out episode, where a command is given none (`--steps`)."""
    q_steps: int = 50_000
    """The Q phase: steps of uniform random actions in which every agent learns its table."""
    w_steps: int = 20_000
    """W-learning's W phase."""
    alpha: float = D.ALPHA
    beta: float = D.BETA
    q_init: float = D.Q_INIT
    w_init: float = D.W_INIT
    program: Callable[..., int] | None = None
    """A fixed program that calibrates the problem, if it has one: components -> action, or
    (components, rng) -> action for one that draws at random (the evaluation's numpy Generator). It may
    also name whose goal the action serves, returning (action, agent index or -1): a held-out episode
    then counts that agent's share of the steps, as the house robot's plain program does (the Python
    driver; a compiled `kernels.program` gives the action alone)."""
    hierarchy: Callable[[tuple[int, ...]], int] | None = None
    """A fixed switch (components -> the index of the agent to obey): `agent-hierarchy`, the learnt
    agents obeyed in the order of the problem's program (the house robot's issue-21 probe)."""
    switch_agents: tuple[int, ...] | None = None
    """Hierarchical Q-learning's switch chooses among these agents (indices into `agents`; None: all).
    The house robot's switch chooses among 5 of its 8 (§4)."""
    full_steps: int | None = None
    """Steps of experience of the learners over the whole observation (`FULL_SPACE`): q-table's
    random actions, q's trials, hierarchical's switch phase, w-learning-full's W phase. None: q_steps."""
    epsilon: float = D.EPSILON
    """Exploration while acting (q's trials, hierarchical's switch): a random action (agent) with this chance."""
    net_hidden: int = D.HIDDEN
    """q and hierarchical's switch: one net per output, the one-hot components in, this many tanh
    units, one value out (§3.2)."""
    net_lr: float = D.NET_LR
    trial_steps: int = D.TRIAL_STEPS
    """The nets' full_steps come in trials of this many steps, each replayed backward `sweeps` times (Lin)."""
    sweeps: int = D.SWEEPS
    weights: tuple[float, ...] | None = None
    """For an env with a vector reward (MO-Gymnasium's convention: a `reward_space` Box of one value
    per objective): the weight of each objective in the env's reward (`Step.env_reward`), which the
    learners over the whole observation learn from and a held-out episode scores. None: each 1 (their sum).
    An agent is rewarded by an objective of its own by naming its index (`Agent(reward=j)`)."""
    extra: dict = field(default_factory=dict)
    kernels: StepKernels | None = None
    """The problem's rules compiled, if it gives them: its tabular methods then learn and score in the
    compiled driver (`wlcli.problems.compiled`), to the bit what the Python loops give."""

    @property
    def full(self) -> int:
        return self.q_steps if self.full_steps is None else self.full_steps

    @property
    def switch(self) -> tuple[int, ...]:
        """The agents Hierarchical Q-learning's switch chooses among."""
        return tuple(range(len(self.agents))) if self.switch_agents is None else tuple(self.switch_agents)

    def check(self) -> None:
        """Raise ProblemError naming the first missing or inconsistent part."""
        try:
            self._check()
        except TypeError as err:
            raise ProblemError(f"problem {self.name}: a part has the wrong type ({err})") from None

    def _check(self) -> None:
        if not self.name:
            raise ProblemError("problem: a name is needed")
        if not callable(self.make_env):
            raise ProblemError(f"problem {self.name}: make_env must be a function that returns a Gymnasium env")
        if not callable(self.observe):
            raise ProblemError(f"problem {self.name}: observe must be a function (observation, env) -> components")
        comps = tuple(self.components)
        if not comps or any(not isinstance(n, (int, np.integer)) or n < 1 for n in comps):
            raise ProblemError(f"problem {self.name}: components {comps!r} must be 1 or more counts, each at least 1")
        if not self.agents:
            raise ProblemError(f"problem {self.name}: no agents; allowed is 1 or more")
        names = [a.name for a in self.agents]
        if len(set(names)) != len(names):
            raise ProblemError(f"problem {self.name}: agent names repeat ({', '.join(names)}); each must be its own")
        for a in self.agents:
            if not isinstance(a.senses, tuple | list) or not a.senses:
                raise ProblemError(f"problem {self.name}: agent {a.name} senses nothing; give it 1 or more components")
            bad = [j for j in a.senses if not isinstance(j, (int, np.integer)) or not 0 <= j < len(comps)]
            if bad or len(set(a.senses)) != len(a.senses):
                raise ProblemError(
                    f"problem {self.name}: agent {a.name} senses {tuple(a.senses)!r}; allowed are distinct "
                    f"component indices 0-{len(comps) - 1}"
                )
            if isinstance(a.reward, bool | np.bool_) or not (callable(a.reward) or _objective(a.reward) is not None):
                raise ProblemError(
                    f"problem {self.name}: agent {a.name}'s reward is {_shown(a.reward)}; allowed is a function of a "
                    "Step, or the index (0 or more) of an objective of the env's vector reward"
                )
            n = math.prod(int(comps[j]) for j in a.senses)
            if n * 8 > MAX_BYTES:
                raise ProblemError(
                    f"problem {self.name}: agent {a.name} senses {n:,} states; its table would take over "
                    f"{_size(n * 8)}; allowed is up to {_size(MAX_BYTES)} (fewer values in the components it senses)"
                )
            check_real(a.strength, f"problem {self.name}: agent {a.name}'s strength", 0.0, 1.0, low_open=True)
        if self.program is not None and not callable(self.program):
            raise ProblemError(f"problem {self.name}: program must be a function (components -> action)")
        if self.hierarchy is not None and not callable(self.hierarchy):
            raise ProblemError(f"problem {self.name}: hierarchy must be a function (components -> agent index)")
        if self.switch_agents is not None:
            sw = tuple(self.switch_agents)
            if (
                not sw
                or len(set(sw)) != len(sw)
                or any(not isinstance(j, (int, np.integer)) or not 0 <= j < len(self.agents) for j in sw)
            ):
                raise ProblemError(
                    f"problem {self.name}: switch_agents {sw!r}; allowed are distinct agent indices "
                    f"0-{len(self.agents) - 1}"
                )
        if self.weights is not None:
            if not isinstance(self.weights, tuple | list) or not self.weights:
                raise ProblemError(
                    f"problem {self.name}: weights is {_shown(self.weights)}; allowed is one number per objective "
                    "of the env's vector reward, or None"
                )
            for j, w in enumerate(self.weights):
                if isinstance(w, bool | np.bool_) or real(w) is None:
                    raise ProblemError(f"problem {self.name}: weights[{j}] is {_shown(w)}; allowed is a finite number")
        if self.kernels is not None:
            self._check_kernels()
            if any(_objective(a.reward) is not None for a in self.agents):
                raise ProblemError(
                    f"problem {self.name}: an agent's reward names an objective, but its kernels compute the "
                    "agents' rewards (kernels.signals); give a function of a Step, or kernels=None"
                )
        for name, low, high in (("gamma", 0.0, 1.0), ("alpha", 0.0, 1.0), ("beta", 0.0, 1.0),
                                ("epsilon", 0.0, 1.0), ("net_lr", 0.0, math.inf), ("q_init", 0.0, math.inf),
                                ("w_init", 0.0, math.inf)):  # fmt: skip
            check_real(getattr(self, name), f"problem {self.name}: {name}", low, high,
                       low_open=name in ("alpha", "beta", "net_lr"), high_open=name in ("gamma", "net_lr"))  # fmt: skip
        for name, low, high in (("q_steps", 1, MAX_STEPS), ("w_steps", 0, MAX_STEPS), ("full_steps", 1, MAX_STEPS),
                                ("episode_steps", 1, MAX_STEPS), ("trial_steps", 1, MAX_STEPS),
                                ("sweeps", 1, 1000), ("net_hidden", 1, 10_000)):  # fmt: skip
            v = getattr(self, name)
            if v is None and name == "full_steps":
                continue
            if not isinstance(v, int | np.integer) or isinstance(v, bool) or not low <= v <= high:
                raise ProblemError(
                    f"problem {self.name}: {name} {v!r}: allowed is a whole number from {low:,} to {high:,}"
                    + (" (about 10 minutes of the Python loops)" if high == MAX_STEPS else "")
                )

    def _check_kernels(self) -> None:
        from numba.core.registry import CPUDispatcher

        k = self.kernels
        if not isinstance(k, StepKernels):
            raise ProblemError(f"problem {self.name}: kernels is {_shown(k)}; allowed is a StepKernels or None")
        for name in ("reset", "step", "observe", "signals", "program", "hierarchy"):
            fn = getattr(k, name)
            if not isinstance(fn, CPUDispatcher) and not (fn is None and name in ("program", "hierarchy")):
                shown = "a Python function, not compiled" if callable(fn) else _shown(fn)
                raise ProblemError(f"problem {self.name}: kernels.{name} is {shown}; allowed is a numba njit function")
        for name, low in (("state_size", 1), ("events", 0), ("episode_limit", 1)):
            v = getattr(k, name)
            if name == "episode_limit" and v is None:
                continue
            if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < low:
                raise ProblemError(
                    f"problem {self.name}: kernels.{name} {v!r}: allowed is a whole number, {low} or more"
                )

    def subspace_sizes(self) -> np.ndarray:
        """The states of each agent's subspace (`check_memory` bounds them before a table is made)."""
        return np.array([math.prod(int(self.components[j]) for j in a.senses) for a in self.agents], dtype=np.int64)

    @property
    def states(self) -> int:
        """The states of the whole observation (a Python int: the product of the components' counts)."""
        return math.prod(int(n) for n in self.components)


def n_actions(problem: Problem) -> int:
    """The actions of the problem's env (built, checked by `open_env`, closed)."""
    env, n = open_env(problem)
    close = getattr(env, "close", None)
    if callable(close):
        _call(problem.name, "the env's close", close)
    return n


class _Env:
    """The problem's env with its observations read as checked components, and every reset and step
    checked against Gymnasium's API (`RESET_API`, `STEP_API`), the reward a finite real number."""

    def __init__(self, problem: Problem, seed: int) -> None:
        self.env, self.n_actions = open_env(problem)
        self.problem, self.steps = problem, 0
        self.objectives = objectives(self.env)
        d = self.objectives
        self.weights = np.ones(d) if problem.weights is None else np.asarray(problem.weights, dtype=np.float64)
        self.rewarded_by = [_objective(a.reward) for a in problem.agents]
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        p = self.problem
        out = _call(p.name, "the env's reset", lambda: self.env.reset(seed=seed), hint=RESET_API)
        if not isinstance(out, tuple) or len(out) != 2 or not isinstance(out[1], dict):
            raise ProblemError(
                f"problem {p.name}: the env's reset returned {_shown(out)}; {RESET_API} (an env of the old Gym "
                "API returns the observation alone)"
            )
        self.x = self.read(out[0])

    def read(self, obs) -> tuple[int, ...]:
        p = self.problem
        values = _call(p.name, "observe", p.observe, obs, self.env)
        try:
            x = tuple(operator.index(v) for v in values)
        except TypeError:
            raise ProblemError(f"problem {p.name}: observe gave {values!r}; allowed are whole numbers") from None
        if len(x) != len(p.components) or any(not 0 <= v < n for v, n in zip(x, p.components, strict=True)):
            raise ProblemError(
                f"problem {p.name}: observe gave {x!r}; allowed are {len(p.components)} values, each below "
                f"its component's count {tuple(p.components)!r}"
            )
        return x

    def step(self, action: int) -> Step:
        p = self.problem
        out = _call(p.name, "the env's step", self.env.step, action, hint=STEP_API)
        self.steps += 1
        if not isinstance(out, tuple) or len(out) != 5:
            old = " (the old Gym API's 4-tuple has one done)" if isinstance(out, tuple) and len(out) == 4 else ""
            raise ProblemError(f"problem {p.name}: the env's step returned {_shown(out)}; {STEP_API}{old}")
        obs, reward, terminated, truncated, info = out
        vector = self.vector(reward) if self.objectives else ()
        r = float(self.weights @ np.asarray(vector)) if self.objectives else real(reward)
        if r is None:
            raise ProblemError(
                f"problem {p.name}: the env's step {self.steps} gave the reward {_shown(reward)}; allowed is a "
                "finite real number"
            )
        for name, flag in (("terminated", terminated), ("truncated", truncated)):
            if not isinstance(flag, bool | np.bool_):
                raise ProblemError(
                    f"problem {p.name}: the env's step gave {name} {_shown(flag)}; allowed is a bool ({STEP_API})"
                )
        if not isinstance(info, dict):
            raise ProblemError(f"problem {p.name}: the env's step gave info {_shown(info)}; allowed is a dict")
        y = self.read(obs)
        step = Step(self.x, int(action), y, r, bool(terminated), bool(truncated), dict(info), vector)
        if terminated or truncated:
            self.reset()
        else:
            self.x = y
        return step

    def vector(self, reward) -> tuple[float, ...]:
        """A vector reward as its objectives' values, checked: one finite real number per objective."""
        d = self.objectives
        try:
            values = np.asarray(reward, dtype=np.float64)
        except (TypeError, ValueError):
            values = None
        if values is None or values.shape != (d,) or not np.all(np.isfinite(values)):
            raise ProblemError(
                f"problem {self.problem.name}: the env's step {self.steps} gave the reward {_shown(reward)}; its "
                f"reward_space has {d} objectives, allowed is an array of {d} finite numbers"
            )
        return tuple(float(v) for v in values)

    def signals(self, s: Step) -> list[float]:
        """Every agent's reward for step `s`, each checked: a finite real number (an objective's value
        for an agent rewarded by one)."""
        p, out = self.problem, []
        for a, j in zip(p.agents, self.rewarded_by, strict=True):
            if j is not None:
                out.append(s.vector[j])
                continue
            value = _call(p.name, f"agent {a.name}'s reward", a.reward, s)
            v = real(value)
            if v is None:
                raise ProblemError(
                    f"problem {p.name}: agent {a.name}'s reward returned {_shown(value)} at the env's step "
                    f"{self.steps}; allowed is a finite real number (a bool, an int or a float)"
                )
            out.append(v)
        return out


def _takes_rng(program) -> bool:
    """A program is components -> action, or (components, rng) -> action where it draws at random:
    two required positional parameters."""
    try:
        params = inspect.signature(program).parameters.values()
    except (TypeError, ValueError):
        return False
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(1 for p in params if p.kind in kinds and p.default is inspect.Parameter.empty) >= 2


class _Nets:
    """One small net per output (the paper's §3.2 design): the components one-hot in, `hidden` tanh
    units, one linear value out; plain SGD on the squared error of the output that acted. The nets'
    arithmetic is the house robot's full-space nets' (`wlcli.agents.nets`: float32, one stack of
    lanes, Lin's backward replay), written once: W1[1, inputs, hidden, lanes], b1[1, hidden, lanes],
    w2[1, hidden, lanes], b2[1, lanes], the lanes past `outputs` zero and unread."""

    def __init__(self, components: tuple[int, ...], outputs: int, hidden: int, rng: np.random.Generator) -> None:
        from wlcli.agents.lanes import LANES

        self.offsets = np.concatenate([[0], np.cumsum(components)[:-1]]).astype(np.int64)
        inputs = int(sum(components))
        self.outputs, self.hidden, self.inputs = outputs, hidden, inputs
        lanes = LANES * -(-outputs // LANES)
        w1 = rng.uniform(-0.1, 0.1, (outputs, hidden, inputs))  # drawn as before the nets were the house's
        w2 = rng.uniform(-0.1, 0.1, (outputs, hidden))
        self.W1 = np.zeros((1, inputs, hidden, lanes), np.float32)
        self.W1[0, :, :, :outputs] = w1.transpose(2, 1, 0)
        self.b1 = np.zeros((1, hidden, lanes), np.float32)
        self.w2 = np.zeros((1, hidden, lanes), np.float32)
        self.w2[0, :, :outputs] = w2.T
        self.b2 = np.zeros((1, lanes), np.float32)
        self._z, self._v = np.zeros((1, hidden * lanes), np.float32), np.zeros((1, lanes), np.float32)
        self._za = np.zeros((1, hidden), np.float32)

    @property
    def weights(self) -> int:
        return self.outputs * (self.inputs * self.hidden + 2 * self.hidden + 1)

    def _arrays(self) -> tuple:
        return self.W1, self.b1, self.w2, self.b2

    def values(self, x) -> np.ndarray:
        """Every output's value at components x (float32)."""
        from wlcli.agents import nets

        hot = (self.offsets + np.asarray(x, dtype=np.int64))[None]
        out = np.zeros((1, self.outputs), np.float32)
        nets.net_values(*self._arrays(), np.zeros(1, np.int64), hot, False, self._z[0], self._v[0], out)
        return out[0]

    def replay(self, memory: list, sweeps: int, lr: float) -> bool:
        """Lin's backward replay of one trial's (x, a, reward, y, cont) steps (`nets.q_replay_range`);
        False if an error stopped being finite (the nets diverged)."""
        from wlcli.agents import nets

        X = (self.offsets + np.array([m[0] for m in memory], dtype=np.int64))[None]
        Y = (self.offsets + np.array([m[3] for m in memory], dtype=np.int64))[None]
        A = np.array([[m[1] for m in memory]], dtype=np.int64)
        R = np.array([[m[2] for m in memory]], dtype=np.float32)
        G = np.array([[m[4] for m in memory]], dtype=np.float32)
        frozen = tuple(np.zeros((0, *a.shape[1:]), np.float32) for a in self._arrays())  # live targets
        writes, status = np.zeros(1, np.int64), np.full(1, -1, np.int64)
        nets.q_replay_range(0, 1, *self._arrays(), self.outputs, X, A, R, Y, sweeps, np.float32(lr), G, False,
                            self._z, self._v, self._za, frozen, writes, status)  # fmt: skip
        return bool(status[0] < 0)

    def replay_w(self, xs, winners, targets: np.ndarray, sweeps: int, lr: float) -> bool:
        """W-learning's replay over the whole observation (`nets.w_replay_range`): `sweeps` backward passes
        in which every output but the step's winner moves toward its target (targets [T, outputs]: what
        each agent lost); False if an error stopped being finite."""
        from wlcli.agents import nets

        X = (self.offsets + np.asarray(xs, dtype=np.int64))[None]
        KW = np.asarray(winners, dtype=np.int64)[None]
        D = np.zeros((1, X.shape[1], self.W1.shape[3]), np.float32)  # a target for every lane
        D[0, :, : self.outputs] = targets
        err, writes, status = np.zeros((1, self.W1.shape[3]), np.float32), np.zeros(1, np.int64), np.full(1, -1)
        nets.w_replay_range(0, 1, *self._arrays(), self.outputs, np.ascontiguousarray(X), np.ascontiguousarray(KW), D,
                            sweeps, np.float32(lr), False, self._z, self._v, err, writes, status)  # fmt: skip
        return bool(status[0] < 0)


@dataclass
class Learnt:
    """The agents' tables (and W, a table or nets, as the method has them), for one method."""

    method: str
    q: list[np.ndarray]  # agent i: [states_i, actions]
    w: list[np.ndarray]  # agent i: [states_i] (w-learning-full: none, its W is in `nets`)
    table: np.ndarray | None = None  # q-table's [prod(components), actions]
    steps: int = 0
    updates: int = 0
    """Value updates made while learning, counted per agent as the paper counts them (its table of
    the methods: an agent's Q write is 1, W-learning's loser writes its Q and its W, 2)."""
    nets: _Nets | None = None
    """q's nets (an output per action), hierarchical's switch (an output per agent it chooses among),
    w-learning-full's W nets (an output per agent)."""
    program_rng: bool = False
    """`program`: whether the problem's program takes the evaluation's rng (`_takes_rng`)."""


def _compiled(problem: Problem, method: str, driver: str) -> bool:
    """Whether `method` runs in the compiled driver (`DRIVERS`); driver "compiled" where it cannot is
    a ProblemError."""
    if driver not in DRIVERS:
        raise ProblemError(f"driver {driver!r}: allowed are {', '.join(DRIVERS)}")
    if driver == "python":
        return False
    covered = False
    if problem.kernels is not None:
        from wlcli.problems import compiled

        covered = compiled.covers(problem, method)
    if driver == "compiled" and not covered:
        why = "it gives no kernels" if problem.kernels is None else f"its kernels cover {', '.join(compiled.COVERED)}"
        raise ProblemError(
            f"problem {problem.name}: method {method} has no compiled loop ({why}, less a program or switch they "
            "lack); allowed with driver 'compiled' are those, else driver 'auto' or 'python'"
        )
    return covered


@dataclass(frozen=True)
class Streams:
    """A learning's random streams: the seed of the env's first reset, the generator the driver draws
    its actions from (`integers(n)`: Q-phase moves, negotiated's first leaders, a program's moves;
    `random()` for the nets' exploration), and the generator the starting tables are drawn from.
    `streams(seed)` makes them from one seed; a caller that must reproduce another engine's draws
    gives its own (`wlcli.experiment.house_problem.engine_streams`: the house robot's compiled engine)."""

    env_seed: int
    actions: Any
    init: Any


def streams(seed: int) -> Streams:
    """The streams of a learning from `seed`: children 0, 1, 2 of `SeedSequence(seed)` for the env's
    seed, the actions and the starting tables (as the house robot's engine spawns its own)."""
    env_seq, act_seq, init_seq = np.random.SeedSequence(seed).spawn(3)
    return Streams(int(env_seq.generate_state(1)[0]), np.random.default_rng(act_seq), np.random.default_rng(init_seq))


def learn(
    problem: Problem,
    method: str,
    seed: int = 1,
    start_q: list[np.ndarray] | None = None,
    driver: str = "auto",
    *,
    given: Streams | None = None,
) -> Learnt:
    """The Q phase, then the method's own learning, from `seed` (or from the streams `given`: `Streams`,
    which the Python driver draws from; driver auto then takes it).

    With `start_q` (one table per agent, as `Learnt.q`) the Q phase is skipped and learning starts
    from copies of those tables: the W or switch phase alone, nothing for the arbiters that read the
    tables as they stand (the strength search, `wlcli.experiment.problem_search`, scales one Q phase by each
    candidate's strengths). `driver` (`DRIVERS`): the compiled loop where the problem's kernels
    cover the method (the same tables to the bit), else the Python loop over its env."""
    problem.check()
    if method not in METHODS:
        raise ProblemError(f"method {method!r}: allowed are {', '.join(METHODS)}")
    fast = _compiled(problem, method, "python" if given is not None and driver == "auto" else driver)
    if given is not None and fast:
        raise ProblemError("given streams are the Python driver's; allowed with them is driver 'python'")
    s = streams(seed) if given is None else given
    env_seed = s.env_seed
    if fast:  # the world is the kernels', seeded as the env would be
        from wlcli.problems import compiled

        env, (A, limit) = None, compiled.prepare(problem)
    else:
        env = _Env(problem, env_seed)
        A = env.n_actions
    rng, init = s.actions, s.init
    agents = problem.agents
    check_memory(problem, method, A)
    sizes = problem.subspace_sizes()
    # Hierarchical Q-learning's agents learn at reward 1 (§4); its switch weighs them.
    r = np.ones(len(agents)) if method == "hierarchical" else np.array([a.strength for a in agents])
    q = [init.uniform(0.0, problem.q_init, size=(n, A)) * r[i] for i, n in enumerate(sizes)]
    w = [-init.uniform(0.0, problem.w_init, size=n) for n in sizes]
    q_steps = problem.q_steps
    if start_q is not None:
        if (
            method in ("q-table", "q")
            or len(start_q) != len(agents)
            or any(t.shape != (n, A) for t, n in zip(start_q, sizes, strict=True))
        ):
            raise ProblemError(f"problem {problem.name}: start_q must hold one [states, actions] table per agent")
        q = [np.array(t, dtype=np.float64, copy=True) for t in start_q]
        q_steps = 0
    if method == "program" and problem.program is None:
        raise ProblemError(f"problem {problem.name}: method program needs the problem's fixed program (program=)")
    if method == "agent-hierarchy" and problem.hierarchy is None:
        raise ProblemError(
            f"problem {problem.name}: method agent-hierarchy needs the problem's fixed switch (hierarchy=)"
        )
    if method in ("random", "program"):
        return Learnt(method, q, w, program_rng=method == "program" and _takes_rng(problem.program))
    if method == "q":
        nets, steps = _learn_nets(problem, env, rng, init, A)
        return Learnt(method, [], [], None, steps, steps, nets)
    lay = _layout(problem, A)
    Q, W = flat(q), flat(w)  # one row each: the arbiters' kernels read q_off, w_off
    q, w = _views(Q, lay.q_off, sizes, A), _views(W, lay.w_off, sizes, 1)  # Learnt's tables: views of the rows
    g, alpha, beta = problem.gamma, problem.alpha, problem.beta
    mid = _method_id(method)
    table, wnets = None, None
    if method == "q-table":  # one table over the whole observation, on the env's reward
        table, q_steps = np.zeros((1, problem.states * A)), problem.full
    elif method == "w-learning-full":  # its W: a net per agent over the whole observation, as the house's (§7)
        wnets = _Nets(tuple(problem.components), len(agents), problem.net_hidden, init)
    phase = {"w-learning": problem.w_steps, "collective-unhappiness": problem.w_steps,
             "w-learning-full": problem.full}.get(method, 0)  # fmt: skip
    R = r[None].astype(np.float64)
    if fast:
        updates = compiled.learn(problem, mid, Q, W, lay, A, limit, q_steps, phase, R, env_seed, rng)
        return Learnt(method, q, w, None, q_steps + phase, updates)
    pl = places(lay)
    whole = places(_whole(problem, A)) if method == "q-table" else None
    xs, ys, sig = np.zeros((1, len(agents)), np.int64), np.zeros((1, len(agents)), np.int64), np.zeros((1, len(agents)))
    updates = 0
    remembered = []  # w-learning-full's steps, replayed once its phase is over
    for t in range(q_steps + phase):
        xs[0] = states_of(pl, env.x)
        k = -1
        if t < q_steps:
            action = int(rng.integers(A))
        elif method == "w-learning-full":  # uniform random winners, as the paper's §7 collects
            k = int(rng.integers(len(agents)))
            action = int(np.argmax(q[k][xs[0, k]]))
        else:  # the W methods' winner, by the arbiters' kernel
            action, k, _ = arbiters.decide(mid, Q, W, 0, lay.q_off, lay.w_off, A, xs, 0, lay.present, 0)
        fx = states_of(whole, env.x)[0] if whole is not None else 0
        s = env.step(action)
        cont = 0.0 if s.terminated else g
        if method == "q-table":  # the agents play no part
            fy = states_of(whole, s.y)[0]
            agent_tables.update(table, 0, fx * A, action, s.env_reward, fy * A, alpha, cont, A)
            updates += 1
            continue
        ys[0] = states_of(pl, s.y)
        sig[0] = env.signals(s)
        if k >= 0 and method == "w-learning-full":  # its W learns in the replays below; the agents' Q now
            remembered.append((s.x, k, xs[0].copy(), ys[0].copy(), sig[0].copy(), cont))
            k = -1
            updates += 1 if len(agents) > 1 else 0  # a loser writes its W, in the replays below
        updates += arbiters.learn_step(mid, Q, W, 0, lay.q_off, lay.w_off, A, xs, ys, 0, k, action, R, sig,
                                       alpha, beta, cont)  # fmt: skip
    if remembered:  # w-learning-full: every loser's W net backward toward what it lost, the tables as they ended
        from wlcli.problems import kernels

        X, KS, XS, YS, SIG, CONT = (np.array(v) for v in zip(*remembered, strict=True))
        D = np.zeros((len(remembered), len(agents)), np.float32)
        kernels.w_full_targets(Q, lay.q_off, A, XS, YS, SIG, CONT, R[0], D)
        if not wnets.replay_w(X, KS, D, problem.sweeps, problem.net_lr):
            raise ProblemError(f"problem {problem.name}: the W nets diverged (net_lr {problem.net_lr}); lower net_lr")
    if method == "w-learning-full":
        return Learnt(method, q, [], None, q_steps + phase, updates, wnets)
    if method == "hierarchical":  # the switch, in nets over the whole observation (§4), learnt as q's
        nets, steps = _learn_nets(problem, env, rng, init, len(problem.switch), tabs=(lay, Q, W, R, A))
        return Learnt(method, q, w, None, q_steps + steps, updates + 2 * steps, nets)
    table = None if table is None else table.reshape(problem.states, A)
    return Learnt(method, q, w, table, q_steps + phase, updates)


def _layout(problem: Problem, n_actions: int):
    """The problem's agents as a `wlcli.agents.layout.Agents` (the house's and a crowd's kind): the
    components each senses, their place values in its state, where its tables lie in one flat row
    (agent i's Q_i(x, a) at q_off[i] + x * actions + a, its W_i(x) at w_off[i] + x), all present."""
    return layout([a.senses for a in problem.agents], problem.components, n_actions=n_actions)


def _whole(problem: Problem, n_actions: int):
    """The whole observation as one agent's state (q-table's and w-learning-full's index)."""
    return layout([tuple(range(len(problem.components)))], problem.components, n_actions=n_actions)


def _method_id(method: str) -> int:
    from wlcli.selection.registry import get_method

    return get_method({"w-learning-full": "w-learning"}.get(method, method)).id if method in ARBITERS else -1


ARBITERS = ("wq", "w-learning", "w-learning-full", "negotiated", "collective-happiness", "collective-unhappiness")
"""The methods whose choice and W learning are the arbiters' kernels' (`wlcli.selection.arbiters`)."""


def _views(flat: np.ndarray, offsets: np.ndarray, sizes: np.ndarray, n_actions: int) -> list[np.ndarray]:
    """Each agent's table [states_i, actions] (W's: [states_i], n_actions 1) as a view of the flat row."""
    shape = (lambda n: (n, n_actions)) if n_actions > 1 else (lambda n: (n,))
    return [flat[0, o : o + n * n_actions].reshape(shape(n)) for o, n in zip(offsets, sizes, strict=True)]


def _learn_nets(problem: Problem, env: _Env, rng, init, outputs: int, *, tabs=None) -> tuple[_Nets, int]:
    """Nets over the whole observation from the env's own reward, as the paper's §3.2 has them learn:
    full_steps of acting in trials of trial_steps (epsilon-greedy on the nets), each trial
    remembered and replayed backward `sweeps` times, every target from the nets as they stand (Lin's
    backward replay). `q`'s nets have an output per action; hierarchical's switch (given the agents'
    tables `q` and strengths `r`) an output per agent: the obeyed agent's best action is taken, and
    every agent keeps learning its table from what happens (§4); `tabs` is the agents' (layout, Q, W,
    strengths, actions), their tables as the arbiters' kernels hold them. Returns (nets, steps)."""
    comps, g, lr, agents = tuple(problem.components), problem.gamma, problem.net_lr, problem.agents
    nets = _Nets(comps, outputs, problem.net_hidden, init)
    if tabs is not None:
        lay, Q, W, R, A = tabs
        pl = places(lay)
        xs, ys, sig = (np.zeros((1, len(agents)), dt) for dt in (np.int64, np.int64, np.float64))
    steps, done = problem.full, 0
    while done < steps:
        memory = []
        for _ in range(min(problem.trial_steps, steps - done)):
            x = env.x
            o = int(rng.integers(outputs)) if rng.random() < problem.epsilon else int(np.argmax(nets.values(x)))
            if tabs is None:
                action = o
            else:
                xs[0] = states_of(pl, x)
                k = problem.switch[o]
                action, _ = agent_tables.best(Q, 0, lay.q_off[k] + xs[0, k] * A, A)
            s = env.step(action)
            cont = 0.0 if s.terminated else g
            if tabs is not None:  # every agent learns its table, whoever was obeyed
                ys[0] = states_of(pl, s.y)
                sig[0] = env.signals(s)
                arbiters.learn_step(-1, Q, W, 0, lay.q_off, lay.w_off, A, xs, ys, 0, -1, action, R, sig,
                                    problem.alpha, problem.beta, cont)  # fmt: skip
            memory.append((x, o, s.env_reward, s.y, cont))
        done += len(memory)
        if not nets.replay(memory, problem.sweeps, lr):
            raise ProblemError(f"problem {problem.name}: the nets diverged (net_lr {lr}); lower net_lr")
    return nets, steps


def choose(problem: Problem, learnt: Learnt, x: tuple[int, ...], rng: np.random.Generator, n_actions: int):
    """(action, the obeyed agent's index or -1) of the learnt method in components x; nothing learns."""
    action, k, _rounds = _Chooser(problem, learnt, n_actions)(x, rng)
    return action, k


class _Chooser:
    """The learnt method's choice in components x, step after step: (action, obeyed agent or -1, the
    competition's rounds: negotiated's, else 0). The arbiters choose by their kernels
    (`wlcli.selection.arbiters.decide`) over the agents' tables as one row each."""

    def __init__(self, problem: Problem, learnt: Learnt, n_actions: int) -> None:
        self.problem, self.learnt, self.A, m = problem, learnt, n_actions, learnt.method
        n = len(problem.agents)
        self.whole = places(_whole(problem, n_actions)) if m == "q-table" else None
        self.lay = _layout(problem, n_actions)
        self.places = places(self.lay)
        self.xs = np.zeros((1, n), np.int64)
        if m in ARBITERS and m != "w-learning-full":
            self.mid = _method_id(m)
            self.Q = flat(learnt.q)
            self.W = flat(learnt.w) if m in ("w-learning", "collective-unhappiness") else np.zeros((1, 1))

    def __call__(self, x: tuple[int, ...], rng: np.random.Generator):
        problem, learnt, m, A = self.problem, self.learnt, self.learnt.method, self.A
        agents, q = problem.agents, learnt.q
        if m == "random":
            return int(rng.integers(A)), -1, 0
        if m == "program":
            args = (tuple(x), rng) if learnt.program_rng else (tuple(x),)
            out = _call(problem.name, "its program", problem.program, *args)
            action, k = out if isinstance(out, tuple) and len(out) == 2 else (out, -1)
            if not isinstance(action, int | np.integer) or not 0 <= action < A:
                shown = repr(out) if len(repr(out)) <= 40 else _shown(out)
                raise ProblemError(
                    f"problem {problem.name}: its program chose {shown}; allowed is an action 0-{A - 1}, or "
                    f"(action, the agent it serves: 0-{len(agents) - 1} or -1)"
                )
            if not isinstance(k, int | np.integer) or not -1 <= k < len(agents):
                raise ProblemError(
                    f"problem {problem.name}: its program named agent {_shown(k)}; allowed are 0-{len(agents) - 1}, "
                    "or -1 for none"
                )
            return int(action), int(k), 0
        if m == "q-table":
            return int(np.argmax(learnt.table[states_of(self.whole, x)[0]])), -1, 0
        if m == "q":
            return int(np.argmax(learnt.nets.values(x))), -1, 0
        xs = self.xs
        xs[0] = states_of(self.places, x)
        if m in ARBITERS and m != "w-learning-full":  # negotiated's first leader from the evaluation's stream
            leader = int(rng.integers(len(agents))) if m == "negotiated" else 0
            lay = self.lay
            action, k, rounds = arbiters.decide(self.mid, self.Q, self.W, 0, lay.q_off, lay.w_off, A, xs, 0,
                                                lay.present, leader)  # fmt: skip
            return int(action), int(k), int(rounds) if m == "negotiated" else 0
        if m == "agent-hierarchy":
            k = _call(problem.name, "its hierarchy", problem.hierarchy, tuple(x))
            if not isinstance(k, int | np.integer) or not 0 <= k < len(agents):
                raise ProblemError(
                    f"problem {problem.name}: its hierarchy chose agent {k}; allowed are 0-{len(agents) - 1}"
                )
        elif m == "hierarchical":
            k = problem.switch[int(np.argmax(learnt.nets.values(x)))]
        else:  # w-learning-full: the highest W_i over the whole observation, from its W nets
            k = int(np.argmax(learnt.nets.values(x)))
        return int(np.argmax(q[k][xs[0, k]])), int(k), 0


def learning_bytes(problem: Problem, method: str, n_actions: int) -> int:
    """About the memory one learning of `method` takes: every agent's Q and W tables (drawn for every
    method), q-table's table, w-learning-full's W over the whole observation and the steps it
    remembers, the nets and a trial's remembered steps (Python tuples: about 400 + 100 a value)."""
    sizes = [math.prod(int(problem.components[j]) for j in a.senses) for a in problem.agents]
    n, states, total = len(problem.agents), problem.states, sum(sizes) * (n_actions + 1) * 8
    if method == "q-table":
        total += states * n_actions * 8
    elif method == "w-learning-full":  # its W nets, and the steps it remembers (their targets in float32)
        inputs = sum(int(c) for c in problem.components)
        total += n * problem.net_hidden * (inputs + 2) * 4 + problem.full * (400 + 100 * n + 4 * n)
    elif method in ("q", "hierarchical"):
        outputs = n_actions if method == "q" else len(problem.switch)
        inputs = sum(int(c) for c in problem.components)
        total += outputs * problem.net_hidden * (inputs + 2) * 8 + problem.trial_steps * (400 + 100 * inputs)
    return total


def check_memory(problem: Problem, method: str, n_actions: int) -> None:
    """Raise ProblemError, before anything is allocated, where a learning would take over MAX_BYTES."""
    need = learning_bytes(problem, method, n_actions)
    if need > MAX_BYTES:
        raise ProblemError(
            f"problem {problem.name}: method {method} would take about {_size(need)} ({problem.states:,} states "
            f"of the whole observation, {n_actions} actions); allowed is up to {_size(MAX_BYTES)} (fewer values "
            "in the components, or fewer steps remembered)"
        )


def memory(problem: Problem, method: str, n_actions: int) -> int:
    """The values a method stores, counted as for the house robot (`wl methods`): the agents' Q tables,
    their W, and for a switch or a monolithic learner the state-action space it covers (the paper's
    measure for nets; q's and the switch's weights are fewer)."""
    from wlcli.selection.memory import stored_values

    return stored_values(method, states=problem.subspace_sizes(), n_actions=n_actions, full_states=problem.states,
                         switch=problem.switch)  # fmt: skip


def evaluate(
    problem: Problem, learnt: Learnt, seed: int = 2, *, episodes: int = 100, max_steps: int = 200, driver: str = "auto"
) -> dict:
    """Greedy episodes (nothing learns): the return per episode, its mean and 95% bootstrap interval,
    and each agent's share of the steps it decided. Episode e starts from its own seed, drawn from
    `seed`, so every method's episode e starts alike (what follows depends on the actions).
    `driver` as `learn`'s (the compiled loop gives the same episodes to the bit)."""
    from wlcli.results.stats import interval_estimate

    returns, wins, steps, rounds = play(problem, learnt, seed, episodes=episodes, max_steps=max_steps, driver=driver)
    x = np.array(returns)
    m, lo, hi = interval_estimate(x, "mean", np.random.default_rng(0), resamples=5000)
    return {
        "method": learnt.method,
        "episodes": episodes,
        "mean_return": m,
        "ci95": [lo, hi],
        "returns": returns,
        "win_share": {a.name: float(wins[i] / max(1, steps)) for i, a in enumerate(problem.agents)},
        "rounds_per_step": rounds / max(1, steps),
        "steps": steps,
    }


def play(
    problem: Problem,
    learnt: Learnt,
    seed: int,
    *,
    episodes: int,
    max_steps: int,
    driver: str = "auto",
    given: tuple[list[int], Any] | None = None,
):
    """`evaluate`'s episodes, by the compiled driver or the Python loop (`DRIVERS`): (the return of
    each episode, the steps each agent was obeyed, steps, negotiated's rounds). Episode e's env seed
    and the actions' generator come from `seed`, or, for the Python driver, from `given`: (the
    episodes' env seeds, the generator), as `learn`'s `Streams`."""
    problem.check()
    check_scoring(episodes, max_steps, ("episodes", "max_steps"))
    fast = _compiled(problem, learnt.method, "python" if given is not None and driver == "auto" else driver)
    if given is not None:
        if fast:
            raise ProblemError("given streams are the Python driver's; allowed with them is driver 'python'")
        episode_seeds, rng = list(given[0]), given[1]
        if len(episode_seeds) != episodes:
            raise ProblemError(f"given {len(episode_seeds)} episode seeds for {episodes} episodes; allowed is one each")
    else:
        env_seq, act_seq = np.random.SeedSequence(seed).spawn(2)
        episode_seeds = [int(v) for v in env_seq.generate_state(episodes)]
        rng = np.random.default_rng(act_seq)
    if not fast:
        return _episodes(problem, learnt, episode_seeds, rng, max_steps)
    from wlcli.problems import compiled

    A, limit = compiled.prepare(problem)
    m, none = learnt.method, np.zeros((1, 1))
    Q = flat(learnt.q) if m not in ("random", "program") else none
    W = flat(learnt.w) if m in ("w-learning", "collective-unhappiness") else none
    return compiled.evaluate(problem, learnt, episode_seeds, rng, max_steps=max_steps, n_actions=A, limit=limit,
                             lay=_layout(problem, A), method_id=_method_id(m), Q=Q, W=W)  # fmt: skip


def _episodes(problem: Problem, learnt: Learnt, episode_seeds: list[int], rng, max_steps: int):
    """`evaluate`'s Python loop over the env: (returns, wins per agent, steps, negotiated's rounds)."""
    env = _Env(problem, episode_seeds[0])
    returns, wins, steps, rounds = [], np.zeros(len(problem.agents)), 0, 0
    chooser = _Chooser(problem, learnt, env.n_actions)
    for seed in episode_seeds:
        env.reset(seed)
        total = 0.0
        for _t in range(max_steps):
            action, k, n = chooser(env.x, rng)
            rounds += n
            if k >= 0:
                wins[k] += 1
            s = env.step(action)
            total += s.env_reward
            steps += 1
            if s.terminated or s.truncated:
                break
        returns.append(total)
    return returns, wins, steps, rounds
