"""`hand-coded`: the paper's strict hierarchy (§3.2), exactly as SPEC §8 writes it.

Fire first; humans only when there is no fire; then the plug when the bag is full; dirt only
when there is neither fire nor human. Every step goes straight toward (or, from family,
straight away from) its target's direction code; "a uniform move" is one of the 8 moves at
random. It reads the state x alone, never sidesteps and has no rule for walls: this is the
program that calibrates the world (SPEC §8). `hand_coded_plus` is the one with our extra rules.

The 'winner' it names is the goal it served, as an agent index of `wlcli.agents.collection`
(A_f 7, A_u 4, A_s 5, A_m 6, A_p 1, A_d 0), or -1 when it moves at random with nothing to do.
"""

from numba import njit

from wlcli.world import kernels as K

A_D, A_P, A_U, A_S, A_M, A_F = 0, 1, 4, 5, 6, 7


UNIFORM = -1
"""`rule`'s action where the program makes a uniform move (its caller draws it, from its own stream)."""


@njit(cache=True, inline="always")
def rule(obs, b):
    """(action or UNIFORM, goal agent) for world b's state obs[b]: the program itself, drawing nothing.
    The compiled loops (`choose`) and the house robot as a problem (`experiment/house_problem`) both
    call it, each drawing its uniform moves from its own stream."""
    f = obs[b, K.S_F]
    if f != K.NONE_VISIBLE:
        return (K.STAY if f == K.HERE else f), A_F
    h = obs[b, K.S_H]
    if h != K.NONE_VISIBLE:
        c = obs[b, K.S_C]
        if c == 1:  # family: straight away from it
            return (UNIFORM if h == K.HERE else (h + 4) % 8), A_M
        return (K.STAY if h == K.HERE else h), (A_S if c == 2 else A_U)
    if obs[b, K.S_I] == 1:
        p = obs[b, K.S_P]
        return (p if p < 8 else UNIFORM), A_P
    d = obs[b, K.S_D]
    if d < 8:
        return d, A_D
    return UNIFORM, -1


@njit(cache=True, inline="always")
def choose(obs, b, rng):
    """(action, goal agent) for world b's state obs[b]; rng[b] draws the uniform moves."""
    action, goal = rule(obs, b)
    if action == UNIFORM:
        action = K.rand_int(rng, b, 8)
    return action, goal
