"""The step behind one C call (wlcli/world/fast.py, _stepper.c) is numba's step, bit for bit."""

from __future__ import annotations

import copy
import dataclasses
import gc
import os
import shutil
import sysconfig
import weakref
from pathlib import Path

import numba
import numpy as np
import pytest

from wlcli.config import WorldConfig
from wlcli.world import engine
from wlcli.world.engine import HouseBatch

needs_c = pytest.mark.skipif(engine._stepper is None, reason="the C extension is not built here")


def test_the_extension_is_built_where_a_compiler_is():
    # `pip install -e .` builds it (pyproject's ext-modules, optional); a failed build would pass
    # silently, so where a compiler and Python's headers are, its absence is a failure
    headers = Path(sysconfig.get_paths()["include"]) / "Python.h"
    if shutil.which("cc") is None or not headers.exists():
        pytest.skip("no C compiler or no Python headers here: the install skips the extension")
    assert engine._stepper is not None, "the C extension was not built: run `make install` (pip install -e .)"


def _configs():
    base = WorldConfig()
    # between them, every field that the step reads away from its default and from the other
    # fields of its kind, so a field read from the wrong slot of step_c's table shows
    yield base
    yield dataclasses.replace(base, wall_slide=True, action_noise=0.1, p_grow=0.35, p_ignite=0.03, burn_after=40)
    yield dataclasses.replace(base, height=12, width=20, vision_radius=4, smoke_radius=6, p_enter=0.2, id_distance=2)
    yield dataclasses.replace(
        base, vision_radius=6, smoke_radius=3, bag_capacity=3, large_fire=3, p_family=0.9, p_path=0.4, p_dirt=0.6
    )


def _state(batch: HouseBatch) -> list[np.ndarray]:
    return [a.copy() for a in batch.arrays] + [batch.obs.copy(), batch.events.copy(), batch.reward.copy()]


@needs_c
@pytest.mark.parametrize("config", list(_configs()), ids=["default", "slide-noise-burn", "wide-near", "far-sight"])
@pytest.mark.parametrize("size,threads", [(1, 1), (7, 1), (9, 3), (600, 2)])
def test_the_c_step_gives_numbas_bits(config, size, threads):
    # with several threads the C call steps the other ranges on workers of its own
    fast = HouseBatch(config, batch=size, seed=11, threads=threads)
    slow = HouseBatch(config, batch=size, seed=11, threads=threads)
    actions = np.random.default_rng(3).integers(0, engine.N_ACTIONS, size=(600 if size < 100 else 60, size))
    for t in range(len(actions)):
        out = fast.step(actions[t])
        slow._step_python(actions[t])
        assert out is fast._result
        if t % 50 == 0 or t == len(actions) - 1:
            for a, b in zip(_state(fast), _state(slow)):
                np.testing.assert_array_equal(a, b)
    assert isinstance(fast._stepper, engine._stepper.Stepper)
    assert fast.step == fast._stepper.step  # after the first step, the C call itself
    assert len(fast.ranges) == threads
    assert fast._stepper.threads == min(threads, engine.cores())  # never more threads than cores


def test_the_parameter_kinds_are_the_tuples_types():
    from wlcli.world import fast

    kinds = {"int64": "i", "float64": "f", "bool": "b"}
    for config in _configs():
        types = numba.typeof(engine.make_params(config)).types
        assert "".join(kinds[str(t)] for t in types) == fast.PARAM_KINDS


@needs_c
@pytest.mark.parametrize(
    "given",
    [
        lambda a: list(a),  # a list
        lambda a: a.astype(np.int32),  # another dtype
        lambda a: np.repeat(a, 2)[::2],  # a stride of two
        lambda a: a.astype(">i8"),  # big-endian
        lambda a: a.reshape(-1, 1),  # a column
    ],
    ids=["list", "int32", "strided", "big-endian", "column"],
)
def test_actions_the_c_call_does_not_take_go_the_numba_way(given):
    fast, slow = HouseBatch(batch=5, seed=2), HouseBatch(batch=5, seed=2)
    fast.step(np.zeros(5, np.int64))
    slow.step(np.zeros(5, np.int64))
    rng = np.random.default_rng(1)
    for _ in range(40):
        a = rng.integers(0, engine.N_ACTIONS, size=5)
        try:
            fast.step(given(a))
            ok = True
        except ValueError:
            ok = False
        if ok:
            slow.step(a)
        for x, y in zip(_state(fast), _state(slow)):
            np.testing.assert_array_equal(x, y)


@needs_c
@pytest.mark.parametrize("bad", [9, -1, 2**62])
def test_a_bad_action_steps_nothing_and_says_so(bad):
    batch = HouseBatch(batch=3, seed=5)
    batch.step(np.zeros(3, np.int64))
    before = _state(batch)
    with pytest.raises(ValueError, match=f"world 1 got {bad}"):
        batch.step(np.array([0, bad, 0], np.int64))
    for a, b in zip(before, _state(batch)):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="must be 3 integers"):
        batch.step(np.zeros(4, np.int64))


def _os_threads() -> int:
    return len(os.listdir("/proc/self/task"))


