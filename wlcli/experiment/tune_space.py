"""The spaces `wl tune` searches (docs/tune.md): per family, the `LearnConfig` fields a method's
learning reads, each a log- or linear-scale float range or a choice, and their translation into
Optuna's distributions. `wlcli.experiment.tune` runs the study over them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from wlcli.errors import WlError


@dataclass(frozen=True)
class Float:
    """A real setting in [low, high], searched on a log scale when `log`."""

    low: float
    high: float
    log: bool = False

    def describe(self) -> str:
        return f"{self.low:g} to {self.high:g}" + (" (log)" if self.log else "")


@dataclass(frozen=True)
class Choice:
    """A setting that takes one of a few values."""

    values: tuple

    def describe(self) -> str:
        return ", ".join(str(v) for v in self.values)


Param = Float | Choice

TABULAR_Q: dict[str, Param] = {
    "alpha": Float(0.01, 0.5, log=True),
    "q_steps": Choice((100_000, 200_000, 400_000)),
    "house_steps": Choice((250, 1000, 4000)),
    "q_init": Float(0.0, 1.0),
}
"""The agents' Q tables (every tabular method; hierarchical and w-learning-full learn them too)."""
TABULAR_W: dict[str, Param] = {
    "beta": Float(0.01, 0.5, log=True),
    "w_steps": Choice((25_000, 50_000, 100_000)),
    "w_init": Float(0.0, 1.0),
}
"""W-learning's own phase (the methods that learn W tables)."""
NETS: dict[str, Param] = {
    "activation": Choice(("tanh", "relu")),
    "net_lr": Float(1e-4, 0.05, log=True),
    "net_init": Float(0.03, 1.0, log=True),
    "hidden": Choice((5, 10, 20)),
}
"""Every full-space method's nets."""
EXPLORE: dict[str, Param] = {"epsilon": Float(0.05, 0.9)}
"""Exploration while a net acts in its trials (q and hierarchical)."""
REPLAY: dict[str, Param] = {"sweeps": Choice((1, 2, 5, 10, 30)), "memory_trials": Choice((1, 3))}
"""The amount of replay of q and hierarchical: backward sweeps over each trial's memory, and the trials
it holds. The paper tuned it ("adjusting the amount of replay", §3.2); issue 21's curves showed the
switch forgetting between trials at 30 sweeps (docs/neural.md)."""
WFULL: dict[str, Param] = {"wfull_sweeps": Choice((5, 10, 20))}
"""w-learning-full's replays of its remembered steps."""
TABLE: dict[str, Param] = {
    "table_alpha": Float(0.01, 0.5, log=True),
    "house_steps": Choice((250, 1000, 4000)),
    "q_init": Float(0.0, 1.0),
}
"""q-table's full-space table."""


def space_for(method) -> dict[str, Param]:
    """The declared space of a method: the LearnConfig fields its learning reads, with their ranges.

    The amount of experience the paper fixes (the nets' 100 trials x 1400 steps, w-learning-full's
    30,000 steps, gamma 0.6) is not searched; the amount of replay, which the paper says it
    adjusted, and the tabular phases' lengths, ours, are (docs/tune.md).
    """
    name = method.name
    if name == "q-table":
        return dict(TABLE)
    if name == "q":
        return {**NETS, **EXPLORE, **REPLAY}
    if name == "hierarchical":
        return {**TABULAR_Q, **NETS, **EXPLORE, **REPLAY}
    if name == "w-learning-full":
        return {**TABULAR_Q, **NETS, **WFULL}
    if not method.uses_q:
        raise WlError(f"--method {name}: a fixed program learns nothing, so there is nothing to tune")
    return {**TABULAR_Q, **TABULAR_W} if method.uses_w else dict(TABULAR_Q)


def restrict(space: dict[str, Param], names: list[str] | None, method: str) -> dict[str, Param]:
    """The space cut down to `names` (from --settings or the recipe); an unknown name is a WlError."""
    if not names:
        return space
    unknown = [n for n in names if n not in space]
    if unknown:
        raise WlError(f"setting {unknown[0]!r} is not tuned for {method}: allowed are {', '.join(space)}")
    return {n: space[n] for n in names}


def with_start(space: dict[str, Param], start: dict[str, Any]) -> dict[str, Param]:
    """Widen each range (or choice list) so that the starting settings lie inside it."""
    out: dict[str, Param] = {}
    for name, p in space.items():
        v = start[name]
        if isinstance(p, Choice):
            out[name] = p if v in p.values else Choice(tuple(sorted((*p.values, v), key=str)))
        else:
            low, high = min(p.low, v), max(p.high, v)
            if p.log and low <= 0:
                low = p.low
            out[name] = Float(low, high, p.log)
    return out


def distributions(space: dict[str, Param]) -> dict:
    import optuna

    out = {}
    for name, p in space.items():
        if isinstance(p, Choice):
            out[name] = optuna.distributions.CategoricalDistribution(list(p.values))
        else:
            out[name] = optuna.distributions.FloatDistribution(p.low, p.high, log=p.log)
    return out
