"""The compiled driver (issue 36): a problem's tabular methods learnt and scored in one compiled loop
over its step kernels (`Problem.kernels`, a `StepKernels`), calling the arbiters' kernels the house
robot's loops and the Python driver call (`wlcli.selection.arbiters`), to the bit what the Python
driver (`wlcli.problems.core`) gives: the same learnt tables, returns, wins and rounds.

The problem's njit functions come in as first-class function arguments, typed by the signatures
below (`RESET`, `STEP`, ...): the loops are compiled once, for every problem, and cached on disk
like any other kernel, each call reaching the problem's functions by address. (A dispatcher passed
as a plain argument would be typed by its identity: numba then compiles the loops afresh in every
process and never reads its cache. Generating the loops per problem would let numba inline the
problem's rules, but the steps these loops make around them cost more than the indirect calls.)

The random streams are the Python driver's: the actions (and negotiated's first leaders) from the
PCG64 state of its `np.random.default_rng(act_seq)`, the world from Gymnasium's `np_random`, which
`reset(seed=s)` makes as `default_rng(s)` does (`ant_kernels.seed_into`), and a reset without a
seed (after a termination or the env's TimeLimit) leaves drawing on."""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, types

from wlcli.agents import layout, tables
from wlcli.problems.ant_kernels import RNG_SIZE, integers, rng_from, rng_into, seed_into
from wlcli.selection import arbiters
from wlcli.selection.registry import AGENT_HIERARCHY, HAND_CODED, NEGOTIATED, RANDOM

_I1, _U1, _F1 = types.int64[::1], types.uint64[::1], types.float64[::1]
_F2 = types.float64[:, ::1]
RESET = types.FunctionType(types.none(_I1, _U1))
"""reset(state, rng): a fresh episode's world in `state` (int64), drawing from `rng` (a PCG64 state)."""
STEP = types.FunctionType(types.Tuple((types.float64, types.boolean))(_I1, _U1, types.int64, _F1))
"""step(state, rng, action, events) -> (the env's reward, terminated): the step's events into `events`."""
OBSERVE = types.FunctionType(types.none(_I1, _I1))
"""observe(state, x): the components' values into x (what the problem's `observe` gives)."""
SIGNALS = types.FunctionType(types.none(_F1, _I1, _I1, _F1))
"""signals(events, x, y, out): each agent's reward condition in the step from x to y into out."""
PROGRAM = types.FunctionType(types.int64(_I1, _U1))
"""program(x, rng) -> action: the fixed program, drawing (if it draws) from the evaluation's stream."""
HIERARCHY = types.FunctionType(types.int64(_I1))
"""hierarchy(x) -> the index of the agent to obey: the fixed switch."""
SIGNATURES = {"reset": RESET, "step": STEP, "observe": OBSERVE, "signals": SIGNALS, "program": PROGRAM,
              "hierarchy": HIERARCHY}  # fmt: skip

COVERED = (
    "random",
    "program",
    "agent-hierarchy",
    "wq",
    "w-learning",
    "negotiated",
    "collective-happiness",
    "collective-unhappiness",
)
"""The methods these loops learn and score (the full-space ones stay on the Python driver)."""

OK, BAD_X, BAD_REWARD, BAD_SIGNAL, BAD_ACTION, BAD_AGENT = range(6)
"""What a loop reports in info[STATUS]: all went well, or which of the problem's values was out of
bounds (at step info[AT], component or agent info[WHICH], the value in bad[0]); it stops there."""
UPDATES = STEPS = 0
ROUNDS, STATUS, AT, WHICH = 1, 2, 3, 4
INFO = 5


_AGENTS = numba.typeof(layout.layout([(0,)], [1], n_actions=1))
"""The numba type of a problem's `wlcli.agents.layout.Agents` (how `core._layout` builds it)."""


@njit(cache=True, inline="always")
def _states(agents, X, xs):
    """Each agent's subspace state from the components X[0] into xs[0] (`layout.state`)."""
    for i in range(agents.q_off.shape[0]):
        xs[0, i] = layout.state(agents, i, X, 0)


@njit(cache=True, inline="always")
def _bad_x(x, comps):
    """The first component out of its range, or -1 (a table would be read out of bounds)."""
    for j in range(comps.shape[0]):
        if x[j] < 0 or x[j] >= comps[j]:
            return j
    return -1


@njit(cache=True, inline="always")
def _stop(info, bad, status, t, which, value):
    info[STATUS], info[AT], info[WHICH] = status, t, which
    bad[0] = value


