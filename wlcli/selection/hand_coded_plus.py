"""`hand-coded-plus`: the paper's strict hierarchy (§3.2) with two rules of ours, a row beyond the paper.

It never calibrates anything (SPEC §8); `hand_coded` is the plain program that does.

Fire first (head for the smoke); then humans, only when there is no fire (approach an
unidentified one to identify it, follow a stranger, step away from family); then, only when
there is neither, dirt, with the plug when the bag is full. With nothing to do it wanders
(a uniform move) [ours].

Being purely reactive, a program that always steps straight at its target sticks for good
against a wall corner (the state does not change, so neither does the move). So every
approach steps straight with probability 0.8 and 45° either side otherwise; smoke seen
through a wall, half and half, and when the nearest wall lies within 45° of the smoke it
steps 90° aside to go round it (a lone fire then lasts ~40 steps instead of ~200) [ours].
The 'winner' it names is the goal it served, as an agent index of `wlcli.agents.collection`
(A_f, A_u, A_s, A_m, A_p, A_d), or -1 when wandering.
"""

from numba import njit

from wlcli.world import kernels as K


@njit(cache=True, inline="always")
def _toward(direction, rng, b, straight):
    """A move toward `direction` (0-7): straight with probability `straight`, else 45° off."""
    u = K.rand_float(rng, b)
    if u < straight:
        return direction
    if u < straight + (1.0 - straight) / 2.0:
        return (direction + 1) % 8
    return (direction + 7) % 8


@njit(cache=True, inline="always")
def choose(obs, b, rng):
    """(action, goal agent) for world b's state obs[b]."""
    f = obs[b, K.S_F]
    if f != K.NONE_VISIBLE:
        if f == K.HERE:
            return 8, 7
        if obs[b, K.S_WF] == 1:
            w = obs[b, K.S_W]
            if w < 8 and ((w - f) % 8 <= 1 or (f - w) % 8 <= 1):  # the wall is in the way: go round it
                return (f + (2 if K.rand_int(rng, b, 2) == 0 else 6)) % 8, 7
            return _toward(f, rng, b, 0.5), 7
        return _toward(f, rng, b, 0.8), 7
    h = obs[b, K.S_H]
    if h != K.NONE_VISIBLE:
        c = obs[b, K.S_C]
        if h == K.HERE:
            return K.rand_int(rng, b, 8), (6 if c == 1 else 5)  # on its cell: step off
        if c == 0:
            return _toward(h, rng, b, 0.8), 4  # approach to identify
        if c == 2:
            return _toward(h, rng, b, 0.8), 5  # follow the stranger
        return _toward((h + 4) % 8, rng, b, 0.8), 6  # keep out of family's way
    if obs[b, K.S_I] == 1:
        p = obs[b, K.S_P]
        if p < 8:
            return _toward(p, rng, b, 0.8), 1
        return K.rand_int(rng, b, 8), 1  # plug out of sight: search
    d = obs[b, K.S_D]
    if d < 8:
        return _toward(d, rng, b, 0.8), 0
    return K.rand_int(rng, b, 8), -1
