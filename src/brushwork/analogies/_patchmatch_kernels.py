"""numba kernels of PatchMatch (:mod:`brushwork.analogies.patchmatch`).

The public module validates, builds the window tables and allocates; nothing here checks its
arguments.

Layout: a matching problem is the tuple ``(sw, tw, sp, tp, sm, tm, g, r, nw)`` of
:class:`~brushwork.analogies.patchmatch.Problem` (window channels flat, centre-only channels,
the window weights, radius and window channel count; see :func:`patch_cost`); a
nearest-neighbour field (NNF) is ``(H, W, 2)`` int32 of absolute target positions, component
0 = x (column), 1 = y (row), and its cost ``(H, W)`` float32.

The distance between source pixel (sy, sx) and target pixel (ty, tx) is

    sum_k g_k sum_{c < n_win} w_c (S[sy+oy_k, sx+ox_k, c] - T[ty+oy_k, tx+ox_k, c])^2
      + sum_{c >= n_win} w_c (S[sy, sx, c] - T[ty, tx, c])^2

over the window offsets (oy_k, ox_k) of the (2r+1)^2 window with weights g_k: the first
``n_win`` channels are
compared over the whole window, the others at the centre only (features that already describe
a neighbourhood, such as the coarser level's 3x3 of image analogies).  Offsets leaving an
image are clamped to its border (replicated edge), so every target position is a candidate.
Summation stops as soon as the partial sum reaches the best cost so far (early termination,
as in Barnes et al. 2009).

Speed: a patch row (one contiguous run of ``(2r+1) nw`` values in both images) is summed in
SIMD by :func:`_rows`, an LLVM intrinsic written here: float32 features with their window
weights, or, for a uniform window, int16 features (quantized by
:func:`~.patchmatch.problem`) squared in 32-bit integer lanes, half the loads and a third of
the arithmetic; the lanes are added in a fixed order, so that the cost is the same bits in
a kernel compiled now and one loaded from the cache (LLVM does not vectorize a float sum
itself without 'reassoc', see :mod:`brushwork.jit`).
The random search's candidates fall anywhere in the target, and reading their lower bounds
was two thirds of its time.  It therefore runs a block's row of pixels in passes
(:func:`_search`): draw every candidate and prefetch its bound's cache line
(:func:`_prefetch`), then compute the bounds, then measure; the field is the same as measuring
each pixel's candidates as soon as they are drawn.  (Prefetching the patches of the
candidates that pass their bound as well was slower: some 16 lines each.)  The rest of the
time is the patch sums of the candidates that pass their bound, 2.2-2.8 a pixel and
iteration at 640x480 (mostly those within 16 pixels of the match), which nearly all run to
the last row, and still the bound loads: a perf profile of the column sweeps has a quarter
of their samples stalled on them, and a 160x120 target, whose bounds fit the L2 cache, costs
two thirds as much per far candidate.  A uniform window's bound statistics come from exact
integer window sums (:func:`box_statistics`).

Races: a sweep updates the field in place, but each of its tasks (a row, or a block of columns)
reads and writes only its own pixels, so the result does not depend on how tasks are shared
among threads.  Random numbers come from a counter-based generator (splitmix64 of the seed,
the sweep and the pixel index), not from a stream a thread carries.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic, overload

from ..jit import kernel, parallel_kernel, prange

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_LOW = np.uint64(0xFFFFFFFF)
_DX = np.array([-1, 1, 0, 0], np.int64)
_DY = np.array([0, 0, -1, 1], np.int64)


@kernel(inline="always")
def _mix(z):
    """splitmix64's finalizer: a well-mixed 64-bit value of *z*."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@kernel(inline="always")
def _draw(state, x_lo, x_hi, y_lo, y_hi):
    """(new state, x, y): integers uniform in [x_lo, x_hi] and [y_lo, y_hi], from the low and
    the high half of one mixed value; Lemire's multiply-shift instead of a 64-bit modulo (a
    division, ~40 cycles)."""
    state = state + _GOLDEN
    z = _mix(state)
    x = x_lo + np.int64(((z & _LOW) * np.uint64(x_hi - x_lo + 1)) >> np.uint64(32))
    y = y_lo + np.int64(((z >> np.uint64(32)) * np.uint64(y_hi - y_lo + 1)) >> np.uint64(32))
    return state, x, y


