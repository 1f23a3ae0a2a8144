"""numba kernels of the stroke renderer (imported lazily by :mod:`.render`).

The canvas is cut into bands of rows.  Each band is an independent task: it walks the strokes
that overlap it in painting order and paints their rows inside the band, so the strokes are
composited in order while bands run in parallel with no locks and no shared writes.
"""

from __future__ import annotations

import math

import numpy as np

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..jit import kernel, parallel_kernel, prange
from ._curves_kernels import ceil_int, floor_int

_FAR = np.float32(3.0e38)


@intrinsic
def _prefetch(typingctx, arr, i, j):
    """Hint the CPU to fetch ``arr[i, j]`` into the cache (``llvm.prefetch``); no bounds check."""
    def codegen(context, builder, sig, args):
        aryty = sig.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1], args[2]], wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            "llvm.prefetch.p0i8")
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return types.void(arr, i, j), codegen


@kernel
def band_lists(seq, ylo, yhi, band_rows, n_bands):
    """Per band, the strokes (in the order of *seq*) whose row range meets it (CSR lists)."""
    count = np.zeros(n_bands + 1, dtype=np.int64)
    for s in seq:
        if ylo[s] <= yhi[s]:
            for b in range(ylo[s] // band_rows, yhi[s] // band_rows + 1):
                count[b + 1] += 1
    ptr = np.cumsum(count)
    items = np.empty(ptr[-1], dtype=np.int64)
    fill = ptr[:-1].copy()
    for s in seq:
        if ylo[s] <= yhi[s]:
            for b in range(ylo[s] // band_rows, yhi[s] // band_rows + 1):
                items[fill[b]] = s
                fill[b] += 1
    return ptr, items


# Half-planes are stored relative to an anchor vertex as (1 / nx or 0, ny, c): for a pixel at
# (anchor_x + px, anchor_y + e), nx px + ny e >= c.
(AX, AY, UX, UY, LEN, Y_LO, Y_HI, INV_UY, CR_LO, CR_HI,
 S_INV, S_NY, S_C, E_INV, E_NY, E_C) = range(16)
TABLE_COLUMNS = 16
_TINY = 1e-12
_SLACK = np.float32(1e-3)  # px: segments meeting at a bisector both take its boundary pixels
_BIG = np.float32(3.0e38)


@kernel
def _tan_half(u1x, u1y, u2x, u2y):
    """tan(theta / 2) of the turn between unit directions u1 and u2 (inf for a hairpin)."""
    c = u1x * u2x + u1y * u2y
    if 1.0 + c < 1e-3:
        return np.inf
    return abs(u1x * u2y - u1y * u2x) / (1.0 + c)


@kernel
def _store_halfplane(table, k, col, nx, ny, c):
    table[k, col] = 1.0 / nx if abs(nx) > _TINY else 0.0
    table[k, col + 1] = ny
    table[k, col + 2] = c


@kernel
def segment_table(vx, vy, voff, rad, height, width, table, sint, arc):
    """Per polyline segment: geometry and the half-planes bounding the pixels it must evaluate.

    A stroke's coverage is a function of the distance to its nearest segment.  Each segment
    evaluates the pixels of its quad: within ``R = r + 1/2`` of its line and, at a joint, on its
    side of the bisector of the two directions (the pixels nearer to it than to its neighbour);
    at a free end, up to ``R`` beyond the end (the round cap).  Adjacent quads share their
    bisector edge and tile the stroke, instead of whole capsules overlapping.  The clipping is
    valid while the bisectors at a segment's two ends do not meet within ``R`` of it
    (``L >= R (tan(theta_a / 2) + tan(theta_b / 2))``); at a joint where that fails for either
    segment, both evaluate their whole capsule there, so the minimum stays exact on tight turns.
    Also writes each stroke's ``sint`` record: first vertex, segment count and row range
    (``ylo > yhi`` for strokes off the canvas), and *arc*: the arc length from the stroke's
    first vertex at every vertex.  Serial, as the stroke flattening
    (:func:`~._curves_kernels.flatten_count`): a millisecond or two for a painting, less than
    a parallel launch costs beside the video pipeline's threads.
    """
    for s in range(voff.size - 1):
        v0 = voff[s]
        last = voff[s + 1] - 1
        reach = rad[s] + np.float32(0.5)
        xmin = ymin = np.float32(np.inf)
        xmax = ymax = np.float32(-np.inf)
        for k in range(v0, last + 1):
            xmin = min(xmin, vx[k])
            xmax = max(xmax, vx[k])
            ymin = min(ymin, vy[k])
            ymax = max(ymax, vy[k])
            table[k, AX] = vx[k]
            table[k, AY] = vy[k]
        lo = ceil_int(min(max(ymin - reach, -2.0), height + 1.0))
        hi = floor_int(min(max(ymax + reach, -2.0), height + 1.0))
        sint[s, 0] = v0
        sint[s, 1] = last - v0
        arc[v0] = 0.0
        if xmax + reach < 0 or xmin - reach > width - 1 or hi < 0 or lo > height - 1:
            sint[s, 2] = 0
            sint[s, 3] = -1
        else:
            sint[s, 2] = max(lo, 0)
            sint[s, 3] = min(hi, height - 1)
        for k in range(v0, last):  # directions; INV_UY temporarily holds "non-degenerate"
            dx = vx[k + 1] - vx[k]
            dy = vy[k + 1] - vy[k]
            length = math.sqrt(dx * dx + dy * dy)
            ok = length >= np.float32(1e-6)
            inv = np.float32(1.0) / length if ok else np.float32(0.0)
            row = table[k]
            row[UX] = dx * inv if ok else np.float32(1.0)
            row[UY] = dy * inv
            row[LEN] = length if ok else np.float32(0.0)
            row[INV_UY] = np.float32(1.0) if ok else np.float32(0.0)
            arc[k + 1] = arc[k] + row[LEN]
        for k in range(v0, last):  # CR_LO temporarily holds "bisector clipping is valid"
            valid = table[k, INV_UY] > 0
            t = 0.0
            if valid and k > v0:
                valid = table[k - 1, INV_UY] > 0
                t += _tan_half(table[k - 1, UX], table[k - 1, UY], table[k, UX], table[k, UY])
            if valid and k < last - 1:
                valid = table[k + 1, INV_UY] > 0
                t += _tan_half(table[k, UX], table[k, UY], table[k + 1, UX], table[k + 1, UY])
            table[k, CR_LO] = 1.0 if (valid and table[k, LEN] >= reach * t) else 0.0
        prev_valid = False
        for k in range(v0, last):
            ux = table[k, UX]
            uy = table[k, UY]
            ay = vy[k]
            by = vy[k + 1]
            valid = table[k, CR_LO] > 0
            next_valid = k < last - 1 and table[k + 1, CR_LO] > 0
            if abs(uy) > _TINY:  # |px uy - e ux| <= R  <=>  px in (e ux -+ R) / uy
                table[k, INV_UY] = 1.0 / uy
                table[k, CR_LO] = -reach if uy > 0 else reach
                table[k, CR_HI] = reach if uy > 0 else -reach
            else:  # horizontal: the row range already is |e| <= R
                table[k, INV_UY] = 0.0
                table[k, CR_LO] = 0.0
                table[k, CR_HI] = 0.0
            # rows of the quad: a clipped end spans its bisector between the lines |cross| = R,
            # i.e. the points a -+ R / cos(theta / 2) (-my, mx); a cap end spans its disc
            ext_a = reach
            ext_b = reach
            if prev_valid and valid:  # bisector through this segment's start: m . (p - a) >= 0
                mx = table[k - 1, UX] + ux
                my = table[k - 1, UY] + uy
                mn = math.sqrt(mx * mx + my * my)
                mx /= mn
                my /= mn
                _store_halfplane(table, k, S_INV, mx, my, 0.0)
                ext_a = reach * abs(mx) / (mx * ux + my * uy)
            else:  # round cap: u . (p - a) >= -R
                _store_halfplane(table, k, S_INV, ux, uy, -reach)
            if valid and next_valid:  # bisector through the end b (anchor b): -m . (p - b) >= 0
                mx = ux + table[k + 1, UX]
                my = uy + table[k + 1, UY]
                mn = math.sqrt(mx * mx + my * my)
                mx /= mn
                my /= mn
                _store_halfplane(table, k, E_INV, -mx, -my, 0.0)
                ext_b = reach * abs(mx) / (mx * ux + my * uy)
            else:  # -u . (p - b) >= -R
                _store_halfplane(table, k, E_INV, -ux, -uy, -reach)
            y_lo = min(ay - ext_a, by - ext_b) - _SLACK
            y_hi = max(ay + ext_a, by + ext_b) + _SLACK
            table[k, Y_LO] = min(max(y_lo, -2.0), height + 1.0)
            table[k, Y_HI] = min(max(y_hi, -2.0), height + 1.0)
            prev_valid = valid


@kernel
def _bounds(lo, hi, anchor_x, e, inv, ny, c):
    """Intersect [lo, hi] with a row's part of a stored half-plane (branch-free selects)."""
    q = c - ny * e
    bound = anchor_x + q * inv
    lo = max(lo, bound - _SLACK) if inv > 0 else lo
    hi = min(hi, bound + _SLACK) if inv < 0 else hi
    hi = -_BIG if (inv == 0 and q > _SLACK) else hi
    return lo, hi


@kernel
def _row_span(seg, end, yc, W):
    """Pixel columns [il, ih] that a segment (table row *seg*; *end*: the next row) evaluates in
    row *yc* (il > ih: none)."""
    ax = seg[AX]
    e = yc - seg[AY]
    iu = seg[INV_UY]
    eu = e * seg[UX]
    lo = ax + (eu + seg[CR_LO]) * iu if iu != 0 else -_BIG
    hi = ax + (eu + seg[CR_HI]) * iu if iu != 0 else _BIG
    lo, hi = _bounds(lo, hi, ax, e, seg[S_INV], seg[S_NY], seg[S_C])
    lo, hi = _bounds(lo, hi, end[AX], yc - end[AY], seg[E_INV], seg[E_NY], seg[E_C])
    il = ceil_int(min(max(lo, np.float32(-1.0)), np.float32(W)))
    ih = floor_int(max(min(hi, np.float32(W)), np.float32(-1.0)))
    return max(il, 0), min(ih, W - 1)


@kernel
def _coverage(d, r):
    """Overlap of the stroke's cross-section [d - r, d + r] with the pixel [-1/2, 1/2]."""
    return max(min(d + r, np.float32(0.5)) - max(d - r, np.float32(-0.5)), np.float32(0.0))


@parallel_kernel
def rasterize(planes, table, sint, sflt, band_ptr, band_items, band_perm, band_rows, texture, inv_bin, thickness,
              arc, head, fray, tone_max, textured, with_height, with_alpha):
    """Composite strokes over ``planes`` (``R, G, B[, height][, alpha]`` x H x W), in place.

    Per band and stroke: every segment writes the squared distance of the pixels of its quad
    (rows of the band) into a band buffer, keeping the minimum, so a stroke never overlaps itself;
    then each row is composited (and the buffer reset to "far") with ``a = coverage * opacity`` (:func:`_coverage`).  A stroke is
    ``sint[s] = (first vertex, segments, ylo, yhi)`` and ``sflt[s] = (r, opacity, R, G, B, toff,
    tprof, L)``; the records of strokes a few places ahead in the band are prefetched (the strokes of
    a band are scattered through memory, and waiting for them cost a quarter of the time).  With
    *textured*, the signed distance ``u`` to the nearest segment's line picks the entry
    ``(u + R) * inv_bin + toff`` (wrapped) of the stroke's row ``tprof`` of *texture*: (opacity
    factor, tone factor, ridge height, dryness) of its bristle there, and the arc length ``s``
    along the stroke (*arc* at the segment's start plus the projection on it; ``sflt[s, 7]`` is
    the stroke's length ``L``) scales the tone from *head* at the head to 1 at the tail and ends
    the bristle ``dryness * fray * min(r, L / 2)`` before the tip; *tone_max* is the largest
    ``|tone factor - 1|`` of the table.  ``with_height`` composites the stroke's height (a ``thickness`` plateau
    falling off over the outer third of the radius, plus the ridges) into plane 3, ``with_alpha``
    the coverage into the last plane.
    """
    H = planes.shape[1]
    W = planes.shape[2]
    n_bands = band_ptr.size - 1
    mask = np.uint64(texture.shape[1] - 1)
    alpha_plane = planes.shape[0] - 1
    one = np.float32(1.0)
    zero = np.float32(0.0)
    three = np.float32(3.0)
    for bi in prange(n_bands):
        b = band_perm[bi]
        r0 = b * band_rows
        r1 = min(H, r0 + band_rows)
        # one buffer, rows padded and the two parts offset, so that the rows of dist, side and
        # the canvas planes do not fall on the same L1 cache sets (4 KiB aliasing cost 3x here)
        wp = (W + 15) // 16 * 16
        if wp % 64 == 0:
            wp += 16
        n_buf = 3 if textured else 1
        buf = np.full(n_buf * (band_rows * wp + 48), _FAR, dtype=np.float32)
        dist = buf[:band_rows * wp].reshape((band_rows, wp))  # kept at _FAR between strokes
        side = buf[band_rows * wp + 48:2 * band_rows * wp + 48].reshape((band_rows, wp)) if textured else dist
        along = buf[2 * (band_rows * wp + 48):3 * band_rows * wp + 96].reshape((band_rows, wp)) if textured else dist
        row_lo = np.empty(band_rows, dtype=np.int64)
        row_hi = np.empty(band_rows, dtype=np.int64)
        first = band_ptr[b]
        stop = band_ptr[b + 1]
        for it in range(first, stop):
            if it + 16 < stop:
                ahead = band_items[it + 16]
                _prefetch(sint, ahead, 0)
                _prefetch(sflt, ahead, 0)
            if it + 6 < stop:
                ahead = band_items[it + 6]
                for k in range(sint[ahead, 0], sint[ahead, 0] + sint[ahead, 1] + 1):
                    _prefetch(table, k, 0)
            s = band_items[it]
            v0 = sint[s, 0]
            nseg = sint[s, 1]
            ya = max(r0, sint[s, 2])
            yb = min(r1 - 1, sint[s, 3])
            nrows = yb - ya + 1
            if nrows <= 0:
                continue
            lo_rows = row_lo[ya - r0:yb - r0 + 1]
            hi_rows = row_hi[ya - r0:yb - r0 + 1]
            for y in range(nrows):
                lo_rows[y] = W
                hi_rows[y] = -1
            for j in range(nseg):  # each segment's quad, row by row: squared distances, minimum
                seg = table[v0 + j]
                end = table[v0 + j + 1]
                j0 = max(ya, ceil_int(seg[Y_LO]))
                j1 = min(yb, floor_int(seg[Y_HI]))
                ux = seg[UX]
                uy = seg[UY]
                length = seg[LEN]
                arc0 = arc[v0 + j] if textured else zero
                for y in range(j0, j1 + 1):
                    il, ih = _row_span(seg, end, np.float32(y), W)
                    if il > ih:
                        continue
                    yy = np.uint64(y - r0)
                    row_lo[yy] = min(row_lo[yy], il)
                    row_hi[yy] = max(row_hi[yy], ih)
                    e = np.float32(y) - seg[AY]
                    px0 = np.float32(il) - seg[AX]
                    base = np.uint64(il)
                    if textured:
                        for x in range(ih - il + 1):
                            xi = base + np.uint64(x)
                            px = px0 + np.float32(x)
                            tu = px * ux + e * uy
                            t = min(max(tu, zero), length)
                            qx = px - t * ux
                            qy = e - t * uy
                            d2 = qx * qx + qy * qy
                            nearer = d2 < dist[yy, xi]
                            side[yy, xi] = px * uy - e * ux if nearer else side[yy, xi]
                            along[yy, xi] = arc0 + tu if nearer else along[yy, xi]
                            dist[yy, xi] = min(d2, dist[yy, xi])
                    else:
                        for x in range(ih - il + 1):
                            xi = base + np.uint64(x)
                            px = px0 + np.float32(x)
                            t = min(max(px * ux + e * uy, zero), length)
                            qx = px - t * ux
                            qy = e - t * uy
                            dist[yy, xi] = min(dist[yy, xi], qx * qx + qy * qy)
            r = sflt[s, 0]
            reach = r + np.float32(0.5)
            op = sflt[s, 1]
            cr = sflt[s, 2]
            cg = sflt[s, 3]
            cb = sflt[s, 4]
            t0 = sflt[s, 5]
            tex = texture[np.uint64(sflt[s, 6])]
            # a streak's colour offset per unit of tone: proportional to the colour for dark
            # paint, to its distance from white for light paint (w = max channel squared), scaled
            # down where the largest tone would leave [0, 1], so streaks never clip and average
            # to the paint's own colour (black and white paint stay put)
            w = max(cr, max(cg, cb))
            w *= w
            dr = (one - w) * cr + w * (one - cr)
            dg = (one - w) * cg + w * (one - cg)
            db = (one - w) * cb + w * (one - cb)
            fit = one
            if tone_max * dr > min(cr, one - cr):
                fit = min(fit, min(cr, one - cr) / (tone_max * dr))
            if tone_max * dg > min(cg, one - cg):
                fit = min(fit, min(cg, one - cg) / (tone_max * dg))
            if tone_max * db > min(cb, one - cb):
                fit = min(fit, min(cb, one - cb) / (tone_max * db))
            dr *= fit
            dg *= fit
            db *= fit
            # along the stroke, branch-free: tone contrast clip(h0 + h1 s, head, 1) (head at the
            # head, 1 at the tail) and bristle paint clip((tip - s - dry q) / (dry / 4) + f0, 0, 1)
            tip = sflt[s, 7] + r  # arc length of the tail's tip
            h1 = (one - head) / (tip + r)
            h0 = head + h1 * r
            dry = fray * min(r, np.float32(0.5) * sflt[s, 7])  # how far from the tip dry bristles stop
            inv_dry = np.float32(4.0) / dry if dry > 0 else zero
            f0 = zero if dry > 0 else one  # no fraying: every bristle reaches the tip
            for y in range(nrows):  # composite, row by row (indices unsigned: no wraparound code)
                hl = lo_rows[y]
                hr = hi_rows[y]
                if hl > hr:
                    continue
                yy = np.uint64(ya - r0 + y)
                py = np.uint64(ya + y)
                base = np.uint64(hl)
                for x in range(hr - hl + 1):
                    xi = base + np.uint64(x)
                    d = math.sqrt(dist[yy, xi])
                    cov = _coverage(d, r) * op
                    a = cov
                    rr = cr
                    gg = cg
                    bb = cb
                    if textured:
                        # across-stroke position: signed distance to the nearest segment's line,
                        # so streaks run straight on through the caps (the tip of a flat brush)
                        i = np.uint64((side[yy, xi] + reach) * inv_bin + t0) & mask
                        # along the stroke: streaks grow from the loaded head to the tail, where
                        # the driest bristles run out of paint before the tip (a ragged end)
                        sa = along[yy, xi]
                        fa = tex[i, 0]
                        fa *= min(max((tip - sa - dry * tex[i, 3]) * inv_dry + f0, zero), one)
                        a *= fa
                        k = (tex[i, 1] - one) * min(max(h0 + h1 * sa, head), one)
                        rr = cr + k * dr
                        gg = cg + k * dg
                        bb = cb + k * db
                    planes[0, py, xi] += a * (rr - planes[0, py, xi])
                    planes[1, py, xi] += a * (gg - planes[1, py, xi])
                    planes[2, py, xi] += a * (bb - planes[2, py, xi])
                    if with_height:
                        hs = thickness * min(one, three * (one - d / reach))
                        if textured:
                            hs += tex[i, 2]
                        planes[3, py, xi] += cov * (hs - planes[3, py, xi])
                    if with_alpha:
                        planes[alpha_plane, py, xi] += cov * (one - planes[alpha_plane, py, xi])
                    dist[yy, xi] = _FAR
