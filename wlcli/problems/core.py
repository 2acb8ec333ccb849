"""The problem interface and its Python loops (see `wlcli.problems`)."""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wlcli.errors import WlError

METHODS = ("random", "program", "q-table", "wq", "w-learning", "negotiated", "collective-happiness")
"""What `learn` and `evaluate` run: the paper's arbiters over the agents, and three references:
random actions, the problem's fixed program (where it has one), and one lookup-table Q-learner over
the whole observation on the env's own reward."""


class ProblemError(WlError):
    """A problem with a missing or inconsistent part (one line; exit 2 at the command line)."""


def _call(problem_name: str, part: str, fn, *args):
    """Call a function the user gave; an exception in it becomes one ProblemError naming the part."""
    try:
        return fn(*args)
    except ProblemError:
        raise
    except Exception as err:  # the user's code: say which part failed, in one line
        raise ProblemError(f"problem {problem_name}: {part} raised {type(err).__name__}: {err}") from None


@dataclass(frozen=True)
class Step:
    """What an agent's reward function sees of one step: the components before (x) and after (y),
    the action, the env's reward, whether the episode ended, and the env's info."""

    x: tuple[int, ...]
    action: int
    y: tuple[int, ...]
    env_reward: float
    terminated: bool
    truncated: bool
    info: dict


