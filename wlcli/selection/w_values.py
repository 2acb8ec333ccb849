"""What the W methods share: the competition over W_i(x_i), and what an agent loses when not obeyed.

W-learning (§5) lets the highest W_i(x_i) win; Min Collective Unhappiness (§10) the lowest. Both
learn from an agent's loss when another was obeyed: Q_i(x_i, a_i) - (r_i + gamma max_b Q_i(y_i, b)).
"""

from numba import njit

from wlcli.agents.collection import N_AGENTS, W_OFFSET, best_action


@njit(cache=True, inline="always")
def winner(wt, c, xs, b, lowest):
    """Agent with the highest W_i(x_i), or the lowest when `lowest` (ties: lowest index)."""
    k = 0
    best = wt[c, W_OFFSET[0] + xs[b, 0]]
    for i in range(1, N_AGENTS):
        v = wt[c, W_OFFSET[i] + xs[b, i]]
        if (v < best) if lowest else (v > best):
            best = v
            k = i
    return k


@njit(cache=True, inline="always")
def obey(q, wt, c, xs, b, lowest):
    """(action, winner) when exploiting: the winner's preferred action."""
    k = winner(wt, c, xs, b, lowest)
    a, _ = best_action(q, c, k, xs[b, k])
    return a, k


@njit(cache=True, inline="always")
def loss(q, c, i, xs, ys, b, r, signals, gamma):
    """What agent i lost by not being obeyed: Q_i(x_i, a_i) - (r_i s_i + gamma max_b Q_i(y_i, b))."""
    _, predicted = best_action(q, c, i, xs[b, i])
    _, next_best = best_action(q, c, i, ys[b, i])
    return predicted - (r[c, i] * signals[b, i] + gamma * next_best)