@intrinsic
def _prefetch(typingctx, arr, index):
    """Ask the processor to bring the cache line of ``arr.ravel()[index]`` (a C-contiguous
    array) into its outer caches (``llvm.prefetch``, read, locality 1: ``prefetcht2``, which
    on this machine stalls less than ``prefetcht0`` when a search issues 160 at once: 4-7 %
    less CPU for the whole field in in-process A/B runs); no effect on results, and no fault
    for any index."""
    if not isinstance(arr, types.Array) or not isinstance(index, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = builder.gep(ary.data, [args[1]])
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
            "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(1), i32(1)])
        return context.get_dummy_value()

    return types.void(arr, index), codegen


LANES = 32  # values of a patch row summed by one call (two 16-lane float loads or one 32-lane
# integer load of each array)


def _rows_codegen(rows: int, integer: bool):
    """The LLVM code of the row sums (:func:`_rows`): *rows* patch rows of up to
    :data:`LANES` values, row j at ``ia + j sa`` in *a*, ``ib + j sb`` in *b* and
    ``iw + j sw`` in the weights *w* (lanes past *m* are never read).

    Float features (*integer* False): each row is two 16-lane masked loads of each array,
    ``w (a - b)^2`` lane by lane.  Integer features (int16, a uniform window): each row is one
    32-lane masked load of each array, the differences squared in 32-bit integers and
    neighbouring lanes added (the pattern of ``vpmaddwd``), half the loads and a third of the
    arithmetic of the float rows; the sum is multiplied by ``w[0]``, the factor that turns it
    into the distance (see :func:`~.patchmatch.problem`).  Integer sums are exact in any
    order; :func:`~.patchmatch.problem` bounds the features so that no lane overflows.

    Each lane is summed over the rows in order, then the 16 lanes (as floats) are added in a
    fixed tree (8 pairs, 4, 2, 1): one horizontal sum, the long chain of dependent steps, for
    *rows* rows.  The order of the float additions is written out here rather than left to
    LLVM (which may only reorder a float sum under the 'reassoc' flag, see
    :mod:`brushwork.jit`), so the result is the same bits however and wherever the kernel is
    compiled."""

    def codegen(context, builder, signature, args):
        f32, i16, i32, i64 = ir.FloatType(), ir.IntType(16), ir.IntType(32), ir.IntType(64)
        half = LANES // 2
        vf, vi = ir.VectorType(f32, half), ir.VectorType(i32, half)

        def arg(k, ty=types.int64):
            return context.cast(builder, args[k], signature.args[k], ty)

        def masked_load(ty, lanes, align):
            vec = ir.VectorType(ty, lanes)
            name = f"llvm.masked.load.v{lanes}{'f32' if ty is f32 else 'i16'}.p0"
            fn = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(vec, [ir.PointerType(ty), i32,
                                                      ir.VectorType(ir.IntType(1), lanes),
                                                      vec]), name)
            return fn, ir.Constant(vec, [0] * lanes), i32(align)

        def lane_mask(lanes, first):
            vl = ir.VectorType(i32, lanes)
            one = builder.insert_element(ir.Constant(vl, ir.Undefined), mm, i32(0))
            count = builder.shuffle_vector(one, ir.Constant(vl, ir.Undefined),
                                           ir.Constant(vl, [0] * lanes))
            return builder.icmp_signed("<", ir.Constant(vl, list(range(lanes))),
                                       builder.sub(count, ir.Constant(vl, [first] * lanes)))

        mm = arg(6, types.int32)
        datas = [context.make_array(signature.args[k])(context, builder, args[k]).data
                 for k in (0, 2, 4)]
        offsets = [arg(k) for k in (1, 3, 5)]
        strides = [arg(k) for k in (7, 8, 9)] if rows > 1 else []

        if integer:
            load, zero, align = masked_load(i16, LANES, 2)
            mask = lane_mask(LANES, 0)
            v32 = ir.VectorType(i32, LANES)
            even = ir.Constant(vi, list(range(0, LANES, 2)))
            odd = ir.Constant(vi, list(range(1, LANES, 2)))

            def row_lanes(at):
                x, y = (builder.call(load, [builder.gep(data, [o]), align, mask, zero])
                        for data, o in zip(datas[:2], at[:2]))
                e = builder.sext(builder.sub(x, y), v32)
                sq = builder.mul(e, e)
                return builder.add(builder.shuffle_vector(sq, sq, even),
                                   builder.shuffle_vector(sq, sq, odd))

            add = builder.add
        else:
            load, zero, align = masked_load(f32, half, 4)
            masks = [lane_mask(half, first) for first in (0, half)]

            def row_lanes(at):
                out = []
                for mask, first in zip(masks, (0, half)):
                    a, b, w = (builder.call(load, [builder.gep(data, [builder.add(o, i64(first))]),
                                                   align, mask, zero])
                               for data, o in zip(datas, at))
                    e = builder.fsub(a, b)
                    out.append(builder.fmul(builder.fmul(e, e), w))
                return builder.fadd(*out)

            add = builder.fadd

        v = row_lanes(offsets)
        for _ in range(rows - 1):
            offsets = [builder.add(o, st) for o, st in zip(offsets, strides)]
            v = add(v, row_lanes(offsets))
        if integer:
            v = builder.sitofp(v, vf)
        n = half
        while n > 1:
            n //= 2
            lo = builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(i32, n), list(range(n))))
            hi = builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(i32, n),
                                                          list(range(n, 2 * n))))
            v = builder.fadd(lo, hi)
        total = builder.extract_element(v, i32(0))
        if integer:  # the factor w[0] of the integer sums
            total = builder.fmul(total, builder.load(datas[2]))
        return total

    return codegen