@dataclass(frozen=True)
class Agent:
    """One selfish agent: the components it senses (indices into the problem's components), the
    condition it is rewarded for (a function of a `Step`, read as 0/1 or a number), its strength."""

    name: str
    senses: tuple[int, ...]
    reward: Callable[[Step], Any]
    strength: float = 1.0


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
    gamma: float = 0.6
    q_steps: int = 50_000
    """The Q phase: steps of uniform random actions in which every agent learns its table."""
    w_steps: int = 20_000
    """W-learning's W phase."""
    alpha: float = 0.1
    beta: float = 0.1
    q_init: float = 0.1
    w_init: float = 0.1
    program: Callable[[tuple[int, ...]], int] | None = None
    """A fixed program (components -> action) that calibrates the problem, if it has one."""
    extra: dict = field(default_factory=dict)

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
            if not callable(a.reward):
                raise ProblemError(f"problem {self.name}: agent {a.name}'s reward must be a function of a Step")
            if not 0.0 < a.strength <= 1.0:
                raise ProblemError(f"problem {self.name}: agent {a.name}'s strength {a.strength} is outside (0, 1]")
        if not 0.0 <= self.gamma < 1.0:
            raise ProblemError(f"problem {self.name}: gamma {self.gamma} is outside [0, 1)")
        if self.program is not None and not callable(self.program):
            raise ProblemError(f"problem {self.name}: program must be a function (components -> action)")
        for name in ("alpha", "beta"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ProblemError(f"problem {self.name}: {name} {getattr(self, name)} is outside (0, 1]")
        if not isinstance(self.q_steps, int) or not isinstance(self.w_steps, int):
            raise ProblemError(f"problem {self.name}: q_steps and w_steps must be whole numbers of steps")
        if self.q_steps < 1 or self.w_steps < 0:
            raise ProblemError(
                f"problem {self.name}: q_steps {self.q_steps} / w_steps {self.w_steps} must be >= 1 / >= 0"
            )

    def subspace_sizes(self) -> np.ndarray:
        return np.array([int(np.prod([self.components[j] for j in a.senses])) for a in self.agents], dtype=np.int64)


class _Env:
    """The problem's env with its observations read as checked components."""

    def __init__(self, problem: Problem, seed: int) -> None:
        import gymnasium as gym

        env = _call(problem.name, "make_env", problem.make_env)
        space = getattr(env, "action_space", None)
        if not isinstance(space, gym.spaces.Discrete) or int(space.start) != 0:
            raise ProblemError(
                f"problem {problem.name}: its env's action space must be Discrete from 0 (it is {space!r})"
            )
        self.env, self.problem, self.n_actions = env, problem, int(space.n)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        obs, _ = _call(self.problem.name, "the env's reset", lambda: self.env.reset(seed=seed))
        self.x = self.read(obs)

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
        obs, reward, terminated, truncated, info = _call(self.problem.name, "the env's step", self.env.step, action)
        y = self.read(obs)
        step = Step(self.x, int(action), y, float(reward), bool(terminated), bool(truncated), dict(info))
        if terminated or truncated:
            self.reset()
        else:
            self.x = y
        return step


def _index(senses: tuple[int, ...], components: tuple[int, ...], x: tuple[int, ...]) -> int:
    i = 0
    for j in senses:
        i = i * components[j] + x[j]
    return i


@dataclass
class Learnt:
    """The agents' tables (and W-learning's W), for one method."""

    method: str
    q: list[np.ndarray]  # agent i: [states_i, actions]
    w: list[np.ndarray]  # agent i: [states_i]
    table: np.ndarray | None = None  # q-table's: [prod(components), actions]
    steps: int = 0


def learn(problem: Problem, method: str, seed: int = 1, start_q: list[np.ndarray] | None = None) -> Learnt:
    """The Q phase (and W-learning's W phase, or q-table's one table) from `seed`.

    With `start_q` (one table per agent, as `Learnt.q`) the Q phase is skipped and learning starts
    from copies of those tables: W-learning's W phase alone, nothing for the other arbiters (the
    strength search, `wlcli.problems.search`, scales one Q phase by each candidate's strengths)."""
    problem.check()
    if method not in METHODS:
        raise ProblemError(f"method {method!r}: allowed are {', '.join(METHODS)}")
    seq = np.random.SeedSequence(seed)
    env_seq, act_seq, init_seq = seq.spawn(3)
    env = _Env(problem, int(env_seq.generate_state(1)[0]))
    rng = np.random.default_rng(act_seq)
    init = np.random.default_rng(init_seq)
    A, comps, agents = env.n_actions, tuple(problem.components), problem.agents
    sizes = problem.subspace_sizes()
    r = np.array([a.strength for a in agents])
    q = [init.uniform(0.0, problem.q_init, size=(n, A)) * r[i] for i, n in enumerate(sizes)]
    w = [-init.uniform(0.0, problem.w_init, size=n) for n in sizes]
    q_steps = problem.q_steps
    if start_q is not None:
        if (
            method == "q-table"
            or len(start_q) != len(agents)
            or any(t.shape != (n, A) for t, n in zip(start_q, sizes, strict=True))
        ):
            raise ProblemError(f"problem {problem.name}: start_q must hold one [states, actions] table per agent")
        q = [np.array(t, dtype=np.float64, copy=True) for t in start_q]
        q_steps = 0
    if method == "program" and problem.program is None:
        raise ProblemError(f"problem {problem.name}: method program needs the problem's fixed program (program=)")
    if method in ("random", "program"):
        return Learnt(method, q, w)
    table = np.zeros((int(np.prod(comps)), A)) if method == "q-table" else None
    full = tuple(range(len(comps)))
    g, alpha, beta = problem.gamma, problem.alpha, problem.beta
    total = q_steps + (problem.w_steps if method == "w-learning" else 0)
    for t in range(total):
        xs = [_index(a.senses, comps, env.x) for a in agents]
        k = -1
        if t < q_steps:
            action = int(rng.integers(A))
        else:
            k = int(np.argmax([w[i][xs[i]] for i in range(len(agents))]))
            action = int(np.argmax(q[k][xs[k]]))
        s = env.step(action)
        ys = [_index(a.senses, comps, s.y) for a in agents]
        signals = [float(_call(problem.name, f"agent {a.name}'s reward", a.reward, s)) for a in agents]
        cont = 0.0 if s.terminated else g
        if k >= 0:  # W first: it reads Q as it stood when x was seen (as the house robot's loop does)
            for i in range(len(agents)):
                if i != k:
                    lost = q[i][xs[i]].max() - (r[i] * signals[i] + cont * q[i][ys[i]].max())
                    w[i][xs[i]] += beta * (lost - w[i][xs[i]])
        for i in range(len(agents)):
            target = r[i] * signals[i] + cont * q[i][ys[i]].max()
            q[i][xs[i], action] += alpha * (target - q[i][xs[i], action])
        if table is not None:
            fx, fy = _index(full, comps, s.x), _index(full, comps, s.y)
            table[fx, action] += alpha * (s.env_reward + cont * table[fy].max() - table[fx, action])
    return Learnt(method, q, w, table, total)


def choose(problem: Problem, learnt: Learnt, x: tuple[int, ...], rng: np.random.Generator, n_actions: int):
    """(action, the obeyed agent's index or -1) of the learnt method in components x; nothing learns."""
    comps, agents, q, m = tuple(problem.components), problem.agents, learnt.q, learnt.method
    if m == "random":
        return int(rng.integers(n_actions)), -1
    if m == "program":
        action = _call(problem.name, "its program", problem.program, tuple(x))
        if not isinstance(action, int | np.integer) or not 0 <= action < n_actions:
            raise ProblemError(f"problem {problem.name}: its program chose {action}; allowed are 0-{n_actions - 1}")
        return int(action), -1
    if m == "q-table":
        return int(np.argmax(learnt.table[_index(tuple(range(len(comps))), comps, x)])), -1
    xs = [_index(a.senses, comps, x) for a in agents]
    rows = [q[i][xs[i]] for i in range(len(agents))]
    if m == "collective-happiness":
        return int(np.argmax(np.sum(rows, axis=0))), -1
    if m == "wq":
        k = int(np.argmax([row.max() for row in rows]))
    elif m == "w-learning":
        k = int(np.argmax([learnt.w[i][xs[i]] for i in range(len(agents))]))
    else:  # negotiated: the instant competition of §8, from a random leader
        k, w_k = int(rng.integers(len(agents))), 0.0
        while True:
            a_k = int(np.argmax(rows[k]))
            bids = [rows[i].max() - rows[i][a_k] if i != k else -np.inf for i in range(len(agents))]
            top = int(np.argmax(bids))
            if bids[top] > w_k:
                k, w_k = top, bids[top]
            else:
                break
    return int(np.argmax(rows[k])), k


def evaluate(problem: Problem, learnt: Learnt, seed: int = 2, episodes: int = 100, max_steps: int = 200) -> dict:
    """Greedy episodes (nothing learns): the return per episode, its mean and 95% bootstrap interval,
    and each agent's share of the steps it decided. Episode e starts from its own seed, drawn from
    `seed`, so every method's episode e starts alike (what follows depends on the actions)."""
    from wlcli.results.stats import interval_estimate

    problem.check()
    seq = np.random.SeedSequence(seed)
    env_seq, act_seq = seq.spawn(2)
    episode_seeds = [int(v) for v in env_seq.generate_state(episodes)]
    env = _Env(problem, episode_seeds[0])
    rng = np.random.default_rng(act_seq)
    returns, wins, steps = [], np.zeros(len(problem.agents)), 0
    for e in range(episodes):
        env.reset(episode_seeds[e])
        total = 0.0
        for _t in range(max_steps):
            action, k = choose(problem, learnt, env.x, rng, env.n_actions)
            if k >= 0:
                wins[k] += 1
            s = env.step(action)
            total += s.env_reward
            steps += 1
            if s.terminated or s.truncated:
                break
        returns.append(total)
    x = np.array(returns)
    m, lo, hi = interval_estimate(x, "mean", np.random.default_rng(0), resamples=5000)
    return {
        "method": learnt.method,
        "episodes": episodes,
        "mean_return": m,
        "ci95": [lo, hi],
        "returns": returns,
        "win_share": {a.name: float(wins[i] / max(1, steps)) for i, a in enumerate(problem.agents)},
    }