_LEARN = types.none(RESET, STEP, OBSERVE, SIGNALS, types.int64, types.int64, types.int64, _F2, _F2, _AGENTS,
                    types.int64, _F2, types.float64, types.float64, types.float64, types.int64,
                    _I1, _U1, _U1, types.int64, _I1, _F1)  # fmt: skip


@njit(_LEARN, cache=True)
def learn_loop(
    reset,
    step,
    observe,
    signals,
    method,
    q_steps,
    w_steps,
    Q,
    W,
    agents,
    n_actions,
    R,
    alpha,
    beta,
    gamma,
    limit,
    state,
    env_rng,
    act_rng,
    n_events,
    info,
    bad,
):
    """`core.learn`'s loop: q_steps of uniform random actions, then w_steps of the arbiter `method`'s
    choice (W-learning's, Minimize Collective Unhappiness's W phase), every step teaching the
    agents by `arbiters.learn_step` (gamma 0 where the episode terminated); a reset where it
    terminated or ran `limit` steps (0: no limit). info[UPDATES]: the per-agent updates made."""
    q_off, w_off, comps, present = agents.q_off, agents.w_off, agents.sizes, agents.present
    n = q_off.shape[0]
    X, Y = np.zeros((1, comps.shape[0]), np.int64), np.zeros((1, comps.shape[0]), np.int64)
    x, y = X[0], Y[0]  # the rows the problem's kernels write (views)
    xs, ys, sig = np.zeros((1, n), np.int64), np.zeros((1, n), np.int64), np.zeros((1, n))
    events = np.zeros(max(1, n_events))
    reset(state, env_rng)
    observe(state, x)
    j = _bad_x(x, comps)
    if j >= 0:
        _stop(info, bad, BAD_X, 0, j, x[j])
        return
    since, updates = 0, 0
    for t in range(q_steps + w_steps):
        _states(agents, X, xs)
        k = -1
        if t < q_steps:
            action = integers(act_rng, n_actions)
        else:
            action, k, _ = arbiters.decide(method, Q, W, 0, q_off, w_off, n_actions, xs, 0, present, 0)
        reward, terminated = step(state, env_rng, action, events)
        if not np.isfinite(reward):
            _stop(info, bad, BAD_REWARD, t + 1, -1, reward)
            return
        observe(state, y)
        j = _bad_x(y, comps)
        if j >= 0:
            _stop(info, bad, BAD_X, t + 1, j, y[j])
            return
        _states(agents, Y, ys)
        signals(events, x, y, sig[0])
        for i in range(n):
            if not np.isfinite(sig[0, i]):
                _stop(info, bad, BAD_SIGNAL, t + 1, i, sig[0, i])
                return
        cont = 0.0 if terminated else gamma
        updates += arbiters.learn_step(method, Q, W, 0, q_off, w_off, n_actions, xs, ys, 0, k, action, R, sig,
                                       alpha, beta, cont)  # fmt: skip
        since += 1
        if terminated or (limit > 0 and since >= limit):
            reset(state, env_rng)
            observe(state, x)
            j = _bad_x(x, comps)
            if j >= 0:
                _stop(info, bad, BAD_X, t + 1, j, x[j])
                return
            since = 0
        else:
            x[:] = y
    info[UPDATES] = updates


_EVALUATE = types.none(RESET, STEP, OBSERVE, PROGRAM, HIERARCHY, types.int64, _F2, _F2, _AGENTS, types.int64,
                       _I1, types.int64, types.int64, _I1, _U1, _U1, types.int64, _F1, _F1, _I1, _F1)  # fmt: skip