def _row_sum_kind(a, b, w):
    """True for integer features, False for float ones, None for anything else."""
    if not all(isinstance(t, types.Array) for t in (a, b, w)) or w.dtype != types.float32:
        return None
    if a.dtype == b.dtype == types.float32:
        return False
    if a.dtype == b.dtype == types.int16:
        return True
    return None


def _rows(rows: int):
    """``_rows{rows}(a, ia, b, ib, w, iw, m[, sa, sb, sw])``: the distance share of *rows*
    patch rows of *m* values, ``sum_j sum_{l < m} w[iw + j sw + l] (a[ia + j sa + l] -
    b[ib + j sb + l])^2`` for float32 features, ``w[0] sum_j sum_l (a[..] - b[..])^2`` for
    int16 ones (:func:`_rows_codegen`)."""
    if rows == 1:
        def typer(typingctx, a, ia, b, ib, w, iw, m):
            kind = _row_sum_kind(a, b, w)
            if kind is not None:
                return types.float32(a, ia, b, ib, w, iw, m), _rows_codegen(1, kind)
    else:
        def typer(typingctx, a, ia, b, ib, w, iw, m, sa, sb, sw):
            kind = _row_sum_kind(a, b, w)
            if kind is not None:
                return (types.float32(a, ia, b, ib, w, iw, m, sa, sb, sw),
                        _rows_codegen(rows, kind))
    return intrinsic(typer)


_rows1, _rows2, _rows3, _rows4 = (_rows(k) for k in (1, 2, 3, 4))
ROW_GROUP = 4  # patch rows summed between two early-termination tests


@kernel(inline="always")
def _row_group(sw, so, tw, to, g, go, n, k, ss, st, un):
    """The distance share of *k* (1..:data:`ROW_GROUP`) patch rows of *n* <= :data:`LANES`
    values from the flat offsets *so*, *to* (and *go* in the weights), rows *ss*, *st* (*un*)
    apart."""
    if k == 4:
        return _rows4(sw, so, tw, to, g, go, n, ss, st, un)
    if k == 3:
        return _rows3(sw, so, tw, to, g, go, n, ss, st, un)
    if k == 2:
        return _rows2(sw, so, tw, to, g, go, n, ss, st, un)
    return _rows1(sw, so, tw, to, g, go, n)


def _square_difference(a, i, b, j, g, k):
    """``g[k] (a[i] - b[j])^2`` for float features, ``g[0] (a[i] - b[j])^2`` (squared in
    integers) for int16 ones; see :func:`_rows_codegen`."""


@overload(_square_difference, inline="always")
def _square_difference_impl(a, i, b, j, g, k):
    if a.dtype == types.int16:
        def integer(a, i, b, j, g, k):
            e = np.int32(a[i]) - np.int32(b[j])
            return np.float32(e * e) * g[0]
        return integer

    def floating(a, i, b, j, g, k):
        e = a[i] - b[j]
        return g[k] * e * e
    return floating


@kernel(inline="always")
def _clamp(v, hi):
    return min(max(v, 0), hi)


