"""numba kernels of the stroke video bookkeeping (:mod:`brushwork.video._stroke_video`).

- :func:`grid_cells`, :func:`thin_on_grid`, :func:`near_on_grid`: the points bucketed into
  cells at least a distance wide, the deaths by density of :func:`~._stroke_video.thin_out`
  (points visited in their random order) and the births' distance tests on them
  (:class:`~._stroke_video.PointGrid`).
- :func:`merge_boxes`: the overlapping boxes of :func:`~._stroke_video.paint_boxes` merged.
- :func:`mark_stroke_blocks`: the blocks of a grid that strokes may paint (the gap dabs of
  :func:`~._stroke_video.gap_dabs` under fading strokes).

Nothing here checks its arguments.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel


@kernel
def _cell(v, v0, cell, n):
    """The cell (of *n* along the axis) of coordinate *v*, the nearest border cell outside."""
    return min(max(int(np.floor((v - v0) / cell)), 0), n - 1)


@kernel
def grid_cells(xy, x0, y0, cell, gw, gh, starts, members):
    """Bucket the points *xy* ``(n, 2)`` into the ``gh x gw`` cells of side *cell* from
    ``(x0, y0)`` (points outside go to the nearest border cell): the points of cell ``c``
    are ``members[starts[c]:starts[c + 1]]``, in increasing index (a counting sort)."""
    n = xy.shape[0]
    cid = np.empty(n, np.int64)
    for c in range(starts.shape[0]):
        starts[c] = 0
    for i in range(n):
        cid[i] = _cell(xy[i, 1], y0, cell, gh) * gw + _cell(xy[i, 0], x0, cell, gw)
        starts[cid[i] + 1] += 1
    for c in range(1, starts.shape[0]):
        starts[c] += starts[c - 1]
    fill = starts[:-1].copy()
    for i in range(n):
        members[fill[cid[i]]] = i
        fill[cid[i]] += 1


@kernel
def _close_on_grid(xy, px, py, skip, x0, y0, cell, gw, gh, starts, members, r2, keep, earlier,
                   strict):
    """Whether a point of *xy* lies within ``sqrt(r2)`` of ``(px, py)`` (closer than, with
    *strict*), looking in the 3 x 3 cells around it: not *skip*, not one whose ``keep`` is
    False and, with *earlier*, of an index below *skip*."""
    cx, cy = _cell(px, x0, cell, gw), _cell(py, y0, cell, gh)
    last = skip if earlier else xy.shape[0]
    for gy in range(max(cy - 1, 0), min(cy + 2, gh)):
        for gx in range(max(cx - 1, 0), min(cx + 2, gw)):
            c = gy * gw + gx
            for m in range(starts[c], starts[c + 1]):
                j = members[m]
                if j > last:  # (members ascend within a cell: the rest are later still)
                    break
                if j == skip or not keep[j]:
                    continue
                dx, dy = xy[j, 0] - px, xy[j, 1] - py
                d2 = dx * dx + dy * dy
                if d2 < r2 if strict else d2 <= r2:
                    return True
    return False


@kernel
def thin_on_grid(xy, order, x0, y0, cell, gw, gh, starts, members, r2, earlier, keep):
    """Deaths by density on a :func:`grid_cells` grid (cells at least the distance wide, so
    a point's neighbours lie in its 3 x 3 cells): point ``order[k]`` dies (``keep`` False)
    when a point still alive lies within ``sqrt(r2)`` of it -- any such point, or with
    *earlier* only points of a smaller index (which are decided before it).  Returns the
    number of points that died."""
    died = 0
    for k in range(order.shape[0]):
        i = order[k]
        if keep[i] and _close_on_grid(xy, xy[i, 0], xy[i, 1], i, x0, y0, cell, gw, gh, starts,
                                      members, r2, keep, earlier, False):
            keep[i] = False
            died += 1
    return died


@kernel
def near_on_grid(q, xy, x0, y0, cell, gw, gh, starts, members, r2, out):
    """``out[k]``: whether a point of *xy* (bucketed by :func:`grid_cells`, cells at least
    the distance wide) lies closer than ``sqrt(r2)`` to ``q[k]``."""
    every = np.ones(xy.shape[0], np.bool_)
    for k in range(q.shape[0]):
        out[k] = _close_on_grid(xy, q[k, 0], q[k, 1], -1, x0, y0, cell, gw, gh, starts,
                                members, r2, every, False, True)


@kernel
def merge_boxes(boxes, cost):
    """Merge the boxes ``(n, 4)`` ``(y0, x0, y1, x1)`` in place, in passes until none merges:
    each box in turn joins the first kept box it overlaps whose union is not larger than
    both plus *cost* pixels, else it is kept; returns the number kept (``boxes[:m]``).  (A
    frame's hundreds of specks cost 5 ms a frame in the same loop in Python.)"""
    n = boxes.shape[0]
    merged = True
    while merged:
        merged = False
        m = 0  # the boxes kept in this pass: boxes[:m] (m <= i: read before written)
        for i in range(n):
            b0, b1, b2, b3 = boxes[i, 0], boxes[i, 1], boxes[i, 2], boxes[i, 3]
            joined = False
            for j in range(m):
                o0, o1, o2, o3 = boxes[j, 0], boxes[j, 1], boxes[j, 2], boxes[j, 3]
                if b0 < o2 and o0 < b2 and b1 < o3 and o1 < b3:
                    u0, u1, u2, u3 = min(o0, b0), min(o1, b1), max(o2, b2), max(o3, b3)
                    if (u2 - u0) * (u3 - u1) <= (o2 - o0) * (o3 - o1) + (b2 - b0) * (b3 - b1) \
                            + cost:
                        boxes[j, 0], boxes[j, 1], boxes[j, 2], boxes[j, 3] = u0, u1, u2, u3
                        merged = True
                        joined = True
                        break
            if not joined:
                boxes[m, 0], boxes[m, 1], boxes[m, 2], boxes[m, 3] = b0, b1, b2, b3
                m += 1
        n = m
    return n


@kernel
def _mark_square(out, by, bx, g):
    """Set the blocks of *out* within *g* of block ``(by, bx)`` (clipped to the grid)."""
    gh, gw = out.shape
    for y in range(max(by - g, 0), min(by + g + 1, gh)):
        for x in range(max(bx - g, 0), min(bx + g + 1, gw)):
            out[y, x] = True


@kernel
def mark_stroke_blocks(points, offsets, radius, chosen, block, out):
    """Mark in *out* (a grid of blocks of *block* pixels) the blocks the *chosen* strokes may
    paint: each stroke's points along its control polygon, a radius apart (and its last
    point), the blocks within ``ceil(radius / block) + 1`` of theirs."""
    gh, gw = out.shape
    for i in range(chosen.shape[0]):
        if not chosen[i]:
            continue
        r = np.float64(radius[i])
        g = int(np.ceil(r / block)) + 1
        a, b = offsets[i], offsets[i + 1]
        for k in range(a, b):
            x0, y0 = np.float64(points[k, 0]), np.float64(points[k, 1])
            if k == b - 1:
                steps, dx, dy = 1, 0.0, 0.0
            else:
                dx = np.float64(points[k + 1, 0]) - x0
                dy = np.float64(points[k + 1, 1]) - y0
                steps = max(int(np.ceil(np.hypot(dx, dy) / r)), 1)
            for s in range(steps):
                t = s / steps
                bx = min(max(int(np.floor((x0 + t * dx + 1.0) / block)), 0), gw - 1)
                by = min(max(int(np.floor((y0 + t * dy + 1.0) / block)), 0), gh - 1)
                _mark_square(out, by, bx, g)