@njit(_EVALUATE, cache=True)
def evaluate_loop(reset, step, observe, program, hierarchy, method, Q, W, agents, n_actions, seeds, max_steps,
                  limit, state, env_rng, act_rng, n_events, returns, wins, info, bad):  # fmt: skip
    """`core.evaluate`'s loop: episode e from the world's seed seeds[e], at most max_steps greedy
    steps (fewer where it terminates or reaches `limit`, 0: none) of `method` (RANDOM, HAND_CODED:
    the problem's program, AGENT_HIERARCHY: its switch over the agents, or an arbiter's id), nothing
    learning. returns[e], wins[i] (the steps agent i was obeyed), info[STEPS], info[ROUNDS]
    (negotiated's competitions' lengths)."""
    q_off, comps, present = agents.q_off, agents.sizes, agents.present
    n = q_off.shape[0]
    X = np.zeros((1, comps.shape[0]), np.int64)
    x = X[0]
    xs = np.zeros((1, n), np.int64)
    events = np.zeros(max(1, n_events))
    steps, rounds = 0, 0
    for e in range(seeds.shape[0]):
        seed_into(env_rng, seeds[e])
        reset(state, env_rng)
        observe(state, x)
        j = _bad_x(x, comps)
        if j >= 0:
            _stop(info, bad, BAD_X, steps, j, x[j])
            return
        total = 0.0
        for t in range(max_steps):
            k = -1
            if method == RANDOM:
                action = integers(act_rng, n_actions)
            elif method == HAND_CODED:
                action = program(x, act_rng)
                if action < 0 or action >= n_actions:
                    _stop(info, bad, BAD_ACTION, steps, -1, action)
                    return
            elif method == AGENT_HIERARCHY:
                k = hierarchy(x)
                if k < 0 or k >= n:
                    _stop(info, bad, BAD_AGENT, steps, -1, k)
                    return
                _states(agents, X, xs)
                action, _ = tables.best(Q, 0, q_off[k] + xs[0, k] * n_actions, n_actions)
            else:
                _states(agents, X, xs)
                leader = integers(act_rng, n) if method == NEGOTIATED else 0
                action, k, made = arbiters.decide(method, Q, W, 0, q_off, agents.w_off, n_actions, xs, 0, present,
                                                  leader)  # fmt: skip
                if method == NEGOTIATED:
                    rounds += made
            if k >= 0:
                wins[k] += 1
            reward, terminated = step(state, env_rng, action, events)
            steps += 1
            if not np.isfinite(reward):
                _stop(info, bad, BAD_REWARD, steps, -1, reward)
                return
            total += reward
            observe(state, x)
            j = _bad_x(x, comps)
            if j >= 0:
                _stop(info, bad, BAD_X, steps, j, x[j])
                return
            if terminated or (limit > 0 and t + 1 >= limit):
                break
        returns[e] = total
    info[STEPS], info[ROUNDS] = steps, rounds


@njit(PROGRAM.signature, cache=True)
def _no_program(x, rng):  # pragma: no cover - never called: the loops read it only for HAND_CODED
    return 0


@njit(HIERARCHY.signature, cache=True)
def _no_hierarchy(x):  # pragma: no cover - never called: the loops read it only for AGENT_HIERARCHY
    return 0


# --- the Python side: what core.learn and core.evaluate call ----------------------------------------
def covers(problem, method: str) -> bool:
    """Whether these loops run `method` on `problem`: it has kernels, the method is one of COVERED,
    and its kernels give the fixed program or switch the method needs."""
    k = problem.kernels
    return (
        k is not None
        and method in COVERED
        and (method != "program" or k.program is not None)
        and (method != "agent-hierarchy" or k.hierarchy is not None)
    )


def _time_limit(env) -> int | None:
    """The episode length at which a TimeLimit among the env's wrappers truncates, or None."""
    import gymnasium as gym

    while isinstance(env, gym.Wrapper):
        if isinstance(env, gym.wrappers.TimeLimit):
            return int(env._max_episode_steps)
        env = env.env
    return None


def _first_line(err: Exception) -> str:
    """numba's many-line error in one line: its first line that says what went wrong."""
    lines = [ln.strip() for ln in str(err).splitlines() if ln.strip()]
    said = [ln for ln in lines if not ln.startswith("Failed in") and not ln.startswith("During:")]
    return (said or lines or [type(err).__name__])[0]


def prepare(problem) -> tuple[int, int]:
    """(the env's actions, the episode limit or 0 for none) for the compiled loops: the problem's env
    built once (`core.open_env`, its checks) and closed, its TimeLimit checked against the kernels'
    episode_limit, and each kernel compiled for its signature (a kernel that does not compile, or
    returns something else, is a ProblemError naming it, before any work)."""
    from wlcli.problems.boundary import ProblemError, _call, open_env

    k = problem.kernels
    env, n_actions = open_env(problem)
    limit = _time_limit(env)
    close = getattr(env, "close", None)
    if callable(close):
        _call(problem.name, "the env's close", close)
    if limit is not None and limit != (k.episode_limit or 0):
        raise ProblemError(
            f"problem {problem.name}: kernels.episode_limit is {k.episode_limit}, but its env's TimeLimit ends "
            f"an episode at {limit} steps; allowed is the env's ({limit}), so that both drivers end episodes alike"
        )
    for name, sig in SIGNATURES.items():
        fn = getattr(k, name)
        if fn is None:
            continue
        try:
            fn.compile(sig.signature)
        except Exception as err:  # the user's code: one line naming the kernel
            raise ProblemError(
                f"problem {problem.name}: kernels.{name} does not compile as {_SHAPES[name]}: {_first_line(err)}"
            ) from None
    return n_actions, int(k.episode_limit or 0)


