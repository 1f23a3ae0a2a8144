"""numba kernel of :mod:`brushwork.fields.lic`: line integral convolution, parallel over rows.

The public function validates its inputs, allocates the output and calls it; nothing here
checks arguments.  All arrays are C-contiguous float32 unless noted.
"""

from __future__ import annotations

import numpy as np

from ..jit import parallel_kernel, prange

_TINY = 1e-30  # squared length below which a vector counts as zero


@parallel_kernel
def lic(fx, fy, noise, length, out):
    """Line integral convolution with a box kernel along stream lines of a unit (or zero) field.

    Stream lines start at each pixel centre in both directions and are traced with midpoint
    (RK2) steps of one pixel, the field sampled at the nearest pixel; each sample is flipped
    to agree with the previous step (orientation fields are defined up to sign).  Tracing
    stops at zero vectors and at the border.  Noise is sampled bilinearly.
    """
    h, w = noise.shape
    for y in prange(h):
        for x in range(w):
            acc = np.float32(noise[y, x])
            count = 1
            for direction in (1.0, -1.0):
                px = np.float32(x)
                py = np.float32(y)
                vx = fx[y, x] * np.float32(direction)
                vy = fy[y, x] * np.float32(direction)
                if vx * vx + vy * vy <= _TINY:
                    break
                for _ in range(length):
                    # first stage at p, aligned with the previous step
                    ix = int(px + 0.5)
                    iy = int(py + 0.5)
                    ax = fx[iy, ix]
                    ay = fy[iy, ix]
                    if ax * ax + ay * ay <= _TINY:
                        break
                    if ax * vx + ay * vy < 0.0:
                        ax = -ax
                        ay = -ay
                    mx = px + np.float32(0.5) * ax
                    my = py + np.float32(0.5) * ay
                    if mx < -0.5 or my < -0.5 or mx >= w - 0.5 or my >= h - 0.5:
                        break
                    ix = int(mx + 0.5)
                    iy = int(my + 0.5)
                    bx = fx[iy, ix]
                    by = fy[iy, ix]
                    if bx * bx + by * by <= _TINY:
                        bx = ax
                        by = ay
                    elif bx * ax + by * ay < 0.0:
                        bx = -bx
                        by = -by
                    px += bx
                    py += by
                    if px < 0.0 or py < 0.0 or px > w - 1 or py > h - 1:
                        break
                    vx = bx
                    vy = by
                    # bilinear noise sample
                    x0 = min(int(px), w - 2) if w > 1 else 0
                    y0 = min(int(py), h - 2) if h > 1 else 0
                    ux = px - x0
                    uy = py - y0
                    x1 = min(x0 + 1, w - 1)
                    y1 = min(y0 + 1, h - 1)
                    top = noise[y0, x0] * (1 - ux) + noise[y0, x1] * ux
                    bot = noise[y1, x0] * (1 - ux) + noise[y1, x1] * ux
                    acc += top * (1 - uy) + bot * uy
                    count += 1
            out[y, x] = acc / count