@kernel(inline="always")
def patch_cost(sw, tw, sp, tp, sm, tm, g, r, nw, sy, sx, ty, tx, bound, bounded=False):
    """The distance above between source (sy, sx) and target (ty, tx), or a value >= *bound*
    as soon as the partial sum reaches it.  *bounded*: the caller has already found the lower
    bound of :func:`_bound` below *bound* (the random search), so it is not computed again.

    *sw*, *tw* are the window channels ``(H, W, nw)`` flattened to 1-D, *sp*, *tp* the
    centre-only channels ``(H, W, n_pt)``, all already scaled by the square roots of their
    weights; *g* is the ``(2r+1, (2r+1) * nw)`` window weight of each value of a patch row,
    flattened, for float32 window channels, or for the int16 window channels of a uniform
    window one value, the factor of their integer sums (:func:`~.patchmatch.problem`).  A patch
    row is one contiguous run of ``(2r+1) * nw`` values in both images; rows of up to
    :data:`LANES` values are summed :data:`ROW_GROUP` at a time (:func:`_row_group`), the
    bound tested after each group (a 7x7 window: after 4 rows and at the end; 20 % less time
    than a test after every row, whose horizontal sums were the long chain), longer rows one
    by one.
    Indices into the flat arrays are unsigned: numba gives a signed index a negative-index
    wraparound, a compare and select on every load.
    """
    hs, ws = sp.shape[0], sp.shape[1]
    ht, wt = tp.shape[0], tp.shape[1]
    d = _centre_share(sp, tp, sy, sx, ty, tx)
    if d >= bound or nw == 0:
        return d
    if bound < np.inf and not bounded:  # a lower bound first: means and spreads (_bound)
        lb = d + _means_share(sm, tm, sy, sx, ty, tx)
        if lb * np.float32(0.9999) >= bound:  # a margin for the rounding of the means
            return lb
    n = (2 * r + 1) * nw
    if sy >= r and sx >= r and ty >= r and tx >= r and sy + r < hs and sx + r < ws \
            and ty + r < ht and tx + r < wt:  # both windows inside (the common case)
        so = np.uint64(((sy - r) * ws + sx - r) * nw)
        to = np.uint64(((ty - r) * wt + tx - r) * nw)
        ss, st, un = np.uint64(ws * nw), np.uint64(wt * nw), np.uint64(n)
        go = np.uint64(0)
        if n <= LANES:  # rows summed ROW_GROUP at a time, tested after each group
            for i in range(0, 2 * r + 1, ROW_GROUP):
                k = min(ROW_GROUP, 2 * r + 1 - i)
                d += _row_group(sw, so, tw, to, g, go, n, k, ss, st, un)
                if d >= bound:
                    return d
                kk = np.uint64(k)
                so, to, go = so + ss * kk, to + st * kk, go + un * kk
            return d
        for i in range(2 * r + 1):  # long rows: LANES values a call, tested after each row
            row = np.float32(0.0)
            for k in range(0, n, LANES):
                u = np.uint64(k)
                row += _rows1(sw, so + u, tw, to + u, g, go + u, min(LANES, n - k))
            d += row
            if d >= bound:
                return d
            so, to, go = so + ss, to + st, go + un
        return d
    for i in range(2 * r + 1):  # clamped to the border (replicated edge)
        ys, yt = _clamp(sy - r + i, hs - 1) * ws, _clamp(ty - r + i, ht - 1) * wt
        acc = np.float32(0.0)
        for j in range(2 * r + 1):
            x1 = (ys + _clamp(sx - r + j, ws - 1)) * nw
            x2 = (yt + _clamp(tx - r + j, wt - 1)) * nw
            for c in range(nw):
                acc += _square_difference(sw, x1 + c, tw, x2 + c, g,
                                          (i * (2 * r + 1) + j) * nw + c)
        d += acc
        if d >= bound:
            return d
    return d


@parallel_kernel
def evaluate(sw, tw, sp, tp, sm, tm, g, r, nw, nnf, cost):
    """*cost* of every entry of *nnf* (no early termination)."""
    inf = np.float32(np.inf)
    for y in prange(nnf.shape[0]):
        for x in range(nnf.shape[1]):
            cost[y, x] = patch_cost(sw, tw, sp, tp, sm, tm, g, r, nw, y, x, nnf[y, x, 1], nnf[y, x, 0],
                                    inf)


