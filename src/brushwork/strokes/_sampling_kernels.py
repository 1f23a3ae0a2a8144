"""numba kernels that sample images at sub-pixel positions, shared by the painters
(Haeberli, Litwinowicz, moments, pen and ink) and the stroke video methods.

Imported lazily; nothing here checks its arguments.  Coordinates are pixels with centres on
integers (``image[y, x]`` lies at ``(x, y)``); samples are clamped to the border pixels.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel, parallel_kernel, prange


@kernel
def bilinear(a, x, y):
    """Bilinear sample of the 2-D array *a* at ``(x, y)``, clamped to the border pixels."""
    h, w = a.shape
    x = min(max(x, 0.0), w - 1.0)
    y = min(max(y, 0.0), h - 1.0)
    x0 = min(int(x), w - 2) if w > 1 else 0
    y0 = min(int(y), h - 2) if h > 1 else 0
    fx = x - x0
    fy = y - y0
    x1 = min(x0 + 1, w - 1)
    y1 = min(y0 + 1, h - 1)
    top = a[y0, x0] + fx * (a[y0, x1] - a[y0, x0])
    bot = a[y1, x0] + fx * (a[y1, x1] - a[y1, x0])
    return top + fy * (bot - top)


@parallel_kernel
def sample_rgb(img, xs, ys, out):
    """``out[i] = img(xs[i], ys[i])``, bilinear, for an ``(H, W, 3)`` image (exact at pixel centres)."""
    h, w, _ = img.shape
    for i in prange(xs.size):
        x = min(max(np.float64(xs[i]), 0.0), w - 1.0)
        y = min(max(np.float64(ys[i]), 0.0), h - 1.0)
        x0 = min(int(x), max(w - 2, 0))
        y0 = min(int(y), max(h - 2, 0))
        x1 = min(x0 + 1, w - 1)
        y1 = min(y0 + 1, h - 1)
        fx = x - x0
        fy = y - y0
        for c in range(3):
            top = img[y0, x0, c] + fx * (img[y0, x1, c] - img[y0, x0, c])
            bot = img[y1, x0, c] + fx * (img[y1, x1, c] - img[y1, x0, c])
            out[i, c] = top + fy * (bot - top)
