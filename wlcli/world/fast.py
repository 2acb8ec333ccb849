"""The world's step behind a C entry point: `HouseBatch.step` without numba's per-call unboxing.

A call of the compiled `step_range` from Python unboxes its 13 arguments, 40 Python objects with
the arrays inside the `WorldArrays` and `Params` tuples, which costs about 0.6 µs before the step
starts; at B = 1 the step itself is 0.2-0.3 µs. Here the same kernel is compiled once more as a C
function (`numba.cfunc`) that takes one table of the batch's buffers' addresses and shapes, and a
small C extension (`_stepper.c`, built at install when a C compiler is there) calls it: it checks
the caller's actions array in C, copies it into the batch's own buffer and steps. The step is the
same compiled `step_range`, so the worlds come out bit for bit as through numba's entry
(tests/test_fast_step.py). Without the extension, or for an actions argument it does not take
(not an int64 array of shape [B] laid out plainly), `HouseBatch.step` goes the old way.
"""

from __future__ import annotations

import numpy as np
from numba import carray, cfunc, types
from numba.core import cgutils
from numba.extending import intrinsic

from wlcli.world import kernels as K
from wlcli.world.layout import Params, WorldArrays

SLOT = 4
"""Entries per buffer in the table: its address, then up to three dimensions (unused ones are 1)."""

BUFFERS = (
    "actions",
    *WorldArrays._fields,
    "off_dr",
    "off_dc",
    "off_index",
    "dir_code",
    "obs",
    "events",
    "points",
    "reward",
    "params_int",
    "params_float",
)
"""The table's buffers, in its order: the step's arrays, then `Params` split by kind."""

PARAM_KINDS = "iiiiiiiiiffffffiiiiifbiii"
"""The kind of each field of `Params`, in its order (i: int64, f: float64, b: bool), as
`engine.make_params` makes them; `step_c` builds the tuple back field by field in this order."""