@parallel_kernel
def random_init(sw, tw, sp, tp, sm, tm, g, r, nw, seed, nnf, cost):
    """A uniformly random target position for every source pixel, and its cost."""
    ht, wt = tp.shape[0], tp.shape[1]
    ws = sp.shape[1]
    inf = np.float32(np.inf)
    base = _mix(np.uint64(seed) * _M2 + np.uint64(0xA5A5))
    for y in prange(sp.shape[0]):
        for x in range(ws):
            state = _mix(base ^ np.uint64(y * ws + x))
            state, tx, ty = _draw(state, 0, wt - 1, 0, ht - 1)
            nnf[y, x, 0] = tx
            nnf[y, x, 1] = ty
            cost[y, x] = patch_cost(sw, tw, sp, tp, sm, tm, g, r, nw, y, x, ty, tx, inf)


BLOCK = 16  # columns per task of a vertical sweep (rows of 16 values stay in the cache)


@kernel(inline="always")
def _centre_share(sp, tp, sy, sx, ty, tx):
    """The centre-only channels' share of the patch distance."""
    # unsigned indices: numba gives a signed one a negative-index wraparound (a compare and a
    # select per index and load; 12 % of the random search's time)
    sy, sx, ty, tx = np.uint64(sy), np.uint64(sx), np.uint64(ty), np.uint64(tx)
    d = np.float32(0.0)
    for c in range(sp.shape[2]):
        e = sp[sy, sx, np.uint64(c)] - tp[ty, tx, np.uint64(c)]
        d += e * e
    return d


@kernel(inline="always")
def _means_share(sm, tm, sy, sx, ty, tx):
    """``sum_c (mean_s - mean_t)^2`` of the window channels' weighted patch means plus
    ``(sigma_s - sigma_t)^2`` of their spreads (see Problem): at most the window channels'
    share of the distance (it is the means' share plus the deviations', and the latter is at
    least that by Cauchy-Schwarz, as the weights sum to 1)."""
    sy, sx, ty, tx = np.uint64(sy), np.uint64(sx), np.uint64(ty), np.uint64(tx)
    d = np.float32(0.0)
    for c in range(sm.shape[2]):
        e = sm[sy, sx, np.uint64(c)] - tm[ty, tx, np.uint64(c)]
        d += e * e
    return d


@kernel(inline="always")
def _bound(sp, tp, sm, tm, sy, sx, ty, tx):
    """A lower bound of the patch distance: the centre-only channels' exact share plus the
    window channels' bound (:func:`_means_share`)."""
    return _centre_share(sp, tp, sy, sx, ty, tx) + _means_share(sm, tm, sy, sx, ty, tx)


@kernel(inline="always")
def _try(sw, tw, sp, tp, sm, tm, g, r, nw, y, x, cx, cy, best, bx, by, bounded=False):
    """``(best, bx, by)`` after measuring the target (cx, cy) for the source pixel (y, x)
    against the best so far (*bounded*: see :func:`patch_cost`)."""
    d = patch_cost(sw, tw, sp, tp, sm, tm, g, r, nw, y, x, cy, cx, best, bounded)
    if d < best:
        return d, cx, cy
    return best, bx, by


@kernel(inline="always")
def _propagate(sw, tw, sp, tp, sm, tm, g, r, nw, nnf, cost, y, x, dy, dx, src_t, tgt_t):
    """Propagation from the neighbour (y - dy, x - dx) already visited in this sweep to the
    source pixel (y, x), in place: the neighbour's match shifted by the way back,
    ``nnf(q - d) + d``; with unit tangents *src_t* (Hs, Ws, 2) and *tgt_t* (Ht, Wt, 2) (empty
    arrays: none) the way back is turned by the angle between the neighbour's tangent and its
    match's, ``nnf(q - d) + R d``, both ways round (tangents have no sign)."""
    hs, ws = sp.shape[0], sp.shape[1]
    ht, wt = tp.shape[0], tp.shape[1]
    ny, nx = y - dy, x - dx
    if not (0 <= ny < hs and 0 <= nx < ws):
        return
    bx, by, best = nnf[y, x, 0], nnf[y, x, 1], cost[y, x]
    mx, my = nnf[ny, nx, 0], nnf[ny, nx, 1]
    ox, oy = dx, dy
    turns = 1
    if src_t.shape[0] > 0:
        ax, ay = tgt_t[my, mx, 0], tgt_t[my, mx, 1]
        qx, qy = src_t[ny, nx, 0], src_t[ny, nx, 1]
        c, s = ax * qx + ay * qy, ay * qx - ax * qy
        ox = np.int64(np.round(c * dx - s * dy))
        oy = np.int64(np.round(s * dx + c * dy))
        turns = 2
    for t in range(turns):
        cx, cy = (mx + ox, my + oy) if t == 0 else (mx - ox, my - oy)
        if 0 <= cx < wt and 0 <= cy < ht and (cx != bx or cy != by):
            best, bx, by = _try(sw, tw, sp, tp, sm, tm, g, r, nw, y, x, cx, cy, best, bx, by)
    nnf[y, x, 0], nnf[y, x, 1], cost[y, x] = bx, by, best


