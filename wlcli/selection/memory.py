"""The values a method stores, the paper's memory measure (its table of §13), for any collection of
agents: written once (issue 36) for the house robot's families and every problem.

    stored_values("w-learning", states=[20, 10, 10, 10, 30, 30, 30, 20], n_actions=9,
                  full_states=1_200_000, switch=(0, 1, 5, 6, 7))      # 1,600: Q 1,440 + W 160

Agent i senses states[i] subspace states. The subspace methods keep every agent's Q table
(states_i x actions) and, where they learn one, its W table (states_i); a method over the whole
observation (full_states of them) counts the state-action space it covers, as the paper counts its
nets: the monolithic learner's Q(x, a), hierarchical's switch Q(x, i) over its agents (beside their
tables), w-learning-full's W_i(x) for every agent (beside their Q tables). The fixed programs store
nothing.
"""

from __future__ import annotations

from collections.abc import Sequence

FIXED = ("random", "hand-coded", "hand-coded-plus", "program")
"""The fixed programs: the house robot's three, and a problem's own (`program`)."""
SUBSPACE_Q = ("agent-hierarchy", "wq", "negotiated", "collective-happiness")
"""Every agent's Q table, nothing else."""
SUBSPACE_QW = ("w-learning", "collective-unhappiness")
"""Every agent's Q table and its W table."""


def stored_values(
    method: str, *, states: Sequence[int], n_actions: int, full_states: int, switch: Sequence[int]
) -> int:
    """The values `method` stores for agents with `states` subspace states each, `n_actions` actions,
    `full_states` states of the whole observation, and hierarchical's switch over the agents `switch`."""
    q = sum(int(s) for s in states) * n_actions
    w = sum(int(s) for s in states)
    if method in FIXED:
        return 0
    if method in SUBSPACE_Q:
        return q
    if method in SUBSPACE_QW:
        return q + w
    if method in ("q", "q-table"):
        return full_states * n_actions
    if method == "hierarchical":
        return sum(int(states[i]) for i in switch) * n_actions + full_states * len(switch)
    if method == "w-learning-full":
        return q + full_states * len(states)
    raise ValueError(f"method {method!r}: no memory count; allowed are the registry's and a problem's methods")
