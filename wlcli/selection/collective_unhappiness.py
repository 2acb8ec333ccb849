"""`collective-unhappiness` (the paper's §10): the lowest W_i(x_i) wins.

W_i(x_i) learns the suffering that obeying agent i causes the others: after the winner k
was obeyed, every other agent i contributes d_i = Q_i(x_i, a_i) - (r_i + gamma max_b Q_i(y_i, b)),
and W_k(x_k) moves toward their sum. Those n - 1 contributions and k's own Q update are the
n updates per step the paper counts. W starts at zero or random negative.
"""

from numba import njit

from wlcli.agents.collection import N_AGENTS, W_OFFSET
from wlcli.selection.w_values import loss, obey
from wlcli.selection.w_values import winner as _winner


@njit(cache=True, inline="always")
def winner(wt, c, xs, b):
    """Agent with the lowest W_i(x_i) (ties: lowest index)."""
    return _winner(wt, c, xs, b, True)


@njit(cache=True, inline="always")
def choose(q, wt, c, xs, b):
    """(action, winner) when exploiting."""
    return obey(q, wt, c, xs, b, True)


@njit(cache=True, inline="always")
def update(q, wt, c, xs, ys, b, k, r, signals, beta, gamma):
    """W_k(x_k) moves toward the others' summed loss. Returns the contributions made (n - 1)."""
    total = 0.0
    n = 0
    for i in range(N_AGENTS):
        if i == k:
            continue
        total += loss(q, c, i, xs, ys, b, r, signals, gamma)
        n += 1
    j = W_OFFSET[k] + xs[b, k]
    wt[c, j] += beta * (total - wt[c, j])
    return n