@kernel(inline="always")
def _search(sw, tw, sp, tp, sm, tm, g, r, nw, nnf, cost, y, x0, x1, search_radius, base, cand,
            lbs, count):
    """The random search of Barnes et al. for the source pixels (y, x0 .. x1 - 1), in place,
    after their propagation: targets ``v0 + u_i``, u_i uniform within radii R, R/2, ..., 1
    around the match v0 the search starts from.

    In three passes over the pixels, so that the memory reads of many candidates overlap:
    all candidates are drawn and the cache lines of their lower bounds (:func:`_bound`)
    prefetched; the bounds are computed; then each pixel's candidates are measured in order,
    those whose bound is below the best so far.  *cand* (n, 64, 2), *lbs* (n, 64) and
    *count* (n,) are the task's scratch rows.  The field is the one of measuring each pixel's
    candidates right after drawing them."""
    ht, wt = tp.shape[0], tp.shape[1]
    ws = sp.shape[1]
    nm = np.uint64(tm.shape[2])
    for x in range(x0, x1):
        j = x - x0
        vx, vy = nnf[y, x, 0], nnf[y, x, 1]
        state = _mix(base ^ np.uint64(y * ws + x))
        span, n = search_radius, 0
        while span >= 1:
            state, cx, cy = _draw(state, max(vx - span, 0), min(vx + span, wt - 1),
                                  max(vy - span, 0), min(vy + span, ht - 1))
            cand[j, n, 0], cand[j, n, 1] = cx, cy
            _prefetch(tm, np.uint64(cy * wt + cx) * nm)
            n += 1
            span //= 2
        count[j] = n
    for x in range(x0, x1):
        j = x - x0
        for i in range(count[j]):
            lbs[j, i] = _bound(sp, tp, sm, tm, y, x, cand[j, i, 1], cand[j, i, 0])
    for x in range(x0, x1):
        j = x - x0
        bx, by, best = nnf[y, x, 0], nnf[y, x, 1], cost[y, x]
        for i in range(count[j]):
            cx, cy = cand[j, i, 0], cand[j, i, 1]
            if lbs[j, i] * np.float32(0.9999) < best and (cx != bx or cy != by):
                best, bx, by = _try(sw, tw, sp, tp, sm, tm, g, r, nw, y, x, cx, cy, best, bx,
                                    by, True)
        nnf[y, x, 0], nnf[y, x, 1], cost[y, x] = bx, by, best


@parallel_kernel
def sweep(sw, tw, sp, tp, sm, tm, g, r, nw, nnf, cost, axis, direction, search_radius, seed,
          counter, src_t, tgt_t):
    """One scanline sweep of propagation (and random search), in place.

    *axis* 0 runs along the rows (each row one task, its pixels in order, left to right for
    *direction* 1 and right to left for -1), each pixel trying its row neighbour just visited;
    *axis* 1 runs down (or up) the columns, blocks of :data:`BLOCK` columns one task, each
    pixel trying the pixel above (below) it, then the random search (:func:`_search`) of
    the block's row.  A pixel reads only pixels of its own task, so the tasks can run on any
    threads in any order and give the same field.  *counter* and the pixel index seed each
    pixel's random draws.
    """
    hs, ws = sp.shape[0], sp.shape[1]
    base = _mix(np.uint64(seed) * _M2 + np.uint64(counter) * _GOLDEN + np.uint64(1))
    if axis == 0:
        for y in prange(hs):
            for i in range(ws):
                x = i if direction > 0 else ws - 1 - i
                _propagate(sw, tw, sp, tp, sm, tm, g, r, nw, nnf, cost, y, x, 0, direction,
                           src_t, tgt_t)
        return  # (the random search runs in the column sweeps only)
    tasks = (ws + BLOCK - 1) // BLOCK
    cand = np.empty((tasks, BLOCK, 64, 2), np.int64)
    lbs = np.empty((tasks, BLOCK, 64), np.float32)
    count = np.empty((tasks, BLOCK), np.int64)
    for b in prange(tasks):
        c_rows, l_rows, n_rows = cand[b], lbs[b], count[b]  # one view per task, not per pixel
        x0, x1 = b * BLOCK, min(ws, (b + 1) * BLOCK)
        for i in range(hs):
            y = i if direction > 0 else hs - 1 - i
            for x in range(x0, x1):
                _propagate(sw, tw, sp, tp, sm, tm, g, r, nw, nnf, cost, y, x, direction, 0,
                           src_t, tgt_t)
            if search_radius > 0:
                _search(sw, tw, sp, tp, sm, tm, g, r, nw, nnf, cost, y, x0, x1,
                        search_radius, base, c_rows, l_rows, n_rows)


