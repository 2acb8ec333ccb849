"""The agents' lookup tables, for any layout: the one Q update and the values every method reads.

A collection's Q tables lie in one row q[c] of a flat array: agent i's table Q_i(x, a) at
q_off[i] + x * n_actions + a. Every problem gives its own offsets (the house robot's are
`wlcli.agents.collection.Q_OFFSET`); these kernels take them as arguments, so the house robot's
compiled loops, a problem's Python loop, the crowd and the ecosystem run the same arithmetic.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def best(q, c, base, n_actions):
    """(argmax_a, max_a) of q[c, base : base + n_actions]: an agent's preferred action in one state
    and its value (ties: the lowest action)."""
    a_best = 0
    value = q[c, base]
    for a in range(1, n_actions):
        if q[c, base + a] > value:
            value = q[c, base + a]
            a_best = a
    return a_best, value


@njit(cache=True, inline="always")
def update(q, c, base, a, reward, next_base, alpha, gamma, n_actions):
    """One-step Q-learning of the row at `base` (x) toward reward + gamma max_b Q(y, b) (y's row at
    `next_base`). A problem whose episode ended passes gamma 0."""
    _, next_best = best(q, c, next_base, n_actions)
    k = base + a
    q[c, k] += alpha * (reward + gamma * next_best - q[c, k])


@njit(cache=True, inline="always")
def bid(q, c, base, a, n_actions):
    """What an agent in the state at `base` loses if action a is taken instead of its own preferred
    one: max_b Q(x, b) - Q(x, a) (Negotiated W-learning's W, the paper's §8)."""
    _, top = best(q, c, base, n_actions)
    return top - q[c, base + a]


@njit(cache=True, inline="always")
def loss(q, c, base, reward, next_base, gamma, n_actions):
    """What an agent lost when another was obeyed (W-learning's target, the paper's §5):
    max_b Q(x, b) - (reward + gamma max_b Q(y, b))."""
    _, predicted = best(q, c, base, n_actions)
    _, next_best = best(q, c, next_base, n_actions)
    return predicted - (reward + gamma * next_best)
