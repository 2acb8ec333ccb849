"""One operation numba cannot express: a sum of products kept in a vector register across a loop.

`lane_dot(w, z, b, v, start, rows, stride)` sets, for the LANES = 8 lanes start..start+7,

    v[i] = b[i] + w[i] * z[i] + w[i + stride] * z[i + stride] + ... (rows terms, in this order)

with one <8 x float> accumulator. Written in numba as eight scalar sums, LLVM keeps eight scalar
chains (it may not reorder a float sum into a vector one without fast-math); written as a loop
over a memory accumulator, every step waits for the last store. Here each lane's sum is taken in
exactly the order above, with plain IEEE multiplies and adds (no fused multiply-add), so the
result is the same on every CPU: the same bits as the scalar loop would give.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

LANES = 8


@intrinsic
def lane_dot(typingctx, w, z, b, v, start, rows, stride):
    """v[start:start+8] = b[start:start+8] + sum over r < rows of w[o:o+8] * z[o:o+8], o = start + r * stride
    (float32 arrays, contiguous; the caller keeps every index in range)."""
    sig = types.void(w, z, b, v, types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        w_, z_, b_, v_ = (context.make_array(t)(context, builder, a).data for t, a in zip(signature.args[:4], args[:4]))
        start_, rows_, stride_ = args[4], args[5], args[6]
        vec = ir.VectorType(ir.FloatType(), LANES).as_pointer()

        def load(ptr, offset):
            return builder.load(builder.bitcast(builder.gep(ptr, [offset]), vec), align=4)

        acc = cgutils.alloca_once_value(builder, load(b_, start_))
        with cgutils.for_range(builder, rows_) as loop:
            offset = builder.add(start_, builder.mul(loop.index, stride_))
            product = builder.fmul(load(w_, offset), load(z_, offset))
            builder.store(builder.fadd(builder.load(acc), product), acc)
        builder.store(builder.load(acc), builder.bitcast(builder.gep(v_, [start_]), vec), align=4)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def lane_backward(typingctx, z, w2, b1, e, rows, stride, relu):
    """The W nets' step, lane by lane, for the LANES lanes of offset 0 in each of `rows` rows of
    `stride` floats: with h = z[o:o+8] (the hidden units' values) and E = e[0:8] (each lane's
    error times the rate),

        g = E * w2 * slope(h)      slope: 1 - h * h (tanh), or 1 where h > 0 else 0 (relu)
        w2 += E * h;   b1 += g;   z = g     (z keeps the first layer's step)

    in that order, each a plain IEEE operation, E held in a vector register for the whole loop."""
    sig = types.void(z, w2, b1, e, types.intp, types.intp, types.boolean)

    def codegen(context, builder, signature, args):
        z_, w_, b_, e_ = (context.make_array(t)(context, builder, a).data for t, a in zip(signature.args[:4], args[:4]))
        rows_, stride_, relu_ = args[4], args[5], args[6]
        f32 = ir.FloatType()
        vt = ir.VectorType(f32, LANES)
        vec = vt.as_pointer()

        def at(ptr, offset):
            return builder.bitcast(builder.gep(ptr, [offset]), vec)

        E = builder.load(at(e_, ir.Constant(rows_.type, 0)), align=4)
        one = ir.Constant(vt, [1.0] * LANES)
        zero = ir.Constant(vt, [0.0] * LANES)
        relu_bit = builder.trunc(relu_, ir.IntType(1)) if relu_.type != ir.IntType(1) else relu_
        with cgutils.for_range(builder, rows_) as loop:
            offset = builder.mul(loop.index, stride_)
            h = builder.load(at(z_, offset), align=4)
            w = builder.load(at(w_, offset), align=4)
            b = builder.load(at(b_, offset), align=4)
            tanh_slope = builder.fsub(one, builder.fmul(h, h))
            relu_slope = builder.select(builder.fcmp_ordered(">", h, zero), one, zero)
            slope = builder.select(relu_bit, relu_slope, tanh_slope)
            g = builder.fmul(builder.fmul(E, w), slope)
            builder.store(builder.fadd(w, builder.fmul(E, h)), at(w_, offset), align=4)
            builder.store(builder.fadd(b, g), at(b_, offset), align=4)
            builder.store(g, at(z_, offset), align=4)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def lane_errors(typingctx, d, v, e, winner, nets, rate, large):
    """The W nets' errors for the LANES lanes of offset 0: e = rate * (d - v) in every lane below
    `nets` but the `winner`'s, 0 in those; returns whether any lane's d - v is nan or beyond
    `large` in size (winner's included)."""
    sig = types.boolean(d, v, e, types.intp, types.intp, types.float32, types.float32)
    # d, v and e hold LANES floats from offset 0 (the caller passes rows of that length)

    def codegen(context, builder, signature, args):
        d_, v_, e_ = (context.make_array(t)(context, builder, a).data for t, a in zip(signature.args[:3], args[:3]))
        winner_, nets_, rate_, large_ = args[3:]
        f32, i64 = ir.FloatType(), ir.IntType(64)
        vt, it = ir.VectorType(f32, LANES), ir.VectorType(i64, LANES)
        vec = vt.as_pointer()
        zero = ir.Constant(i64, 0)

        def splat(value, kind):
            out = ir.Constant(kind, ir.Undefined)
            for k in range(LANES):
                out = builder.insert_element(out, value, ir.Constant(ir.IntType(32), k))
            return out

        lanes = ir.Constant(it, list(range(LANES)))
        live = builder.and_(
            builder.icmp_signed("<", lanes, splat(builder.sext(nets_, i64) if nets_.type != i64 else nets_, it)),
            builder.icmp_signed("!=", lanes, splat(builder.sext(winner_, i64) if winner_.type != i64 else winner_, it)),
        )
        dv = builder.load(builder.bitcast(builder.gep(d_, [zero]), vec), align=4)
        vv = builder.load(builder.bitcast(builder.gep(v_, [zero]), vec), align=4)
        diff = builder.fsub(dv, vv)
        size = builder.call(
            cgutils.get_or_insert_function(builder.module, ir.FunctionType(vt, [vt]), "llvm.fabs.v8f32"), [diff]
        )
        ok = builder.fcmp_ordered("<=", size, splat(large_, vt))  # false for nan
        zeros = ir.Constant(vt, [0.0] * LANES)
        err = builder.fmul(splat(rate_, vt), builder.select(live, diff, zeros))
        builder.store(err, builder.bitcast(builder.gep(e_, [zero]), vec), align=4)
        all_ok = builder.extract_element(ok, ir.Constant(ir.IntType(32), 0))
        for k in range(1, LANES):
            all_ok = builder.and_(all_ok, builder.extract_element(ok, ir.Constant(ir.IntType(32), k)))
        return builder.not_(all_ok)

    return sig, codegen