@parallel_kernel
def upsample_field(coarse, ht, wt, fine):
    """A field at twice the resolution: ``2 nnf(q // 2) + q mod 2``, clamped to the target."""
    for y in prange(fine.shape[0]):
        cy = min(y // 2, coarse.shape[0] - 1)
        for x in range(fine.shape[1]):
            cx = min(x // 2, coarse.shape[1] - 1)
            fine[y, x, 0] = _clamp(2 * coarse[cy, cx, 0] + (x & 1), wt - 1)
            fine[y, x, 1] = _clamp(2 * coarse[cy, cx, 1] + (y & 1), ht - 1)


@parallel_kernel
def box_statistics(img, r, q, out):
    """The patch means and spread of :func:`~.patchmatch.problem`'s bound for a uniform
    window over integer features: *img* ``(H, W, C)`` int16 (the quantized values
    ``v = round(q (x - c))``), *out* ``(H, W, C + 1)`` float32 gets the mean of every
    channel of ``v / q`` over each pixel's ``(2r+1)^2`` window (clamped to the border,
    replicated edge) and the spread ``sqrt(sum_c var_c)`` (the offset ``c`` cancels in the
    bound's differences).  The window sums of the integers and of their squares are exact in
    64-bit integers, so ``n sum v^2 - (sum v)^2`` does not cancel.  A task of
    :data:`STATISTICS_ROWS` rows keeps the column sums of its window's rows and slides them
    down (one row in, one out); each row then slides along (one column in, one out)."""
    h, w, c = img.shape
    n = (2 * r + 1) * (2 * r + 1)
    scale = 1.0 / (n * q)
    flat = img.reshape(h, w * c)
    for b in prange((h + STATISTICS_ROWS - 1) // STATISTICS_ROWS):
        col_s = np.zeros(w * c, np.int64)  # column sums of the window's rows, (x, k) flat
        col_q = np.zeros(w * c, np.int64)
        spread = np.empty(w, np.int64)
        y0 = b * STATISTICS_ROWS
        for i in range(-r, r + 1):
            _add_row(col_s, col_q, flat[_clamp(y0 + i, h - 1)], 1)
        for y in range(y0, min(h, y0 + STATISTICS_ROWS)):
            if y > y0:  # slide down: one row in, one out
                _add_row(col_s, col_q, flat[_clamp(y + r, h - 1)], 1)
                _add_row(col_s, col_q, flat[_clamp(y - r - 1, h - 1)], -1)
            spread[:] = 0
            for k in range(c):
                s, sq = np.int64(0), np.int64(0)
                for j in range(-r, r + 1):
                    xx = _clamp(j, w - 1) * c + k
                    s += col_s[xx]
                    sq += col_q[xx]
                for x in range(w):
                    out[y, x, k] = s * scale
                    spread[x] += n * sq - s * s
                    add, drop = _clamp(x + r + 1, w - 1) * c + k, _clamp(x - r, w - 1) * c + k
                    s += col_s[add] - col_s[drop]
                    sq += col_q[add] - col_q[drop]
            for x in range(w):
                out[y, x, c] = np.sqrt(np.float64(spread[x])) * scale


STATISTICS_ROWS = 16  # rows per task of box_statistics (each task slides down its rows)


@kernel(inline="always")
def _add_row(col_s, col_q, row, sign):
    """Add (*sign* 1) or remove (-1) an int16 image row's values and squares."""
    for m in range(row.size):
        v = np.int64(row[m])
        col_s[m] += sign * v
        col_q[m] += sign * v * v
