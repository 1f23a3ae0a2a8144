"""numba kernel of :mod:`brushwork.fields.etf`: one filtering pass of the edge tangent flow
(Kang et al. 2007), parallel over rows.

The public function validates its inputs, allocates the outputs and calls it; nothing here
checks arguments.  All arrays are C-contiguous float32 unless noted.
"""

from __future__ import annotations

import numpy as np

from ..jit import parallel_kernel, prange

_TINY = 1e-30  # squared length below which a vector counts as zero


@parallel_kernel
def etf_pass(tx, ty, p, q, dys, hws, out_x, out_y):
    """One ETF filtering pass (Kang et al. 2007) over the neighbourhood {(dy, dx): |dx| <= hws[i]}.

    Each neighbour y of x contributes  w_m(x, y) * (t(x) . t(y)) * t(y), which is
    phi * w_d * w_m * t(y) of the paper; w_m = 1 / (1 + p[x] q[y]) with p = exp(2 eta g),
    q = exp(-2 eta g), i.e. (1 + tanh(eta (g(y) - g(x)))) / 2.  Neighbours outside the image
    are left out.  A zero centre vector borrows the direction of its strongest non-zero
    neighbour (largest g, i.e. smallest q) as reference; with none it stays zero.
    """
    h, w = tx.shape
    nd = dys.shape[0]
    for y in prange(h):
        for x in range(w):
            cx = tx[y, x]
            cy = ty[y, x]
            if cx * cx + cy * cy <= _TINY:
                best = np.float32(np.inf)
                found = False
                for i in range(nd):
                    yy = y + dys[i]
                    if yy < 0 or yy >= h:
                        continue
                    x0 = max(0, x - hws[i])
                    x1 = min(w - 1, x + hws[i])
                    for xx in range(x0, x1 + 1):
                        ax = tx[yy, xx]
                        ay = ty[yy, xx]
                        if ax * ax + ay * ay > _TINY and q[yy, xx] < best:
                            best = q[yy, xx]
                            cx = ax
                            cy = ay
                            found = True
                if not found:
                    out_x[y, x] = 0.0
                    out_y[y, x] = 0.0
                    continue
            px = p[y, x]
            sx = np.float32(0.0)
            sy = np.float32(0.0)
            for i in range(nd):
                yy = y + dys[i]
                if yy < 0 or yy >= h:
                    continue
                x0 = max(0, x - hws[i])
                x1 = min(w - 1, x + hws[i])
                for xx in range(x0, x1 + 1):
                    ax = tx[yy, xx]
                    ay = ty[yy, xx]
                    wgt = (cx * ax + cy * ay) / (np.float32(1.0) + px * q[yy, xx])
                    sx += wgt * ax
                    sy += wgt * ay
            n2 = sx * sx + sy * sy
            if n2 > _TINY:
                inv = np.float32(1.0) / np.sqrt(n2)
                out_x[y, x] = sx * inv
                out_y[y, x] = sy * inv
            else:
                out_x[y, x] = cx
                out_y[y, x] = cy
