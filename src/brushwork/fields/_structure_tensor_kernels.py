"""numba kernels of :mod:`brushwork.fields.structure_tensor`, parallel over rows: the tensor
from gradients and its eigen-analysis.

The public functions validate their inputs, allocate the outputs and call these; nothing here
checks arguments.  All arrays are C-contiguous float32 unless noted.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import parallel_kernel, prange

_TINY = 1e-30  # squared length below which a vector counts as zero


@parallel_kernel
def tensor_from_gradients(gx, gy, out):
    """out[y, x] = [sum_c gx^2, sum_c gx*gy, sum_c gy^2]; gx, gy are (H, W, C)."""
    h, w, c = gx.shape
    for y in prange(h):
        for x in range(w):
            e = np.float32(0.0)
            f = np.float32(0.0)
            g = np.float32(0.0)
            for k in range(c):
                a = gx[y, x, k]
                b = gy[y, x, k]
                e += a * a
                f += a * b
                g += b * b
            out[y, x, 0] = e
            out[y, x, 1] = f
            out[y, x, 2] = g


@parallel_kernel
def tensor_eigen(tensor, lam1, lam2, tangent, aniso):
    """Closed-form eigen-analysis of symmetric 2x2 tensors [E, F, G], computed in float64.

    lam1 >= lam2 >= 0 (negative rounding clamped), tangent = unit minor eigenvector,
    (1, 0) where the tensor is isotropic (E == G and F == 0), aniso = (lam1 - lam2)/(lam1 + lam2).
    """
    h, w, _ = tensor.shape
    for y in prange(h):
        for x in range(w):
            e = np.float64(tensor[y, x, 0])
            f = np.float64(tensor[y, x, 1])
            g = np.float64(tensor[y, x, 2])
            d = e - g
            root = math.sqrt(d * d + 4.0 * f * f)
            tr = e + g
            l1 = 0.5 * (tr + root)
            det = e * g - f * f
            # l2 from the determinant: no cancellation when the tensor is nearly rank 1.
            l2 = det / l1 if l1 > 0.0 else 0.5 * (tr - root)
            if l2 < 0.0:
                l2 = 0.0
            if l1 < l2:
                l1 = l2
            lam1[y, x] = l1
            lam2[y, x] = l2
            # Minor eigenvector: a row of (A - l1 I), the larger one for accuracy, with the sign
            # of the tutorial's v2 = (l1 - E, -F).
            if g >= e:
                vx = 0.5 * (g - e + root)  # = l1 - E
                vy = -f
            else:
                vx = f
                vy = 0.5 * (g - e - root)  # = l2 - E
                if f < 0.0:
                    vx = -vx
                    vy = -vy
            n2 = vx * vx + vy * vy
            if n2 > _TINY:
                inv = 1.0 / math.sqrt(n2)
                tangent[y, x, 0] = vx * inv
                tangent[y, x, 1] = vy * inv
            else:
                tangent[y, x, 0] = 1.0
                tangent[y, x, 1] = 0.0
            if tr > 1e-20:
                a = root / tr
                aniso[y, x] = a if a < 1.0 else 1.0
            else:
                aniso[y, x] = 0.0
