"""tanh in compiled code without a call into the C library, equal to glibc's to the bit.

The W replay spent two thirds of an update in the C library's `tanh` (docs/engine.md): a call
that cannot be inlined or vectorised, which itself calls `expm1`. This module computes the
same function in code numba can inline and LLVM can vectorise, and returns the very bits of
the function the results in `results/` were made with: glibc 2.36's `tanh` (the fdlibm
algorithm, compiled for SSE2) over its `expm1` as x86-64 machines with FMA run it (the
`__expm1_fma` variant glibc picks at load time). Where that variant fuses a multiply and an
add, so does this code (`_fma`, LLVM's fused multiply-add, rounded once); everywhere else each
operation is the same IEEE operation in the same order. `tests/test_tanh.py` holds `tanh`
equal to the library's on 1.7 million arguments, every branch's edges among them.

Written from the machine code of that library (objdump of libm.so.6), not from its source,
since the source does not say where the compiler fused. Only the arguments `tanh` hands to
`expm1` are covered: 2|x| in [2, 44) and -2|x| in (-2, -2^-54].

A side effect: the replay's arithmetic no longer depends on the C library of the machine it
runs on (glibc picks another `expm1` on a CPU without FMA; other systems have other libms),
so the same seed gives the same nets on more machines than before.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

# glibc's constants, read from libm.so.6 (their bit patterns are in the comments).
LN2_HI = 6.93147180369123816490e-01  # 0x3fe62e42fee00000
LN2_LO = 1.90821492927058770002e-10  # 0x3dea39ef35793c76
INVLN2 = 1.44269504088896338700e00  # 0x3ff71547652b82fe
Q1 = -3.33333333333331316428e-02  # 0xbfa11111111110f4
Q2 = 1.58730158725481460165e-03  # 0x3f5a01a019fe5585
Q3 = -7.93650757867487942473e-05  # 0xbf14ce199eaadbb7
Q4 = 4.00821782732936239552e-06  # 0x3ed0cfca86e65239
Q5 = -2.01099218183624371326e-07  # 0xbe8afdb76e09c32d
TINY = 1e-300


def _op(name, sig, emit, doc):
    """A numba intrinsic `name` of signature sig that emits one LLVM operation, emit(builder, *args)."""

    def codegen(context, builder, signature, args):
        return emit(builder, *args)

    # numba reads a typer's arity from its parameters (no *args), hence one per arity
    typer = {
        1: lambda typingctx, a: (sig, codegen),
        2: lambda typingctx, a, b: (sig, codegen),
        3: lambda typingctx, a, b, c: (sig, codegen),
    }[len(sig.args)]
    typer.__name__ = typer.__qualname__ = name
    typer.__doc__ = doc
    return intrinsic(typer)


F8, I8 = types.float64, types.int64
_D, _I = ir.DoubleType(), ir.IntType(64)


def _emit_fma(builder, a, b, c):
    fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_D, [_D, _D, _D]), "llvm.fma.f64")
    return builder.call(fn, (a, b, c))


_fma = _op("fma", F8(F8, F8, F8), _emit_fma, "a * b + c rounded once (llvm.fma: an FMA instruction or call).")
_bits = _op("bits", I8(F8), lambda b, x: b.bitcast(x, _I), "The 64 bits of a float64, as an int64.")
_float = _op("float", F8(I8), lambda b, i: b.bitcast(i, _D), "The float64 whose 64 bits are the int64 i.")
_shl = _op("shl", I8(I8, I8), lambda b, i, n: b.shl(i, n), "i << n for 0 <= n < 64, without Python's checks.")
_shr = _op("shr", I8(I8, I8), lambda b, i, n: b.ashr(i, n), "i >> n, arithmetic, 0 <= n < 64, without checks.")
_trunc = _op("trunc", I8(F8), lambda b, x: b.fptosi(x, _I), "x toward zero, as an int64 (it must fit): C's (int) x.")
_div = _op("div", F8(F8, F8), lambda b, x, y: b.fdiv(x, y), "x / y in IEEE arithmetic (inf, nan for y = 0), no check.")


@intrinsic
def _sel(typingctx, cond, a, b):
    """a if cond else b, as one LLVM select: no branch, so a loop over it can vectorise."""
    sig = a(types.boolean, a, a)

    def codegen(context, builder, signature, args):
        c = args[0]
        if c.type != ir.IntType(1):
            c = builder.trunc(c, ir.IntType(1))
        return builder.select(c, args[1], args[2])

    return sig, codegen


@njit(cache=True, inline="always")
def _expm1(a, ha):
    """glibc's __expm1_fma(a) for a in [2, 44) or (-2, -2^-54]; ha = |a|'s high word.

    Written without branches (every case computed, one selected) so a loop over it vectorises.
    """
    neg = a < 0.0
    # The reduction a = k ln2 + x: k = 0 for |a| <= 0.5 ln2, k = +-1 up to 1.5 ln2, else rounded.
    kr = _trunc(INVLN2 * a + _sel(neg, -0.5, 0.5))
    k1 = _sel(neg, np.int64(-1), np.int64(1))
    k = _sel(ha <= 0x3FD62E42, np.int64(0), _sel(ha <= 0x3FF0A2B1, k1, kr))
    t = np.float64(k)
    # For k = +-1 glibc computes a -+ ln2_hi and +-ln2_lo, which equal these products exactly;
    # for k = 0 it skips the reduction, and these give xr = a.
    hi = _fma(-t, LN2_HI, a)
    lo = t * LN2_LO
    xr = hi - lo
    c = (hi - xr) - lo
    hfx = 0.5 * xr
    hxs = xr * hfx
    r1a = _fma(hxs, Q1, 1.0)
    r2 = _fma(hxs, Q3, Q2)
    r3 = _fma(hxs, Q5, Q4)
    h2 = hxs * hxs
    h4 = h2 * h2
    r1 = _fma(h4, r3, _fma(h2, r2, r1a))
    tt = _fma(-r1, hfx, 3.0)
    e = _div(r1 - tt, _fma(-xr, tt, 6.0)) * hxs
    y0 = xr - _fma(e, xr, -hxs)  # k = 0
    e2 = _fma(e - c, xr, -c) - hxs
    ym1 = _fma(0.5, xr - e2, -0.5)  # k = -1
    # k = 1 cannot occur: a > 0 here means a >= 2, so k >= 3.
    # Other k: 2^k times a number near 1, made by adding k to its exponent.
    ek = _shl(k, np.int64(52))
    ya = _float(_bits(1.0 - (e2 - xr)) + ek) - 1.0  # k <= -2 or k > 56
    ks = _sel(k < 0, np.int64(0), _sel(k > 62, np.int64(62), k))
    tb = _float(_shl(0x3FF00000 - _shr(np.int64(0x200000), ks), np.int64(32)))  # 1 - 2^-k
    yb = _float(_bits(tb - (e2 - xr)) + ek)  # 2 <= k <= 19
    tc = _float(_shl(0x3FF - ks, np.int64(52)))  # 2^-k
    yc = _float(_bits((xr - (e2 + tc)) + 1.0) + ek)  # 20 <= k <= 56
    y = _sel(k <= 19, yb, yc)
    y = _sel((k <= -2) | (k > 56), ya, y)
    y = _sel(k == -1, ym1, y)
    return _sel(k == 0, y0, y)


@njit(cache=True, inline="always")
def tanh(x):
    """glibc's tanh(x), to the bit, on a machine with FMA (see the module's text)."""
    ix = _shr(_bits(x), np.int64(32)) & 0x7FFFFFFF
    ax = abs(x)
    small = ix <= 0x3FEFFFFF  # |x| < 1
    big = ix > 0x4035FFFF  # |x| >= 22, inf and nan included: expm1 gets a harmless 2 instead
    a = _sel(big, 2.0, _sel(small, ax * -2.0, ax + ax))
    ha = _sel(big, np.int64(0x40000000), ix + 0x00100000)  # the high word of |a|
    em = _expm1(a, ha)
    z = _sel(small, _div(-em, em + 2.0), 1.0 - _div(2.0, em + 2.0))
    z = _sel(big, 1.0 - TINY, z)
    z = _sel(x < 0.0, -z, z)
    z = _sel(ix <= 0x3C7FFFFF, _sel(x != 0.0, x * (1.0 + x), x), z)  # |x| < 2^-55, zero included
    return _sel(ix >= 0x7FF00000, _sel(x < 0.0, _div(1.0, x) - 1.0, _div(1.0, x) + 1.0), z)  # inf or nan