@intrinsic
def _pointer(typingctx, address):
    """The int64 `address` as a void pointer (for `numba.carray`)."""
    sig = types.voidptr(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return sig, codegen


def table_for(batch) -> tuple[np.ndarray, tuple]:
    """The table of a HouseBatch's buffers for `step_c`, and the arrays it points into (keep them)."""
    w = batch.arrays
    prm = batch.params
    ints = np.array([v if k == "i" else int(v) if k == "b" else 0 for k, v in zip(PARAM_KINDS, prm)], np.int64)
    floats = np.array([v if k == "f" else 0.0 for k, v in zip(PARAM_KINDS, prm)], np.float64)
    arrays = (
        batch._actions,
        *w,
        batch.off_dr,
        batch.off_dc,
        batch.off_index,
        batch.dir_code,
        batch.obs,
        batch.events,
        batch.points,
        batch.reward,
        ints,
        floats,
    )
    table = np.ones(SLOT * len(arrays), np.int64)
    for k, a in enumerate(arrays):
        if not a.flags.c_contiguous or a.ndim > SLOT - 1:
            raise ValueError(f"buffer {BUFFERS[k]}: the C entry takes C-contiguous arrays of at most 3 dimensions")
        table[SLOT * k] = a.ctypes.data
        table[SLOT * k + 1 : SLOT * k + 1 + a.ndim] = a.shape
    return table, arrays


@cfunc(types.int64(types.voidptr, types.int64, types.int64), cache=True)
def step_c(table, lo, hi):
    """`kernels.step_range(lo, hi, ...)` on the buffers of `table` (`table_for`)."""
    t = carray(table, (SLOT * len(BUFFERS),), np.int64)
    actions = carray(_pointer(t[0]), (t[1],), np.int64)
    w = WorldArrays(
        carray(_pointer(t[4]), (t[5], t[6]), np.uint8),  # cells
        carray(_pointer(t[8]), (t[9], t[10]), np.int32),  # ws
        carray(_pointer(t[12]), (t[13], t[14], t[15]), np.int32),  # hum
        carray(_pointer(t[16]), (t[17], t[18]), np.int32),  # fire_list
        carray(_pointer(t[20]), (t[21], t[22]), np.int32),  # doors
        carray(_pointer(t[24]), (t[25], t[26], t[27]), np.int16),  # door_dist
        carray(_pointer(t[28]), (t[29], t[30], t[31]), np.uint64),  # vis
        carray(_pointer(t[32]), (t[33], t[34]), np.int8),  # wall_code
        carray(_pointer(t[36]), (t[37], t[38]), np.int8),  # plug_code
        carray(_pointer(t[40]), (t[41], t[42]), np.int32),  # ign_list
        carray(_pointer(t[44]), (t[45], t[46]), np.int32),  # ign_index
        carray(_pointer(t[48]), (t[49],), np.uint64),  # rng
        carray(_pointer(t[52]), (t[53], t[54], t[55]), np.int64),  # scratch
        carray(_pointer(t[56]), (t[57], t[58]), np.uint64),  # sight_walls
        carray(_pointer(t[60]), (t[61], t[62]), np.uint64),  # sight_paths
    )
    off_dr = carray(_pointer(t[64]), (t[65],), np.int64)
    off_dc = carray(_pointer(t[68]), (t[69],), np.int64)
    off_index = carray(_pointer(t[72]), (t[73], t[74]), np.int64)
    dir_code = carray(_pointer(t[76]), (t[77], t[78]), np.int64)
    obs = carray(_pointer(t[80]), (t[81], t[82]), np.int64)
    events = carray(_pointer(t[84]), (t[85], t[86]), np.int8)
    points = carray(_pointer(t[88]), (t[89],), np.float64)
    reward = carray(_pointer(t[92]), (t[93],), np.float64)
    pi = carray(_pointer(t[96]), (t[97],), np.int64)
    pf = carray(_pointer(t[100]), (t[101],), np.float64)
    prm = Params(
        pi[0], pi[1], pi[2], pi[3], pi[4], pi[5], pi[6], pi[7], pi[8],
        pf[9], pf[10], pf[11], pf[12], pf[13], pf[14],
        pi[15], pi[16], pi[17], pi[18], pi[19],
        pf[20], pi[21] != 0, pi[22], pi[23], pi[24],
    )  # fmt: skip
    return K.step_range(lo, hi, actions, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, points, reward)


def stepper(batch, threads: int):
    """A `_stepper.Stepper` for `batch` (a HouseBatch): its `ranges` stepped by at most `threads`
    threads side by side, anything it does not take handed to the batch's `_step_python`. The
    stepper holds the buffers its table points into, and the batch only weakly (no cycle: the
    batch, its stepper and its worker threads go the moment the last reference to the batch does).
    None when what the C code reads of a numpy array is not what numpy says (another numpy's
    layout), so the batch keeps numba's entry."""
    import weakref

    import wlcli.world._stepper as _stepper

    table, arrays = table_for(batch)
    if len(table) != SLOT * len(BUFFERS):  # what step_c reads
        raise ValueError(f"the step's table has {len(table)} entries; step_c reads {SLOT * len(BUFFERS)}")
    owner = weakref.ref(batch)

    def fallback(actions):
        held = owner()
        if held is None:
            raise ReferenceError("the HouseBatch of this step is gone")
        return held._step_python(actions)

    int64 = np.dtype(np.int64)
    s = _stepper.Stepper(
        step_c.address, table, batch._actions, batch._result, fallback, batch.ranges, threads, arrays, np.ndarray, int64
    )
    return s if _reads_numpy(s) else None


def _reads_numpy(s) -> bool:
    """Does the C code read a numpy array's address, shape, stride and dtype as numpy gives them?"""
    probe = np.arange(6, dtype=np.int64)[::2]
    return s.probe(probe) == (probe.ctypes.data, 1, 3, 16, probe.dtype)
