"""The cost of one B = 1 step call from Python (docs/engine.md, fourth and sixth rounds).

    .venv/bin/python studies/speed/step_call_probe.py

Times, best of 5 x 20,000 calls on one world of the default preset: `HouseBatch.step` as it is
(the C call of `wlcli/world/fast.py` where the extension is built); its numba way
(`_step_python`, the step before the sixth round); copying the actions into the batch's buffer; a
compiled function with the step's 13 arguments that does nothing; the compiled entry of
`step_range` with them, as `_step_python` calls it; and a numba `structref` holding those
arguments, passed to a compiled wrapper of `step_range` (a design measured in the fourth round and
not built).
"""

from __future__ import annotations

import timeit

import numba
import numpy as np
from numba import njit, types
from numba.experimental import structref

from wlcli.recipe import load_world
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch

FIELDS = ["actions", "w", "prm", "off_dr", "off_dc", "off_index", "dir_code", "obs", "events", "gr", "reward"]


@structref.register
class StepArgsType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class StepArgs(structref.StructRefProxy):
    pass


structref.define_proxy(StepArgs, StepArgsType, FIELDS)


@njit(nogil=True)
def step_args(a, hi):
    return K.step_range(
        0, hi, a.actions, a.w, a.prm, a.off_dr, a.off_dc, a.off_index, a.dir_code, a.obs, a.events, a.gr, a.reward
    )


@njit(nogil=True, _nrt=False)
def nothing(lo, hi, actions, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr, reward):
    return -1


def best_us(fn) -> float:
    return min(timeit.repeat(fn, number=20_000, repeat=5)) / 20_000 * 1e6


def main() -> None:
    batch = HouseBatch(load_world("default").config, batch=1, seed=3, threads=1)
    actions = np.array([3])
    batch.step(actions)  # from here on the C call, where the extension is built
    batch._step_python(actions)  # compiles numba's entry
    entry, args = batch._step_entry, (0, 1, *batch._step_args)
    boxed = StepArgs(*batch._step_args)
    step_args(boxed, 1)
    boxed_entry = step_args.overloads[(numba.typeof(boxed), types.int64)].entry_point
    nothing(*args)
    empty = nothing.overloads[tuple(numba.typeof(x) for x in args)].entry_point
    copy = batch._actions
    way = "the C call" if batch._stepper else "numba's entry: no C extension here"
    print(f"HouseBatch.step              {best_us(lambda: batch.step(actions)):.2f} us a call ({way})")
    print(f"HouseBatch._step_python      {best_us(lambda: batch._step_python(actions)):.2f} us a call (numba's entry)")
    print(f"copying the actions          {best_us(lambda: copy.__setitem__(slice(None), actions)):.2f} us")
    print(f"an entry that does nothing   {best_us(lambda: empty(*args)):.2f} us (the 13 arguments' unboxing)")
    print(f"compiled entry, 13 arguments {best_us(lambda: entry(*args)):.2f} us")
    print(f"compiled entry, one structref {best_us(lambda: boxed_entry(boxed, 1)):.2f} us")


if __name__ == "__main__":
    main()
