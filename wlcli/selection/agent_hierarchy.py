"""`agent-hierarchy`: the learnt agents of Hierarchical Q-learning (§4) obeyed in the plain
hierarchy's order (SPEC §8), a fixed switch instead of a learnt one: a probe of issue 21, and a
row beyond the paper.

Fire sensed: A_f; else a human visible: A_m if it is identified family, else A_s; else the bag
full: A_p; else A_d. Hierarchical Q-learning's switch chooses among these five agents, so this
row says what its agents can do under the switch the paper's plain program implies; the gap to
`hand-coded` is then the agents' (their tables, from the Q phase), the gap to `hierarchical` the
learnt switch's.
"""

from numba import njit

from wlcli.agents.collection import best_action
from wlcli.world import kernels as K

A_D, A_P, A_S, A_M, A_F = 0, 1, 5, 6, 7


@njit(cache=True, inline="always")
def winner(obs, b):
    """The agent the plain hierarchy's order obeys in world b's state."""
    if obs[b, K.S_F] != K.NONE_VISIBLE:
        return A_F
    if obs[b, K.S_H] != K.NONE_VISIBLE:
        return A_M if obs[b, K.S_C] == 1 else A_S
    if obs[b, K.S_I] == 1:
        return A_P
    return A_D


@njit(cache=True, inline="always")
def choose(q, c, xs, obs, b):
    """(action, agent): the ordered agent's greedy action."""
    k = winner(obs, b)
    a, _ = best_action(q, c, k, xs[b, k])
    return a, k
