"""numba kernels of Litwinowicz's (1997) painter: strokes grown from their centres until they
meet an edge (straight or curved along the tangent field), and the coverage of the strokes that
finds the holes left between them.

Imported lazily by :mod:`.litwinowicz` (and by the moments painter through it); nothing here
checks its arguments.  Arrays are C-contiguous float32 unless noted; coordinates are pixels
with centres on integers (``image[y, x]`` lies at ``(x, y)``).
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel, parallel_kernel, prange
from ._sampling_kernels import bilinear


@kernel
def _grow(cx, cy, dx, dy, half, mag, clip, threshold, step):
    """Distance a stroke grows from ``(cx, cy)`` along ``(dx, dy)``: up to *half*, stopping at
    the canvas border and, with *clip*, where the magnitude starts to fall after a value of at
    least *threshold* (Litwinowicz's edge test)."""
    h, w = mag.shape
    t = 0.0
    m_prev = bilinear(mag, cx, cy)
    while t < half:
        t_next = min(t + step, half)
        x = cx + t_next * dx
        y = cy + t_next * dy
        if x < -0.5 or y < -0.5 or x > w - 0.5 or y > h - 0.5:
            break
        m_next = bilinear(mag, x, y)
        if clip and m_next < m_prev and m_prev >= threshold:
            break
        t = t_next
        m_prev = m_next
    return t


@parallel_kernel
def grow_straight(cx, cy, dx, dy, half, mag, clip, threshold, step, t_neg, t_pos):
    """Both half-lengths of straight strokes grown from their centres (see :func:`_grow`)."""
    for i in prange(cx.size):
        x, y = np.float64(cx[i]), np.float64(cy[i])
        ux, uy = np.float64(dx[i]), np.float64(dy[i])
        t_pos[i] = _grow(x, y, ux, uy, half[i], mag, clip, threshold, step)
        t_neg[i] = _grow(x, y, -ux, -uy, half[i], mag, clip, threshold, step)


@kernel
def _trace(cx, cy, dx, dy, rc, rs, half, mag, tangent, clip, threshold, step, every, pts, row):
    """Follow the tangent field, turned by the angle whose cosine and sine are *rc*, *rs*, from
    ``(cx, cy)``, first along ``(dx, dy)``; store a control point every *every* steps (and the
    end) in ``pts[row]``; returns how many were stored."""
    h, w = mag.shape
    x, y = cx, cy
    ux, uy = dx, dy
    t = 0.0
    k = 0
    n = 0
    m_prev = bilinear(mag, x, y)
    moved = False
    while t < half:
        s = min(step, half - t)
        nx = x + s * ux
        ny = y + s * uy
        if nx < -0.5 or ny < -0.5 or nx > w - 0.5 or ny > h - 0.5:
            break
        m_next = bilinear(mag, nx, ny)
        if clip and m_next < m_prev and m_prev >= threshold:
            break
        x, y, t, m_prev = nx, ny, t + s, m_next
        moved = True
        k += 1
        if k % every == 0 and n < pts.shape[1] - 1:
            pts[row, n, 0] = x
            pts[row, n, 1] = y
            n += 1
            moved = False
        # next direction: the field's tangent at the nearest pixel, turned to continue forward
        ix = min(max(int(x + 0.5), 0), w - 1)
        iy = min(max(int(y + 0.5), 0), h - 1)
        fx = np.float64(tangent[iy, ix, 0])
        fy = np.float64(tangent[iy, ix, 1])
        tx = fx * rc - fy * rs
        ty = fx * rs + fy * rc
        if tx * ux + ty * uy < 0.0:
            tx, ty = -tx, -ty
        ux, uy = tx, ty
    if moved:
        pts[row, n, 0] = x
        pts[row, n, 1] = y
        n += 1
    return n


@parallel_kernel
def trace_curved(cx, cy, dx, dy, rot, half, mag, tangent, clip, threshold, step, every,
                 fwd, n_fwd, bwd, n_bwd):
    """Curved strokes: both halves traced along the tangent field turned by ``rot[i]`` radians
    (the stroke's angle perturbation; see :func:`_trace`)."""
    for i in prange(cx.size):
        x, y = np.float64(cx[i]), np.float64(cy[i])
        ux, uy = np.float64(dx[i]), np.float64(dy[i])
        rc, rs = math.cos(rot[i]), math.sin(rot[i])
        n_fwd[i] = _trace(x, y, ux, uy, rc, rs, half[i], mag, tangent, clip, threshold, step, every,
                          fwd, i)
        n_bwd[i] = _trace(x, y, -ux, -uy, rc, rs, half[i], mag, tangent, clip, threshold, step, every,
                          bwd, i)


@kernel
def assemble_curved(cx, cy, fwd, n_fwd, bwd, n_bwd, offsets, points):
    """Control points of each curved stroke: the backward half reversed, the centre, the forward
    half; a stroke that did not grow gets its centre twice (a dab)."""
    for i in range(cx.size):
        k = offsets[i]
        for j in range(n_bwd[i] - 1, -1, -1):
            points[k, 0] = bwd[i, j, 0]
            points[k, 1] = bwd[i, j, 1]
            k += 1
        points[k, 0] = cx[i]
        points[k, 1] = cy[i]
        k += 1
        for j in range(n_fwd[i]):
            points[k, 0] = fwd[i, j, 0]
            points[k, 1] = fwd[i, j, 1]
            k += 1
        if k == offsets[i] + 1:
            points[k, 0] = cx[i]
            points[k, 1] = cy[i]


# --------------------------------------------------------------------------- coverage


@kernel
def _interval(lo, hi, a, b):
    """Intersection of the interval ``[lo, hi]`` with ``[min(a, b), max(a, b)]``."""
    return max(lo, min(a, b)), min(hi, max(a, b))


@kernel
def _stamp(mask, ax, ay, bx, by, reach):
    """Mark the pixels whose centre lies within *reach* of the segment ``a b`` (a capsule).

    Each row meets the convex capsule in one interval: the union of its chords through the two
    end discs and through the swept rectangle, so only the pixels inside are touched.
    """
    h, w = mask.shape
    dx, dy = bx - ax, by - ay
    length = math.sqrt(dx * dx + dy * dy)
    ux, uy = (dx / length, dy / length) if length > 1e-9 else (1.0, 0.0)
    y0 = max(int(math.ceil(min(ay, by) - reach)), 0)
    y1 = min(int(math.floor(max(ay, by) + reach)), h - 1)
    big = 1e30
    for y in range(y0, y1 + 1):
        lo, hi = big, -big
        for cx, cy in ((ax, ay), (bx, by)):  # the end discs
            e = y - cy
            if e * e <= reach * reach:
                r = math.sqrt(reach * reach - e * e)
                lo, hi = min(lo, cx - r), max(hi, cx + r)
        if length > 1e-9:  # the rectangle: 0 <= along <= length and |across| <= reach
            e = y - ay
            rlo, rhi = -big, big
            if abs(ux) > 1e-12:
                rlo, rhi = _interval(rlo, rhi, ax - e * uy / ux, ax + (length - e * uy) / ux)
            elif not (0.0 <= e * uy <= length):
                rlo, rhi = big, -big
            if abs(uy) > 1e-12:
                rlo, rhi = _interval(rlo, rhi, ax + (e * ux - reach) / uy, ax + (e * ux + reach) / uy)
            elif abs(e * ux) > reach:
                rlo, rhi = big, -big
            if rlo <= rhi:
                lo, hi = min(lo, rlo), max(hi, rhi)
        if lo > hi:
            continue
        x0 = max(int(math.ceil(lo)), 0)
        x1 = min(int(math.floor(hi)), w - 1)
        for x in range(x0, x1 + 1):
            mask[y, x] = 1


@parallel_kernel
def coverage(points, offsets, radius, margin, mask):
    """``mask = 1`` where a pixel lies wholly under some stroke's control polyline swept by its
    radius less *margin* (a conservative test of full paint coverage; strokes thinner than two
    margins count their inner half, which overlapping neighbours fill).  Strokes run in
    parallel: concurrent writes all store the same 1, so their order does not matter."""
    for i in prange(offsets.size - 1):
        reach = max(radius[i] - margin, 0.5 * radius[i])  # thin strokes: their core
        a = offsets[i]
        b = offsets[i + 1]
        if b - a == 1:
            _stamp(mask, points[a, 0], points[a, 1], points[a, 0], points[a, 1], reach)
        for k in range(a, b - 1):
            _stamp(mask, points[k, 0], points[k, 1], points[k + 1, 0], points[k + 1, 1], reach)


@kernel
def hole_dabs(mask, reach_map, out):
    """Dabs (centre x, y and reach, rows of *out*; returns how many) covering the pixels where
    ``mask == 0``: a raster scan puts a dab half a reach below and right of each pixel still
    uncovered (so the dab lies over the hole rather than over the covered pixels before it) and
    marks the pixels within the reach (``reach_map`` at that pixel) of it.  *out* needs a row
    per uncovered pixel at most."""
    h, w = mask.shape
    m = 0
    for y in range(h):
        for x in range(w):
            if mask[y, x]:
                continue
            reach = np.float64(reach_map[y, x])
            cx = min(x + 0.5 * reach, w - 1.0)
            cy = min(y + 0.5 * reach, h - 1.0)
            out[m, 0] = cx
            out[m, 1] = cy
            out[m, 2] = reach
            m += 1
            mask[y, x] = 1
            _stamp(mask, cx, cy, cx, cy, reach)
    return m
