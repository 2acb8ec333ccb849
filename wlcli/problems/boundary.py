"""A user's code met at its boundary: the one error type of a problem, each call into the user's
functions turned into one line naming the part, and the env checked as a Gymnasium env (the Python
loop, `wlcli.problems.core`, and the compiled driver, `wlcli.problems.compiled`, both call these)."""

from __future__ import annotations

import numpy as np

from wlcli.errors import WlError

STEP_API = "Gymnasium's API is step(action) -> (observation, reward, terminated, truncated, info)"
RESET_API = "Gymnasium's API is reset(seed=...) -> (observation, info)"


class ProblemError(WlError):
    """A problem with a missing or inconsistent part (one line; exit 2 at the command line)."""


def _call(problem_name: str, part: str, fn, *args, hint: str = ""):
    """Call a function the user gave; an exception in it becomes one ProblemError naming the part
    (and `hint`, what the part must be, where the exception may come from breaking it)."""
    try:
        return fn(*args)
    except ProblemError:
        raise
    except Exception as err:  # the user's code: say which part failed, in one line
        why = f"{type(err).__name__}: {err}".replace("\n", " ")
        raise ProblemError(f"problem {problem_name}: {part} raised {why}{'; ' + hint if hint else ''}") from None


def _shown(value) -> str:
    """A value the user's code gave, in a few words (for a one-line message)."""
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    if isinstance(value, tuple | list):
        return f"a {len(value)}-{type(value).__name__}"
    if isinstance(value, type):
        return f"the class {value.__name__}"
    text = repr(value)
    return text if len(text) <= 40 else f"a {type(value).__name__}"


def open_env(problem):
    """(env, number of actions): the env `make_env` builds, checked as a Gymnasium env with a Discrete
    action space from 0. The one check of a problem's env, for every command (`wl problem`, `wl bench
    --problem`, `wl methods --problem`, the learning and scoring loops)."""
    import gymnasium as gym

    env = _call(problem.name, "make_env", problem.make_env)
    if isinstance(env, type) or not all(callable(getattr(env, m, None)) for m in ("reset", "step")):
        hint = " (make_env must build one: lambda: MyEnv(), not lambda: MyEnv)" if isinstance(env, type) else ""
        raise ProblemError(
            f"problem {problem.name}: make_env returned {_shown(env)}, not a Gymnasium env (one with reset, step "
            f"and a Discrete action_space){hint}"
        )
    space = getattr(env, "action_space", None)
    if not isinstance(space, gym.spaces.Discrete) or int(space.start) != 0:
        raise ProblemError(f"problem {problem.name}: its env's action space must be Discrete from 0 (it is {space!r})")
    _check_objectives(problem, objectives(env))
    return env, int(space.n)


def objectives(env) -> int:
    """The objectives of an env's vector reward, MO-Gymnasium's convention: its `reward_space` (on the env
    or, under Gymnasium's wrappers, the env they wrap) a Box of shape (d,) gives d; 0 for a scalar reward."""
    import gymnasium as gym

    space = getattr(env, "reward_space", None)
    if space is None:
        space = getattr(getattr(env, "unwrapped", None), "reward_space", None)
    if isinstance(space, gym.spaces.Box) and len(space.shape) == 1 and space.shape[0] >= 1:
        return int(space.shape[0])
    return 0


def _check_objectives(problem, d: int) -> None:
    """Raise ProblemError where an agent names an objective the env's reward does not have, or the
    problem's weights do not give one weight per objective."""
    for a in problem.agents:
        j = a.reward
        if callable(j):
            continue
        if d == 0:
            raise ProblemError(
                f"problem {problem.name}: agent {a.name}'s reward is objective {j}, but its env's reward is one "
                "number (no reward_space); an int reward names an objective of a vector reward (MO-Gymnasium's "
                "convention), else give a function of a Step"
            )
        if j >= d:
            raise ProblemError(
                f"problem {problem.name}: agent {a.name}'s reward is objective {j}; its env's reward_space has "
                f"{d} objectives, allowed are 0-{d - 1}"
            )
    weights = getattr(problem, "weights", None)
    if weights is not None and len(weights) != d:
        has = f"{d} objectives" if d else "one number (no reward_space)"
        raise ProblemError(
            f"problem {problem.name}: weights gives {len(weights)} weights; its env's reward is {has}"
            + (f", allowed are {d} weights" if d else ", allowed is weights=None")
        )
