"""HouseBatch.step: what it takes as actions, what it refuses, and that a copy steps on its own."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from wlcli.world import engine
from wlcli.world.engine import HouseBatch


def _state(batch: HouseBatch) -> list[np.ndarray]:
    return [a.copy() for a in batch.arrays] + [batch.obs.copy(), batch.events.copy(), batch.reward.copy()]


@pytest.mark.parametrize(
    "given",
    [
        lambda a: a.tolist(),  # a list
        lambda a: a.astype(np.int32),
        lambda a: np.repeat(a, 2)[::2],  # a stride of two
        lambda a: a.astype(">i8"),  # big-endian
    ],
    ids=["list", "int32", "strided", "big-endian"],
)
def test_any_integer_actions_step_as_int64_does(given):
    one, other = HouseBatch(batch=5, seed=2), HouseBatch(batch=5, seed=2)
    rng = np.random.default_rng(1)
    for _ in range(40):
        a = rng.integers(0, engine.N_ACTIONS, size=5)
        one.step(given(a))
        other.step(a)
    for x, y in zip(_state(one), _state(other)):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("threads", [1, 3])
@pytest.mark.parametrize("bad", [9, -1, 2**62])
def test_a_bad_action_steps_no_world_and_says_which(bad, threads):
    batch = HouseBatch(batch=6, seed=5, threads=threads)
    batch.step(np.zeros(6, np.int64))
    before = _state(batch)
    with pytest.raises(ValueError, match=f"world 5 got {bad}"):
        batch.step(np.array([0, 0, 0, 0, 0, bad], np.int64))
    for a, b in zip(before, _state(batch)):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="must be 6 integers"):
        batch.step(np.zeros(4, np.int64))
    with pytest.raises(ValueError, match="must be 6 integers"):
        batch.step(np.zeros((6, 1), np.int64))


def test_a_stepped_batch_copies_and_the_copy_steps_on_its_own():
    batch = HouseBatch(batch=2, seed=8, threads=2)
    batch.step(np.zeros(2, np.int64))
    twin = copy.deepcopy(batch)
    for _ in range(30):
        batch.step(np.full(2, 5, np.int64))
        twin.step(np.full(2, 5, np.int64))
    np.testing.assert_array_equal(batch.obs, twin.obs)
    assert not np.shares_memory(batch.obs, twin.obs)
