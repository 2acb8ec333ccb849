"""`collective-happiness` (the paper's §9): argmax_a sum_i Q_i(x_i, a).

May execute a compromise that no agent proposed. The 'winner' named is the agent whose own
best action was executed, if any (lowest index), else -1.
"""

from numba import njit

from wlcli.agents.collection import N_ACTIONS, N_AGENTS, best_action, q_value


@njit(cache=True, inline="always")
def choose(q, c, xs, b):
    """(action, winner or -1)."""
    best_a = 0
    best_sum = -1e300
    for a in range(N_ACTIONS):
        total = 0.0
        for i in range(N_AGENTS):
            total += q_value(q, c, i, xs[b, i], a)
        if total > best_sum:
            best_sum = total
            best_a = a
    for i in range(N_AGENTS):
        a_i, _ = best_action(q, c, i, xs[b, i])
        if a_i == best_a:
            return best_a, i
    return best_a, -1
