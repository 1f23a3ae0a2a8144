"""numba kernels of the stroke video bookkeeping (:mod:`brushwork.video._stroke_video`).

- :func:`big_centroids`: the centroids of the Delaunay triangles (OpenCV's flat triangle list)
  that lie on the canvas and are larger than an area, in one pass over the list: the NumPy
  version (reshape, float64 copy, a mask of the inside test, the areas) cost 3-4 ms per call
  for 40 000 triangles at 640 x 272, and Litwinowicz's births call it once per subdivision
  pass and layer.
- :func:`thin_in_order`: the deaths by density of :func:`~._stroke_video.thin_out`, the
  points visited in their random order.

Nothing here checks its arguments.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel


@kernel
def big_centroids(tri, w, h, min_area, out):
    """Centroids ``out[:k]`` (float64 ``(m, 2)``) of the triangles of *tri* (float32 rows
    ``x0 y0 x1 y1 x2 y2``) with every vertex on the canvas ``[-0.5, w - 0.5] x [-0.5, h - 0.5]``
    (a hundredth of a pixel of tolerance; the outer virtual vertices of OpenCV's subdivision
    lie far outside) and an area above *min_area*; returns *k*."""
    k = 0
    xlo, xhi = -0.51, w - 0.49
    ylo, yhi = -0.51, h - 0.49
    for i in range(tri.shape[0]):
        x0 = np.float64(tri[i, 0])
        y0 = np.float64(tri[i, 1])
        x1 = np.float64(tri[i, 2])
        y1 = np.float64(tri[i, 3])
        x2 = np.float64(tri[i, 4])
        y2 = np.float64(tri[i, 5])
        if not (xlo <= x0 <= xhi and xlo <= x1 <= xhi and xlo <= x2 <= xhi):
            continue
        if not (ylo <= y0 <= yhi and ylo <= y1 <= yhi and ylo <= y2 <= yhi):
            continue
        area = 0.5 * abs((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0))
        if area > min_area:
            out[k, 0] = (x0 + x1 + x2) / 3.0
            out[k, 1] = (y0 + y1 + y2) / 3.0
            k += 1
    return k


@kernel
def thin_in_order(order, starts, neighbours, keep):
    """Death by density in a given order: point ``order[k]`` dies (``keep`` set False) when
    one of its neighbours ``neighbours[starts[i]:starts[i + 1]]`` is still alive when its
    turn comes (the loop of :func:`~._stroke_video.thin_out`, one compiled pass: in Python it
    cost 3-7 ms a frame and layer for a painting's thousands of close pairs)."""
    for k in range(order.shape[0]):
        i = order[k]
        for j in range(starts[i], starts[i + 1]):
            if keep[neighbours[j]]:
                keep[i] = False
                break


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
        cx = min(max(int(np.floor((xy[i, 0] - x0) / cell)), 0), gw - 1)
        cy = min(max(int(np.floor((xy[i, 1] - y0) / cell)), 0), gh - 1)
        cid[i] = cy * gw + cx
        starts[cid[i] + 1] += 1
    for c in range(1, starts.shape[0]):
        starts[c] += starts[c - 1]
    fill = starts[:-1].copy()
    for i in range(n):
        members[fill[cid[i]]] = i
        fill[cid[i]] += 1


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
        if not keep[i]:
            continue
        px, py = xy[i, 0], xy[i, 1]
        cx = min(max(int(np.floor((px - x0) / cell)), 0), gw - 1)
        cy = min(max(int(np.floor((py - y0) / cell)), 0), gh - 1)
        close = False
        for gy in range(max(cy - 1, 0), min(cy + 2, gh)):
            for gx in range(max(cx - 1, 0), min(cx + 2, gw)):
                c = gy * gw + gx
                for m in range(starts[c], starts[c + 1]):
                    j = members[m]
                    if j == i or not keep[j] or (earlier and j > i):
                        continue
                    dx, dy = xy[j, 0] - px, xy[j, 1] - py
                    if dx * dx + dy * dy <= r2:
                        close = True
                        break
                if close:
                    break
            if close:
                break
        if close:
            keep[i] = False
            died += 1
    return died


@kernel
def near_on_grid(q, xy, x0, y0, cell, gw, gh, starts, members, r2, out):
    """``out[k]``: whether a point of *xy* (bucketed by :func:`grid_cells`, cells at least
    the distance wide) lies closer than ``sqrt(r2)`` to ``q[k]``."""
    for k in range(q.shape[0]):
        px, py = q[k, 0], q[k, 1]
        cx = min(max(int(np.floor((px - x0) / cell)), 0), gw - 1)
        cy = min(max(int(np.floor((py - y0) / cell)), 0), gh - 1)
        hit = False
        for gy in range(max(cy - 1, 0), min(cy + 2, gh)):
            for gx in range(max(cx - 1, 0), min(cx + 2, gw)):
                c = gy * gw + gx
                for m in range(starts[c], starts[c + 1]):
                    j = members[m]
                    dx, dy = xy[j, 0] - px, xy[j, 1] - py
                    if dx * dx + dy * dy < r2:
                        hit = True
                        break
                if hit:
                    break
            if hit:
                break
        out[k] = hit
