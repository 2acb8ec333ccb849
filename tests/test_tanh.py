"""The replay's own tanh (wlcli.fullspace.tanh) against the C library's, bit for bit."""

from __future__ import annotations

import math
import platform
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from wlcli.fullspace.tanh import tanh


@njit(cache=False)
def _ours(x, out):
    for i in range(x.shape[0]):
        out[i] = tanh(x[i])


@njit(cache=False)
def _ours_one_by_one(x, out):
    # A loop with an early exit, which LLVM does not vectorise: the scalar code runs here, the
    # vector body in _ours, on the same elements.
    for i in range(x.shape[0]):
        out[i] = tanh(x[i])
        if out[i] > 2.0:
            break


@njit(cache=False)
def _libm(x, out):
    for i in range(x.shape[0]):
        out[i] = math.tanh(x[i])


def _bits(a):
    return a.view(np.int64)


def _differing(a, b):
    """Indices where a and b differ in a bit (a nan equals any nan)."""
    return np.flatnonzero((_bits(a) != _bits(b)) & ~(np.isnan(a) & np.isnan(b)))


def _around(x, ulps):
    """Every float64 within `ulps` units in the last place of each x (x > 0), both signs."""
    base = _bits(np.asarray(x, dtype=np.float64))
    near = (base[:, None] + np.arange(-ulps, ulps + 1)[None, :]).ravel().view(np.float64)
    return np.concatenate([near, -near])


def _arguments():
    """Random arguments over every range tanh treats apart, and the edges between them."""
    rng = np.random.default_rng(20261215)
    n = 400_000
    ln2 = math.log(2.0)
    edges = [
        1.0,  # below: expm1(-2|x|); above: expm1(2|x|)
        22.0,  # from here on, +-1
        2.0**-55,  # below: x itself
        0.5 * ln2 / 2,  # expm1's k = 0 ends (|2x| = ln2 / 2)
        1.5 * ln2 / 2,  # expm1's k = -1 ends
        2.5 * ln2 / 2,  # k = -2 | -3
        *[(k - 0.5) * ln2 / 2 for k in range(3, 65)],  # each k of the positive side, 19|20 and 56|57 too
    ]
    return np.concatenate(
        [
            rng.normal(0.0, 1.0, n),
            rng.normal(0.0, 4.0, n),
            rng.uniform(-23.0, 23.0, n),
            np.exp(rng.uniform(-42.0, 3.5, n)) * rng.choice([-1.0, 1.0], n),
            _around(edges, 300),
            np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 1e300, -1e300, 5e-324, -2.2e-308]),
        ]
    )


def _glibc_with_fma() -> str | None:
    """Why the C library's tanh is not the one this module copies, or None where it is."""
    if platform.system() != "Linux" or platform.machine() != "x86_64":
        return f"{platform.system()} {platform.machine()}, not x86-64 Linux"
    lib, version = platform.libc_ver()
    if lib != "glibc" or version != "2.36":
        return f"C library {lib} {version}, not glibc 2.36"
    flags = Path("/proc/cpuinfo").read_text(errors="replace")
    if " fma" not in flags:
        return "the CPU has no FMA, so glibc runs another expm1"
    return None


@pytest.mark.skipif(_glibc_with_fma() is not None, reason=str(_glibc_with_fma()))
def test_tanh_is_the_c_librarys_to_the_bit():
    x = _arguments()
    ours, lib = np.empty_like(x), np.empty_like(x)
    _ours(x, ours)
    _libm(x, lib)
    bad = _differing(ours, lib)
    assert bad.size == 0, [(x[i], ours[i], lib[i]) for i in bad[:5]]


def test_the_vector_loop_and_the_scalar_code_agree_to_the_bit():
    x = _arguments()
    vec, one = np.empty_like(x), np.empty_like(x)
    _ours(x, vec)
    _ours_one_by_one(x, one)
    assert _differing(vec, one).size == 0
    assert np.array_equal(np.isnan(vec), np.isnan(x))


def test_tanh_is_odd_monotone_bounded_and_close_to_a_finer_reference():
    x = np.sort(_arguments()[np.isfinite(_arguments())])
    y = np.empty_like(x)
    _ours(x, y)
    neg = np.empty_like(x)
    _ours(-x, neg)
    assert np.array_equal(_bits(neg), _bits(-y))  # tanh(-x) = -tanh(x), zero's sign included
    assert np.all(np.diff(y) >= 0.0)
    assert np.all(np.abs(y) <= 1.0)
    # Against 64-bit mantissas, within 2.5 units in the last place: glibc's tanh is not correctly
    # rounded (measured here: 2.12 at most, near |x| = 0.23). A wrong branch would be far off.
    ref = np.tanh(x.astype(np.longdouble))
    ulp = np.spacing(np.abs(y)).astype(np.longdouble)
    assert np.max(np.abs(y.astype(np.longdouble) - ref) / ulp) <= 2.5