@needs_c
@pytest.mark.parametrize("threads", [1, 2])
def test_a_batch_and_its_c_step_go_with_their_last_reference(threads):
    gc.collect()
    gc.disable()  # no cycle collection: the batch must go by reference counting alone
    try:
        before = _os_threads()
        batch = HouseBatch(batch=4, seed=0, threads=threads)
        batch.step(np.zeros(4, np.int64))
        assert batch._stepper and _os_threads() == before + batch._stepper.threads - 1
        ref = weakref.ref(batch)
        del batch
        assert ref() is None
        assert _os_threads() == before  # the workers were joined
    finally:
        gc.enable()


@needs_c
def test_plain_int64_actions_never_reach_the_fallback():
    batch = HouseBatch(batch=3, seed=0)
    batch.step(np.zeros(3, np.int64))
    calls = []
    batch._step_python = lambda a: calls.append(a) or batch._result  # what the fallback calls
    rng = np.random.default_rng(0)
    for _ in range(20):
        batch.step(rng.integers(0, engine.N_ACTIONS, size=3))
        batch.step(np.zeros((2, 3), np.int64)[1])  # a row of a 2-d array: plain as well
    assert calls == []
    batch.step([1, 2, 3])
    assert len(calls) == 1


def test_a_stepper_that_cannot_be_set_up_leaves_numbas_step(monkeypatch):
    from wlcli.world import fast

    def broken(batch, threads):
        raise ValueError("no such luck")

    monkeypatch.setattr(fast, "stepper", broken)
    monkeypatch.setattr(engine, "_stepper", engine._stepper or object())  # as if the extension were built
    a, b = HouseBatch(batch=2, seed=3), HouseBatch(batch=2, seed=3)
    with pytest.warns(UserWarning, match="no such luck"):
        a.step(np.ones(2, np.int64))
    b._step_python(np.ones(2, np.int64))
    assert a._stepper is False
    np.testing.assert_array_equal(a.obs, b.obs)


@needs_c
def test_a_stepped_batch_copies_and_the_copy_steps_on_its_own():
    batch = HouseBatch(batch=2, seed=8, threads=2)
    batch.step(np.zeros(2, np.int64))
    twin = copy.deepcopy(batch)
    for _ in range(30):
        batch.step(np.full(2, 5, np.int64))
        twin.step(np.full(2, 5, np.int64))
    np.testing.assert_array_equal(batch.obs, twin.obs)
    assert not np.shares_memory(batch.obs, twin.obs) and twin._stepper is not batch._stepper


def test_no_c_step_when_switched_off(monkeypatch):
    monkeypatch.setenv("WL_C_STEP", "0")
    off = HouseBatch(batch=2, seed=0, threads=2)
    off.step(np.zeros(2, np.int64))
    assert off._stepper is False and "step" not in vars(off)


@needs_c
def test_a_bad_action_on_several_threads_steps_no_range():
    batch = HouseBatch(batch=6, seed=5, threads=3)
    batch.step(np.zeros(6, np.int64))
    before = _state(batch)
    with pytest.raises(ValueError, match="world 5 got 9"):
        batch.step(np.array([0, 0, 0, 0, 0, 9], np.int64))
    batch._actions[:] = [0, 0, 0, 0, 0, 9]
    assert batch._stepper.run() == 5  # the C run checks before the workers step
    for a, b in zip(before, _state(batch)):
        np.testing.assert_array_equal(a, b)


@needs_c
def test_the_workers_step_again_after_a_fork():
    import multiprocessing as mp

    global _FORKED
    _FORKED = batch = HouseBatch(batch=8, seed=1, threads=2)
    batch.step(np.zeros(8, np.int64))  # the parent's workers start
    ctx = mp.get_context("fork")
    out = ctx.Queue()
    child = ctx.Process(target=_steps_in_child, args=(out,))
    child.start()
    try:
        got = out.get(timeout=60)  # a child waiting on the parent's threads never answers
    finally:
        child.join(timeout=10)
        if child.is_alive():
            child.kill()
    for _ in range(5):
        batch.step(np.full(8, 3, np.int64))
    np.testing.assert_array_equal(got, batch.obs)


_FORKED = None


def _steps_in_child(out):
    for _ in range(5):  # the forked copy has no worker threads: it must start its own
        _FORKED.step(np.full(8, 3, np.int64))
    out.put(_FORKED.obs.copy())


@needs_c
def test_the_c_code_reads_numpys_array_head():
    batch = HouseBatch(batch=1, seed=0)
    batch.step(np.zeros(1, np.int64))
    for a in (np.arange(10), np.zeros((3, 4), np.int64)[:, 1], np.arange(5.0)):
        assert batch._stepper.probe(a) == (a.ctypes.data, a.ndim, a.shape[0], a.strides[0], a.dtype)
    with pytest.raises(TypeError):
        batch._stepper.probe([1, 2])


@needs_c
@pytest.mark.parametrize("ranges", [[(0, 3), (4, 6)], [(0, 6), (6, 6)], [(0, 5)], [], [(0, 7)]])
def test_a_stepper_takes_only_ranges_that_cover_the_batch(ranges):
    from wlcli.world import fast

    batch = HouseBatch(batch=6, seed=0)
    table, _ = fast.table_for(batch)
    args = (fast.step_c.address, table, batch._actions, batch._result, batch._step_python)
    with pytest.raises(ValueError, match="ranges"):
        engine._stepper.Stepper(*args, ranges, 2, (), np.ndarray, np.dtype(np.int64))
