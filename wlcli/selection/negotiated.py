"""`negotiated` (the paper's §8, Negotiated W-learning): the 'instant' competition.

Each step: a random agent leads with W_k = 0; every other agent i sets
W_i = Q_i(x, a_i) - Q_i(x, a_k), what it would lose by obeying the leader; if the highest
W_i beats W_k, agent i leads with that W and the round repeats. The number of rounds is the
competition length, within [1, n + 1]. Nothing is stored between steps.
"""

from numba import njit

from wlcli.agents.collection import N_AGENTS, best_action, q_value
from wlcli.world import kernels as K


@njit(cache=True, inline="always")
def choose(q, c, xs, b, rng):
    """(action, winner, rounds)."""
    k = K.rand_int(rng, b, N_AGENTS)
    w_k = 0.0
    a_k, _ = best_action(q, c, k, xs[b, k])
    rounds = 0
    while True:
        rounds += 1
        top = -1e300
        top_i = -1
        for i in range(N_AGENTS):
            if i == k:
                continue
            a_i, best = best_action(q, c, i, xs[b, i])
            w_i = best - q_value(q, c, i, xs[b, i], a_k)
            if w_i > top:
                top = w_i
                top_i = i
        if top > w_k:
            k = top_i
            w_k = top
            a_k, _ = best_action(q, c, k, xs[b, k])
        else:
            return a_k, k, rounds
