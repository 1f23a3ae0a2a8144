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
