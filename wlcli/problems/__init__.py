"""A problem of your own: agents over subspaces of any Gymnasium env with discrete observations,
arbitrated by the paper's methods (issue 25; docs/own_problem.md).

    problem = Problem(
        name="taxi",
        make_env=lambda: gymnasium.make("Taxi-v4"),
        components=(5, 5, 5, 4),                      # what each observation is made of
        observe=lambda obs, env: tuple(env.unwrapped.decode(obs)),
        agents=(
            Agent("fetch", senses=(0, 1, 2), reward=lambda s: s.y[2] == 4 and s.x[2] != 4),
            Agent("deliver", senses=(0, 1, 2, 3), reward=lambda s: s.env_reward == 20),
        ),
    )
    learnt = learn(problem, "negotiated", seed=1)
    result = evaluate(problem, learnt, seed=2)          # mean return per episode, with its interval

A problem is: an env; how its observation splits into discrete components (`components`, the
number of values of each, and `observe`); its agents, each sensing some of the components (its
subspace) and rewarded by a function of the step's outcome (a `Step`), with a strength r in (0, 1];
and a discount. Every method of the house robot's table runs on it (`METHODS`, named as `wl
methods` names them): every agent learns Q_i(x_i, a) in a lookup table from its own reward while the
actions are uniform random (the Q phase); W=Q, negotiated W-learning and Max Collective Happiness
arbitrate from those tables as they stand; W-learning (on subspaces or the whole observation) and Min
Collective Unhappiness learn their W in a phase of their own; Hierarchical Q-learning learns a switch
among the agents in nets; Q-learning learns one table, or nets, over the whole observation. These
loops are plain Python over the env's own `step` (the nets' backward replay compiled,
`wlcli.problems.kernels`), the fallback for a world with no compiled step; a problem that gives its
rules as numba functions (`StepKernels`, `Problem.kernels`) has its tabular methods learnt and
scored in a compiled driver instead (`wlcli.problems.compiled`), to the bit the same; the house
robot's own methods run compiled (`wlcli.families`). Ant World (`wlcli.problems.ant`) and the house robot
(`wlcli.experiment.house_problem`) are problems behind this interface; `--problem` on the commands picks one
(`wlcli.problems.registry`).

A problem with a missing or inconsistent part raises `ProblemError` (one line naming the part;
exit 2 at the command line).
"""

from __future__ import annotations

from wlcli.problems.core import (
    METHODS,
    Agent,
    Learnt,
    Problem,
    ProblemError,
    Step,
    StepKernels,
    evaluate,
    learn,
)

__all__ = ["METHODS", "Agent", "Learnt", "Problem", "ProblemError", "Step", "StepKernels", "evaluate", "learn"]