_SHAPES = {
    "reset": "reset(state int64[:], rng uint64[:]) -> None",
    "step": "step(state int64[:], rng uint64[:], action int64, events float64[:]) -> (float64, bool)",
    "observe": "observe(state int64[:], x int64[:]) -> None",
    "signals": "signals(events float64[:], x int64[:], y int64[:], out float64[:]) -> None",
    "program": "program(x int64[:], rng uint64[:]) -> int64",
    "hierarchy": "hierarchy(x int64[:]) -> int64",
}


def _raise(problem, n_actions: int, info: np.ndarray, bad: np.ndarray) -> None:
    """A ProblemError for what a loop stopped at (info[STATUS] not OK), naming the kernel and value."""
    from wlcli.problems.boundary import ProblemError

    status, at, which, v = int(info[STATUS]), int(info[AT]), int(info[WHICH]), float(bad[0])
    if status == OK:
        return
    name, n = problem.name, len(problem.agents)
    why = {
        BAD_X: lambda: (
            f"observe gave {v:g} for component {which} after step {at}; allowed are 0-{problem.components[which] - 1}"
        ),
        BAD_REWARD: lambda: f"step {at} gave the reward {v!r}; allowed is a finite real number",
        BAD_SIGNAL: lambda: (
            f"signals gave agent {problem.agents[which].name} {v!r} at step {at}; allowed is a finite real number"
        ),
        BAD_ACTION: lambda: f"program chose {v:g}; allowed are 0-{n_actions - 1}",
        BAD_AGENT: lambda: f"hierarchy chose agent {v:g}; allowed are 0-{n - 1}",
    }[status]()
    raise ProblemError(f"problem {name}: its kernels' {why}")


def learn(problem, method_id: int, Q, W, lay, n_actions: int, limit: int, q_steps: int, w_steps: int, R,
          env_seed: int, rng: np.random.Generator) -> int:  # fmt: skip
    """`core.learn`'s loop in `learn_loop`, on its tables Q and W (one row each, learnt in place) laid
    out as `lay` (the agents' `wlcli.agents.layout.Agents`):
    the world seeded as Gymnasium's reset(seed=env_seed), the actions drawn from `rng` (left as the
    Python loop leaves it). Returns the per-agent updates made."""
    k = problem.kernels
    env_rng, act_rng = np.zeros(RNG_SIZE, np.uint64), rng_from(rng)
    seed_into(env_rng, env_seed)
    info, bad = np.zeros(INFO, np.int64), np.zeros(1)
    learn_loop(k.reset, k.step, k.observe, k.signals, method_id, q_steps, w_steps, Q, W, lay, n_actions,
               np.ascontiguousarray(R, np.float64),
               float(problem.alpha), float(problem.beta), float(problem.gamma), limit,
               np.zeros(k.state_size, np.int64), env_rng, act_rng, k.events, info, bad)  # fmt: skip
    _raise(problem, n_actions, info, bad)
    rng_into(act_rng, rng)
    return int(info[UPDATES])


def evaluate(problem, learnt, seeds: list[int], rng: np.random.Generator, *, max_steps: int, n_actions: int,
             limit: int, lay, method_id: int, Q: np.ndarray, W: np.ndarray) -> tuple:  # fmt: skip
    """`core.evaluate`'s episodes in `evaluate_loop`: episode e from the world's seed seeds[e], the
    actions (and negotiated's first leaders) drawn from `rng`; `lay` the agents' layout, Q and W
    their tables as one row each, `method_id` the arbiter's id. (returns, wins per agent, steps,
    negotiated's rounds)."""
    k, m = problem.kernels, learnt.method
    method = {"random": RANDOM, "program": HAND_CODED, "agent-hierarchy": AGENT_HIERARCHY}.get(m)
    method = method_id if method is None else method
    returns, wins = np.zeros(len(seeds)), np.zeros(len(problem.agents))
    info, bad, act_rng = np.zeros(INFO, np.int64), np.zeros(1), rng_from(rng)
    evaluate_loop(k.reset, k.step, k.observe, k.program or _no_program, k.hierarchy or _no_hierarchy, method, Q, W,
                  lay, n_actions, np.array(seeds, np.int64), max_steps, limit, np.zeros(k.state_size, np.int64),
                  np.zeros(RNG_SIZE, np.uint64), act_rng, k.events, returns, wins, info, bad)  # fmt: skip
    _raise(problem, n_actions, info, bad)
    rng_into(act_rng, rng)
    return returns.tolist(), wins, int(info[STEPS]), int(info[ROUNDS])
