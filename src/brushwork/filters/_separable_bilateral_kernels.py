"""numba kernels of the xy-separable bilateral filter
(:func:`brushwork.filters.bilateral.xy_separable_bilateral_lab`), and the row normalisation that
the other bilateral passes (:mod:`._bilateral_kernels`) share.  The public functions validate,
allocate and call these; nothing here checks its arguments.

Layout: colour kernels work on planar ``(3, H, W)`` float32 arrays so the innermost loop runs
over contiguous pixels of one channel and LLVM can vectorize it (AVX2/AVX-512 gathers for the
range-weight lookup table).  Range weights come from a lookup table indexed by the squared
colour distance, because ``exp`` is scalar in numba on this project's machines (DESIGN.md).
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel, parallel_kernel, prange


@kernel(inline="always")
def normalize_row(acc, dst, y):
    """dst[:, y] = acc[:3] / acc[3]: the weighted sums of a bilateral pass, normalised."""
    for x in range(dst.shape[2]):
        inv = 1.0 / acc[3, x]
        dst[0, y, x] = acc[0, x] * inv
        dst[1, y, x] = acc[1, x] * inv
        dst[2, y, x] = acc[2, x] * inv


@kernel(inline="always")
def normalize_padded_row(acc, dst, cy, pad, w):
    """The same into row *cy* of a buffer with a border of *pad* pixels (columns pad .. pad+w)."""
    for x in range(w):
        inv = 1.0 / acc[3, x]
        cx = np.uint64(x + pad)
        dst[0, cy, cx] = acc[0, x] * inv
        dst[1, cy, cx] = acc[1, x] * inv
        dst[2, cy, cx] = acc[2, x] * inv


@parallel_kernel
def bilateral_rows(src, dst, spatial, lut, lut_scale):
    """One 1-D bilateral pass along x of a planar (3, H, W) image (replicated borders)."""
    _, h, w = src.shape
    r = (spatial.size - 1) // 2
    last = np.float32(lut.size - 1)  # clamp before the cast: no overflow
    for y in prange(h):
        # the row with r replicated pixels on each side, so neighbour x + k needs no clamping
        p = np.empty((3, w + 2 * r), dtype=np.float32)
        for i in range(w + 2 * r):
            xs = min(max(i - r, 0), w - 1)
            for c in range(3):
                p[c, i] = src[c, y, xs]
        acc = np.zeros((4, w), dtype=np.float32)
        for k in range(2 * r + 1):
            sk = spatial[k]
            for x in range(w):
                # unsigned indices: numba then skips negative-index wraparound, and the loads
                # stay contiguous vector loads instead of gathers (4x faster here)
                nx = np.uint64(x + k)
                cx = np.uint64(x + r)
                n0 = p[0, nx]
                n1 = p[1, nx]
                n2 = p[2, nx]
                d0 = n0 - p[0, cx]
                d1 = n1 - p[1, cx]
                d2 = n2 - p[2, cx]
                idx = np.uint64(min((d0 * d0 + d1 * d1 + d2 * d2) * lut_scale, last))
                wgt = sk * lut[idx]
                acc[0, x] += wgt * n0
                acc[1, x] += wgt * n1
                acc[2, x] += wgt * n2
                acc[3, x] += wgt
        normalize_row(acc, dst, y)


@parallel_kernel
def bilateral_cols(src, dst, spatial, lut, lut_scale):
    """One 1-D bilateral pass along y of a planar (3, H, W) image (replicated borders)."""
    _, h, w = src.shape
    r = (spatial.size - 1) // 2
    last = np.float32(lut.size - 1)  # clamp before the cast: no overflow
    for y in prange(h):
        acc = np.zeros((4, w), dtype=np.float32)
        for k in range(2 * r + 1):
            yy = min(max(y + k - r, 0), h - 1)
            sk = spatial[k]
            for x in range(w):
                n0 = src[0, yy, x]
                n1 = src[1, yy, x]
                n2 = src[2, yy, x]
                d0 = n0 - src[0, y, x]
                d1 = n1 - src[1, y, x]
                d2 = n2 - src[2, y, x]
                idx = np.uint64(min((d0 * d0 + d1 * d1 + d2 * d2) * lut_scale, last))
                wgt = sk * lut[idx]
                acc[0, x] += wgt * n0
                acc[1, x] += wgt * n1
                acc[2, x] += wgt * n2
                acc[3, x] += wgt
        normalize_row(acc, dst, y)
