"""`collective-unhappiness` (the paper's §10): the lowest W_i(x_i) wins.

W_i(x_i) learns the suffering that obeying agent i causes the others: after the winner k
was obeyed, every other agent i contributes d_i = Q_i(x_i, a_i) - (r_i + gamma max_b Q_i(y_i, b)),
and W_k(x_k) moves toward their sum. Those n - 1 contributions and k's own Q update are the
n updates per step the paper counts. W starts at zero or random negative.
"""

from numba import njit

from wlcli.agents.collection import N_AGENTS, W_OFFSET, best_action


@njit(cache=True, inline="always")
def winner(wt, c, xs, b):
    """Agent with the lowest W_i(x_i) (ties: lowest index)."""
    k = 0
    low = wt[c, W_OFFSET[0] + xs[b, 0]]
    for i in range(1, N_AGENTS):
        v = wt[c, W_OFFSET[i] + xs[b, i]]
        if v < low:
            low = v
            k = i
    return k


@njit(cache=True, inline="always")
def choose(q, wt, c, xs, b):
    """(action, winner) when exploiting."""
    k = winner(wt, c, xs, b)
    a, _ = best_action(q, c, k, xs[b, k])
    return a, k


@njit(cache=True, inline="always")
def update(q, wt, c, xs, ys, b, k, r, signals, beta, gamma):
    """W_k(x_k) moves toward the others' summed loss. Returns the contributions made (n - 1)."""
    total = 0.0
    n = 0
    for i in range(N_AGENTS):
        if i == k:
            continue
        _, predicted = best_action(q, c, i, xs[b, i])
        _, next_best = best_action(q, c, i, ys[b, i])
        total += predicted - (r[c, i] * signals[b, i] + gamma * next_best)
        n += 1
    j = W_OFFSET[k] + xs[b, k]
    wt[c, j] += beta * (total - wt[c, j])
    return n
