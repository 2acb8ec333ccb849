"""Can one compiled loop serve the house robot and a problem's step kernels, and still be read from numba's
cache in a new process? (issue 36, docs/layers.md "Still written twice")

A loop body written once (`generic`, inlined) reaches the world through a small function chosen by the
world's type (`numba.extending.overload`). Two entries call it: the house's, with its world as arrays, and
a problem's, typed with its step kernel as a first-class function (as `wlcli/problems/compiled.py` takes
kernels), which builds the world's namedtuple inside. Each entry is compiled in one process and must be
read from the cache in the next. (A namedtuple holding a dispatcher, passed from Python, is typed by the
dispatcher's identity instead: compiled afresh in every process; that case is run too.)

Run: .venv/bin/python studies/speed/generic_loop.py (a few seconds). Writes nothing in the repository.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

MODULE = textwrap.dedent('''
    from collections import namedtuple
    from numba import njit, types
    from numba.extending import overload

    _I1 = types.int64[::1]
    STEP = types.FunctionType(types.float64(_I1, types.int64))
    World = namedtuple("World", "step state")

    @njit(cache=True)
    def problem_step(state, a):
        state[0] += a
        return float(state[0])

    def w_step(world, a):
        pass

    @overload(w_step)
    def _w_step(world, a):
        if isinstance(world, types.NamedTuple) and world.instance_class is World:
            return lambda world, a: world.step(world.state, a)  # a problem: its kernel
        def house(world, a):  # the house: a world of arrays, stepped here
            world[0] += a
            return float(world[0])
        return house

    @njit(cache=True, inline="always")
    def generic(world, n):
        total = 0.0
        for t in range(n):
            total += w_step(world, t % 3)
        return total

    @njit(types.float64(STEP, _I1, types.int64), cache=True)
    def problem_entry(step, state, n):
        return generic(World(step, state), n)

    @njit(cache=True)
    def house_entry(state, n):
        return generic(state, n)

    @njit(cache=True)
    def tuple_from_python(world, n):
        return generic(world, n)
''')

RUN = textwrap.dedent('''
    import numpy as np
    from loopmod import World, house_entry, problem_entry, problem_step, tuple_from_python
    a = problem_entry(problem_step, np.zeros(1, np.int64), 10)
    b = house_entry(np.zeros(1, np.int64), 10)
    c = tuple_from_python(World(problem_step, np.zeros(1, np.int64)), 10)
    assert a == b == c == 48.0
    for name, f in (("problem entry", problem_entry), ("house entry", house_entry),
                    ("namedtuple from Python", tuple_from_python)):
        print(f"  {name}: cache hits {sum(f.stats.cache_hits.values())}, misses {sum(f.stats.cache_misses.values())}")
''')


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        Path(folder, "loopmod.py").write_text(MODULE)
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(folder, "cache")), "PYTHONPATH": folder}
        for k in (1, 2):
            print(f"process {k}:")
            subprocess.run([sys.executable, "-c", RUN], env=env, cwd=folder, check=True)


if __name__ == "__main__":
    main()
