"""numba kernels of :mod:`.curves`: every stroke's curve as cubic Bezier segments, and those
flattened to polylines (Wang's bound), in parallel over the strokes.

:func:`curve_segment` (the Bezier form of one segment of each curve kind) and
:func:`bezier_pieces` are also called by the relaxation kernels, which flatten one trial
stroke at a time; :func:`ceil_int` and :func:`floor_int` by the renderer.  Nothing here checks
its arguments.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel, parallel_kernel, prange


@kernel
def ceil_int(x):
    """ceil of a float of moderate size as an int (without a libm call)."""
    i = int(x)
    return i + 1 if i < x else i


@kernel
def floor_int(x):
    """floor of a float of moderate size as an int (without a libm call)."""
    i = int(x)
    return i - 1 if i > x else i


POLYLINE, CATMULL_ROM, BSPLINE = 0, 1, 2  # curves.CURVES


@kernel
def _knot(distance, alpha):
    """Knot spacing ``distance ** alpha`` (the centripetal 0.5 without a pow call)."""
    if alpha == 0.5:
        return math.sqrt(distance)
    return distance ** alpha


@kernel
def curve_segment(points, base, m, kind, alpha, j):
    """Cubic Bezier control points (8 floats) of segment *j* of one stroke (see curves.py).

    Segment j joins P_j and P_j+1 (B-spline: the curve between the knots of P_j and P_j+1);
    every kind uses the neighbours P_j-1 and P_j+2, mirrored at the stroke's ends.
    """
    if m == 1:
        x = np.float64(points[base, 0])
        y = np.float64(points[base, 1])
        return x, y, x, y, x, y, x, y
    x1, y1 = np.float64(points[base + j, 0]), np.float64(points[base + j, 1])
    x2, y2 = np.float64(points[base + j + 1, 0]), np.float64(points[base + j + 1, 1])
    if kind == POLYLINE or m == 2:
        return (x1, y1, x1 + (x2 - x1) / 3, y1 + (y2 - y1) / 3, x2 - (x2 - x1) / 3, y2 - (y2 - y1) / 3,
                x2, y2)
    if j > 0:  # neighbours; mirrored phantom points 2 P0 - P1 and 2 Pm-1 - Pm-2 at the ends
        x0, y0 = np.float64(points[base + j - 1, 0]), np.float64(points[base + j - 1, 1])
    else:
        x0, y0 = 2 * x1 - x2, 2 * y1 - y2
    if j + 2 <= m - 1:
        x3, y3 = np.float64(points[base + j + 2, 0]), np.float64(points[base + j + 2, 1])
    else:
        x3, y3 = 2 * x2 - x1, 2 * y2 - y1
    if kind == BSPLINE:  # uniform cubic B-spline segment of (P_j-1, P_j, P_j+1, P_j+2)
        return ((x0 + 4 * x1 + x2) / 6, (y0 + 4 * y1 + y2) / 6, (2 * x1 + x2) / 3, (2 * y1 + y2) / 3,
                (x1 + 2 * x2) / 3, (y1 + 2 * y2) / 3, (x1 + 4 * x2 + x3) / 6, (y1 + 4 * y2 + y3) / 6)
    length = math.sqrt((x2 - x1) ** 2 + (y2 - y1) ** 2)
    if length < 1e-6:
        return x1, y1, x1, y1, x2, y2, x2, y2
    dt1 = _knot(length, alpha)
    dt0 = _knot(math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2), alpha)
    dt2 = _knot(math.sqrt((x3 - x2) ** 2 + (y3 - y2) ** 2), alpha)
    if dt0 < 1e-6:
        dt0 = dt1
    if dt2 < 1e-6:
        dt2 = dt1
    t1x = ((x1 - x0) / dt0 - (x2 - x0) / (dt0 + dt1) + (x2 - x1) / dt1) * dt1
    t1y = ((y1 - y0) / dt0 - (y2 - y0) / (dt0 + dt1) + (y2 - y1) / dt1) * dt1
    t2x = ((x2 - x1) / dt1 - (x3 - x1) / (dt1 + dt2) + (x3 - x2) / dt2) * dt1
    t2y = ((y2 - y1) / dt1 - (y3 - y1) / (dt1 + dt2) + (y3 - y2) / dt2) * dt1
    return x1, y1, x1 + t1x / 3, y1 + t1y / 3, x2 - t2x / 3, y2 - t2y / 3, x2, y2


@kernel
def bezier_pieces(b0x, b0y, b1x, b1y, b2x, b2y, b3x, b3y, tol):
    """Wang's bound: chords of 1/k of the parameter stay within *tol* of the cubic."""
    d2 = max((b0x - 2 * b1x + b2x) ** 2 + (b0y - 2 * b1y + b2y) ** 2,
             (b1x - 2 * b2x + b3x) ** 2 + (b1y - 2 * b2y + b3y) ** 2)
    k = math.sqrt(0.75 * math.sqrt(d2) / tol)
    return min(max(ceil_int(min(k, 512.0)), 1), 512)


@parallel_kernel
def bezier_fill(points, offsets, curve, seg_off, alpha, out):
    """Bezier control points ``out (S, 4, 2)`` of every segment of every stroke."""
    for s in prange(offsets.size - 1):
        base = offsets[s]
        m = offsets[s + 1] - base
        for j in range(seg_off[s + 1] - seg_off[s]):
            c = curve_segment(points, base, m, curve[s], alpha, j)
            g = seg_off[s] + j
            for q in range(4):
                out[g, q, 0] = c[2 * q]
                out[g, q, 1] = c[2 * q + 1]


@kernel
def flatten_count(points, offsets, curve, nseg, alpha, tol, count):
    """Number of polyline vertices of each stroke (all segments' pieces + the end point).

    Serial, as :func:`flatten_fill`: a painting's strokes are flattened in about a
    millisecond, and in the video pipeline, where the decoding, flow and encoding threads
    hold the other core, a parallel launch cost more than that (2.5 ms a call, 3-6 calls a
    frame); ``jit.sized``'s serial twin was a rounding off the parallel compile."""
    for s in range(offsets.size - 1):
        base = offsets[s]
        m = offsets[s + 1] - base
        total = 1
        for j in range(nseg[s]):
            c = curve_segment(points, base, m, curve[s], alpha, j)
            total += bezier_pieces(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], tol[s])
        count[s] = total


@kernel
def flatten_fill(points, offsets, curve, nseg, alpha, tol, voff, vx, vy):
    """Vertices of each stroke's polyline at ``voff`` (as counted by :func:`flatten_count`;
    serial for the same reason)."""
    for s in range(offsets.size - 1):
        base = offsets[s]
        m = offsets[s + 1] - base
        k = voff[s]
        c = curve_segment(points, base, m, curve[s], alpha, 0)
        for j in range(nseg[s]):
            c = curve_segment(points, base, m, curve[s], alpha, j)
            n = bezier_pieces(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], tol[s])
            for i in range(n):
                t = i / n
                u = 1.0 - t
                w0 = u * u * u
                w1 = 3.0 * u * u * t
                w2 = 3.0 * u * t * t
                w3 = t * t * t
                vx[k] = w0 * c[0] + w1 * c[2] + w2 * c[4] + w3 * c[6]
                vy[k] = w0 * c[1] + w1 * c[3] + w2 * c[5] + w3 * c[7]
                k += 1
        vx[k] = c[6]
        vy[k] = c[7]


# Columns of the segment table, one row per polyline vertex (a stroke's last row holds only AX, AY).
