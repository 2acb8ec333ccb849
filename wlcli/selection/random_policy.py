"""`random`: uniform actions, the floor every table needs. No tables, no winner."""

from numba import njit

from wlcli.world import kernels as K


@njit(cache=True, inline="always")
def choose(rng, b):
    """A uniform action; winner -1 (nobody is obeyed)."""
    return K.rand_int(rng, b, K.N_ACTIONS), -1
