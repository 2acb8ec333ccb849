"""tanh in single precision, our own: a rational function with no branch, no call and no fused
multiply-add, so that it gives the same bits on every x86-64 CPU (with or without FMA, AVX or
AVX-512) and LLVM can vectorise the loops it sits in.

    tanh(x) = x * P(x^2) / Q(x^2)   for |x| < 9;   +-1 beyond (tanh(9) rounds to 1 in float32)

P has degree 5 and Q degree 4 in x^2. Their coefficients were fitted by `studies/speed/tanh_fit.py`
(weighted least squares on the relative error, iterated; relative error of the rational itself
4.5e-9 on [0, 9]) and rounded to float32. Every operation is a float32 IEEE operation in a fixed
order (Horner), so the result depends on nothing but the argument. Its accuracy against tanh
rounded to float32, measured over every float32 argument in [0, 9.25] (`studies/speed/tanh_fit.py
--exhaustive`): at most 6 units in the last place, 0.069 on average; odd by construction.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

F32 = np.float32
P0, P1, P2 = F32(1.0), F32(0.13692285120487213), F32(0.0038837965112179518)
P3, P4, P5 = F32(2.8317490432527848e-05), F32(3.1321352622626364e-08), F32(-1.274038773785291e-11)
Q0, Q1, Q2 = F32(1.0), F32(0.47025617957115173), F32(0.027302533388137817)
Q3, Q4 = F32(0.00039658322930336), F32(1.3089086223772028e-06)
CLAMP = F32(9.0)
ONE = F32(1.0)


@njit(cache=True, inline="always", error_model="numpy")
def tanh32(x):
    """tanh of a float32 (the rational of this module's docstring); nan gives nan, -0 gives -0."""
    a = abs(x)
    s = a * a
    p = ((((P5 * s + P4) * s + P3) * s + P2) * s + P1) * s + P0
    q = (((Q4 * s + Q3) * s + Q2) * s + Q1) * s + Q0
    y = a * p / q
    y = ONE if y > ONE else y  # rounding carries the rational up to 2 units past 1 near 9
    y = ONE if a >= CLAMP else y  # beyond 9 tanh rounds to 1 (and s may overflow); false for nan
    return math.copysign(y, x)


@njit(cache=True, error_model="numpy")
def tanh32_array(x, out):
    """out[i] = tanh32(x[i]) for float32 arrays: the vector loop the kernels run."""
    for i in range(x.shape[0]):
        out[i] = tanh32(x[i])
