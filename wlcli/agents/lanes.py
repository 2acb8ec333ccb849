"""Operations numba cannot express well: vector loops whose every step is a vector of LANES floats.

`lane_dot(w, z, b, v, start, rows, stride)` sets, for the LANES = 8 lanes start..start+7,

    v[i] = b[i] + w[i] * z[i] + w[i + stride] * z[i + stride] + ... (rows terms, in this order)

with one <8 x float> accumulator. Written in numba as eight scalar sums, LLVM keeps eight scalar
chains (it may not reorder a float sum into a vector one without fast-math); written as a loop
over a memory accumulator, every step waits for the last store. Here each lane's sum is taken in
exactly the order above, with plain IEEE multiplies and adds (no fused multiply-add), so the
result is the same on every CPU: the same bits as the scalar loop would give.

`lane_rows_sum` (the first layer at a one-hot input) and `lane_step` (the W nets' step with the
first layer's) are loops numba writes too, but LLVM, unable to prove that the hot rows (one per
component: the house robot's 8, written out, or a problem's, in a loop) and the
other arrays never overlap, guards its vectorised version with run-time overlap checks and runs
scalar code in part; written here, each block of 8 floats is one vector load, add and store, with
exactly the scalar loop's operations in its order (docs/engine.md, "Speed work, fifth round").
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


UNROLLED = 8
"""The number of hot rows (the house robot's 8 components) whose loads the intrinsics write out one by
one; any other number (a problem's components) runs the same operations in the same order in a loop."""


def _hot_base(builder, hot, k, signed, width):
    """Hot row k's first float: hot[k] * width (hot: a pointer to integers of any width; k an index value)."""
    index = builder.load(builder.gep(hot, [k]))
    if index.type.width < width.type.width:
        index = (builder.sext if signed else builder.zext)(index, width.type)
    return builder.mul(index, width)


def _hot_bases(builder, hot, signed, width):
    """The UNROLLED hot rows' first floats: hot[k] * width, k < UNROLLED."""
    return [_hot_base(builder, hot, ir.Constant(width.type, k), signed, width) for k in range(UNROLLED)]


def _n_hot(context, builder, hot_type, hot_value, width):
    """(the hot array's length, whether it is UNROLLED) as LLVM values."""
    n = cgutils.unpack_tuple(builder, context.make_array(hot_type)(context, builder, hot_value).shape, 1)[0]
    if n.type != width.type:
        n = builder.sext(n, width.type) if n.type.width < width.type.width else builder.trunc(n, width.type)
    return n, builder.icmp_signed("==", n, ir.Constant(width.type, UNROLLED))


def _contiguous(*arrays):
    """Whether every argument is a C-contiguous array (what the intrinsics' pointer arithmetic needs)."""
    return all(isinstance(a, types.Array) and a.layout == "C" for a in arrays)


@intrinsic
def lane_rows_sum(typingctx, w, b, z, hot, width):
    """The first layer at a one-hot input: for every block of LANES floats o = 0, 8, ... < width,

        z[o:o+8] = b[o:o+8] + w[r0 + o : +8] + w[r1 + o : +8] + ... + w[r7 + o : +8]

    with rk = hot[k] * width, summed in that order (the bias, then the hot rows in input order) in
    one vector, for however many hot rows `hot` holds (the house's 8 written out, any other number in a
    loop: the same operations in the same order). w: a collection's first layer, rows of `width`
    floats; `width` a multiple of LANES. The same bits as the scalar sum per float; written here
    because LLVM, not knowing that the hot rows and z never overlap, guards its own vector loop with
    run-time overlap checks."""
    if not _contiguous(w, b, z, hot):
        return None
    sig = types.void(w, b, z, hot, types.intp)

    def codegen(context, builder, signature, args):
        w_, b_, z_, h_ = (context.make_array(t)(context, builder, a).data for t, a in zip(signature.args[:4], args[:4]))
        width = args[4]
        vt = ir.VectorType(ir.FloatType(), LANES)
        vec = vt.as_pointer()

        def at(ptr, offset):
            return builder.bitcast(builder.gep(ptr, [offset]), vec)

        n_hot, unrolled = _n_hot(context, builder, signature.args[3], args[3], width)
        acc = cgutils.alloca_once(builder, vt)
        blocks = builder.udiv(width, ir.Constant(width.type, LANES))
        with builder.if_else(unrolled) as (written_out, looped):
            with written_out:
                bases = _hot_bases(builder, h_, hot.dtype.signed, width)
                with cgutils.for_range(builder, blocks) as loop:
                    o = builder.mul(loop.index, ir.Constant(width.type, LANES))
                    u = builder.load(at(b_, o), align=4)
                    for base in bases:
                        u = builder.fadd(u, builder.load(at(w_, builder.add(base, o)), align=4))
                    builder.store(u, at(z_, o), align=4)
            with looped:
                with cgutils.for_range(builder, blocks) as loop:
                    o = builder.mul(loop.index, ir.Constant(width.type, LANES))
                    builder.store(builder.load(at(b_, o), align=4), acc)
                    with cgutils.for_range(builder, n_hot) as row:
                        base = _hot_base(builder, h_, row.index, hot.dtype.signed, width)
                        u = builder.fadd(builder.load(acc), builder.load(at(w_, builder.add(base, o)), align=4))
                        builder.store(u, acc)
                    builder.store(builder.load(acc), at(z_, o), align=4)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def lane_step(typingctx, z, w2, b1, e, w, hot, width, stride, relu):
    """The W nets' step, lane by lane, with the first layer's: for every block of LANES floats
    o = 0, 8, ... < width, with h = z[o:o+8] (the hidden units' values) and E = e[o % stride : +8]
    (each lane's error times the rate; `stride` = L, the lanes of a stack),

        g = E * w2 * slope(h)      slope: 1 - h * h (tanh), or 1 where h > 0 else 0 (relu)
        w2 += E * h;   b1 += g;   w[rk + o : +8] += g for every hot row k (rk = hot[k] * width)

    each a plain IEEE operation, so the same bits as the scalar loops; the hot rows are different
    rows (the hot units lie in 8 different components)."""
    if not _contiguous(z, w2, b1, e, w, hot):
        return None
    sig = types.void(z, w2, b1, e, w, hot, types.intp, types.intp, types.boolean)

    def codegen(context, builder, signature, args):
        z_, w2_, b1_, e_, w_, h_ = (
            context.make_array(t)(context, builder, a).data for t, a in zip(signature.args[:6], args[:6])
        )
        width, stride, relu_ = args[6], args[7], args[8]
        vt = ir.VectorType(ir.FloatType(), LANES)
        vec = vt.as_pointer()

        def at(ptr, offset):
            return builder.bitcast(builder.gep(ptr, [offset]), vec)

        one = ir.Constant(vt, [1.0] * LANES)
        zero = ir.Constant(vt, [0.0] * LANES)
        n_hot, unrolled = _n_hot(context, builder, signature.args[5], args[5], width)
        relu_bit = builder.trunc(relu_, ir.IntType(1)) if relu_.type != ir.IntType(1) else relu_
        signed = hot.dtype.signed

        def rows_step(g, o, bases):
            """w[rk + o : +8] += g for every hot row k (written out where `bases` are given, else a loop)."""
            if bases is not None:
                for base in bases:
                    row = at(w_, builder.add(base, o))
                    builder.store(builder.fadd(builder.load(row, align=4), g), row, align=4)
                return
            with cgutils.for_range(builder, n_hot) as k:
                row = at(w_, builder.add(_hot_base(builder, h_, k.index, signed, width), o))
                builder.store(builder.fadd(builder.load(row, align=4), g), row, align=4)

        def block_steps(slope_of, bases):
            with cgutils.for_range(builder, builder.udiv(width, ir.Constant(width.type, LANES))) as loop:
                o = builder.mul(loop.index, ir.Constant(width.type, LANES))
                E = builder.load(at(e_, builder.urem(o, stride)), align=4)
                h = builder.load(at(z_, o), align=4)
                w2v = builder.load(at(w2_, o), align=4)
                b1v = builder.load(at(b1_, o), align=4)
                g = builder.fmul(builder.fmul(E, w2v), slope_of(h))
                builder.store(builder.fadd(w2v, builder.fmul(E, h)), at(w2_, o), align=4)
                builder.store(builder.fadd(b1v, g), at(b1_, o), align=4)
                rows_step(g, o, bases)

        def steps(slope_of):
            with builder.if_else(unrolled) as (written_out, looped):
                with written_out:
                    block_steps(slope_of, _hot_bases(builder, h_, signed, width))
                with looped:
                    block_steps(slope_of, None)

        with builder.if_else(relu_bit) as (then, otherwise):
            with then:
                steps(lambda h: builder.select(builder.fcmp_ordered(">", h, zero), one, zero))
            with otherwise:
                steps(lambda h: builder.fsub(one, builder.fmul(h, h)))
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
