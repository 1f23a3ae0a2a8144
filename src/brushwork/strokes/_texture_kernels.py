"""numba kernel of :mod:`.texture`: the bump mapping of Hertzmann's Fast Paint Texture (2002),
parallel over rows (imported lazily).  Nothing here checks its arguments.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import parallel_kernel, prange


@parallel_kernel
def light(rgb, height, out, scale, lx, ly, lz, hx, hy, hz, ambient, specular, spec_lut, spec_flat):
    """Bump-map planar *rgb* ``(3, H, W)`` with *height*; write interleaved *out* ``(H, W, 3)``.

    Normal ``N ~ (-scale dh/dx, -scale dh/dy, 1)`` (central differences, edges replicated);
    diffuse ``ambient + (1 - ambient) max(N.L, 0)`` divided by its flat value, plus
    ``specular * max((N.H)^n - (z.H)^n, 0)`` from the lookup table *spec_lut* over ``N.H``.
    A flat height field therefore leaves the colours exactly as they are.
    """
    H = rgb.shape[1]
    W = rgb.shape[2]
    flat = ambient + (1 - ambient) * lz
    last = spec_lut.size - 1
    half = np.float32(0.5) * scale
    for y in prange(H):
        ym = max(y - 1, 0)
        yp = min(y + 1, H - 1)
        fy = half if (yp - ym) == 2 else scale
        for x in range(W):
            xm = max(x - 1, 0)
            xp = min(x + 1, W - 1)
            fx = half if (xp - xm) == 2 else scale
            nx = -(height[y, xp] - height[y, xm]) * fx
            ny = -(height[yp, x] - height[ym, x]) * fy
            inv = np.float32(1.0) / math.sqrt(nx * nx + ny * ny + 1)
            ndl = (nx * lx + ny * ly + lz) * inv
            diffuse = (ambient + (1 - ambient) * max(ndl, np.float32(0.0))) / flat
            ndh = max((nx * hx + ny * hy + hz) * inv, np.float32(0.0))
            spec = specular * max(spec_lut[np.uint64(min(ndh * last + np.float32(0.5), last))] - spec_flat,
                                  np.float32(0.0))
            for c in range(3):
                out[y, x, c] = min(max(rgb[c, y, x] * diffuse + spec, np.float32(0.0)), np.float32(1.0))
