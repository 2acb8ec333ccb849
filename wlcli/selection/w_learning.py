"""`w-learning` (the paper's §5, W on subspaces): the highest W_i(x_i) wins.

While learning, every agent but the winner k moves W_i(x_i) toward
Q_i(x_i, a_i) - (r_i + gamma max_b Q_i(y_i, b)): what it loses by not being obeyed.
The leader's W is left alone (updating it would drive it to 0 and competition would never
resolve, §5). Exploiting makes no updates.
"""

from numba import njit

from wlcli.agents.collection import N_AGENTS, W_OFFSET
from wlcli.selection.w_values import loss, obey
from wlcli.selection.w_values import winner as _winner


@njit(cache=True, inline="always")
def winner(wt, c, xs, b):
    """Agent with the highest W_i(x_i) (ties: lowest index)."""
    return _winner(wt, c, xs, b, False)


@njit(cache=True, inline="always")
def choose(q, wt, c, xs, b):
    """(action, winner) when exploiting."""
    return obey(q, wt, c, xs, b, False)


@njit(cache=True, inline="always")
def update(q, wt, c, xs, ys, b, k, r, signals, beta, gamma):
    """W-learning step after the winner k was obeyed: all i != k update W_i(x_i). Returns updates made."""
    n = 0
    for i in range(N_AGENTS):
        if i == k:
            continue
        j = W_OFFSET[i] + xs[b, i]
        wt[c, j] += beta * (loss(q, c, i, xs, ys, b, r, signals, gamma) - wt[c, j])
        n += 1
    return n
