"""The nets' own tanh (wlcli.agents.tanh32): its stated accuracy, oddness, edges and vector loop."""

from __future__ import annotations

import numpy as np
from numba import njit

from wlcli.agents.tanh32 import tanh32, tanh32_array

F32 = np.float32
MAX_ULP = 6
"""The module's stated accuracy against tanh rounded to float32 (measured over every float32 in [0, 9.25])."""


def _apply(x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    tanh32_array(x, out)
    return out


def _ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance in units in the last place between float32 arrays of one sign."""
    return np.abs(a.view(np.int32).astype(np.int64) - b.view(np.int32).astype(np.int64))


def test_within_its_stated_units_in_the_last_place_on_a_sweep_of_every_range():
    top = np.array([9.25], F32).view(np.int32)[0]
    bits = np.concatenate([np.arange(0, top, 97, dtype=np.int32), np.arange(top - 100_000, top, dtype=np.int32)])
    x = bits.view(F32)
    want = np.tanh(x.astype(np.float64)).astype(F32)
    d = _ulps(_apply(x), want)
    assert d.max() <= MAX_ULP and d.mean() < 0.5


def test_odd_bounded_and_exact_at_the_edges():
    x = np.random.default_rng(0).normal(scale=4.0, size=200_000).astype(F32)
    assert np.array_equal(_apply(-x), -_apply(x))
    y = _apply(x)
    assert (np.abs(y) <= 1).all() and (np.sign(y) == np.sign(x)).all()
    edges = np.array([0.0, -0.0, 9.0, -9.0, 50.0, np.inf, -np.inf, 1e-30, np.nan], F32)
    out = _apply(edges)
    assert out[0] == 0 and not np.signbit(out[0]) and np.signbit(out[1])
    assert list(out[2:7]) == [1, -1, 1, 1, -1] and out[7] == edges[7] and np.isnan(out[8])


@njit(error_model="numpy")
def _scalar_loop(x, out):
    for i in range(x.shape[0]):
        out[i] = tanh32(x[i])
        if x[i] > 1e30:  # a branch in the body: another loop than tanh32_array's
            out[i] += F32(0.0)


def test_the_vector_loop_equals_the_scalar_function_to_the_bit():
    x = np.random.default_rng(1).normal(scale=3.0, size=100_003).astype(F32)
    scalar = np.empty_like(x)
    _scalar_loop(x, scalar)
    assert np.array_equal(_apply(x), scalar)
