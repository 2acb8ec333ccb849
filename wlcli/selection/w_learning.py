"""`w-learning` (the paper's §5, W on subspaces): the highest W_i(x_i) wins.

While learning, every agent but the winner k moves W_i(x_i) toward
Q_i(x_i, a_i) - (r_i + gamma max_b Q_i(y_i, b)): what it loses by not being obeyed.
The leader's W is left alone (updating it would drive it to 0 and competition would never
resolve, §5). Exploiting makes no updates.
"""

from numba import njit

from wlcli.agents.collection import N_AGENTS, W_OFFSET, best_action


@njit(cache=True, inline="always")
def winner(wt, c, xs, b):
    """Agent with the highest W_i(x_i) (ties: lowest index)."""
    k = 0
    top = wt[c, W_OFFSET[0] + xs[b, 0]]
    for i in range(1, N_AGENTS):
        v = wt[c, W_OFFSET[i] + xs[b, i]]
        if v > top:
            top = v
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
    """W-learning step after the winner k was obeyed: all i != k update W_i(x_i). Returns updates made."""
    n = 0
    for i in range(N_AGENTS):
        if i == k:
            continue
        _, predicted = best_action(q, c, i, xs[b, i])
        _, next_best = best_action(q, c, i, ys[b, i])
        actual = r[c, i] * signals[b, i] + gamma * next_best
        j = W_OFFSET[i] + xs[b, i]
        wt[c, j] += beta * ((predicted - actual) - wt[c, j])
        n += 1
    return n
