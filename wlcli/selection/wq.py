"""`wq` (the paper's §6, W=Q, maximise the best happiness): W_i(x) = Q_i(x, a_i), highest wins.

No W table is kept; each step every agent sets its W from its Q (one update each, when
learning and when exploiting alike).
"""

from numba import njit

from wlcli.agents.collection import N_AGENTS, best_action


@njit(cache=True, inline="always")
def choose(q, c, xs, b):
    """(action, winner): the agent whose best Q value is highest obeys (ties: lowest index)."""
    k = 0
    a_k, top = best_action(q, c, 0, xs[b, 0])
    for i in range(1, N_AGENTS):
        a, v = best_action(q, c, i, xs[b, i])
        if v > top:
            top = v
            k = i
            a_k = a
    return a_k, k
