"""numba kernels of the PDE filters (:mod:`brushwork.filters.diffusion`), parallel over rows.

Every kernel does one explicit time step.  Images are planar ``(C, H + 2, W + 2)`` float32 with a
one-pixel border ring that the caller keeps equal to the nearest edge pixel
(:func:`brushwork.filters.diffusion.refresh_border`): replicated borders, i.e. zero flux across
the image boundary.  Kernels read ``src`` and write the interior of ``dst``; nothing here checks
its arguments.

Neighbours are reached through row views shifted by one pixel (``row[0:w]``, ``row[1:w + 1]``,
``row[2:w + 2]``) indexed by the plain loop variable, so numba emits no negative-index
wraparound code and LLVM keeps contiguous vector loads (DESIGN.md, "Known traps").
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import parallel_kernel, prange

_TINY = np.float32(1e-20)  # squared minmod gradient below which a pixel does not move (no underflow)


@parallel_kernel
def perona_malik_step(src, dst, lam, table, table_scale, inv_k2, rational):
    """Perona-Malik's 4-neighbour scheme with a conductance shared by all channels.

    ``dst = u + lam * sum_{N,S,E,W} g(|d|) d`` with ``d`` the difference to the neighbour and
    ``|d|^2`` the mean over channels of the squared differences.  ``g`` is
    ``1 / (1 + |d|^2 inv_k2)`` when *rational*, else ``table[min(|d|^2 table_scale, last)]``
    (a lookup table of ``exp(-|d|^2 / K^2)``; ``exp`` is scalar in numba, the table is not).
    """
    nc, hp, wp = src.shape
    h = hp - 2
    w = wp - 2
    inv_c = np.float32(1.0 / nc)
    last = np.float32(table.size - 1)
    one = np.float32(1.0)
    for y in prange(h):
        d2 = np.zeros((4, w), dtype=np.float32)
        for c in range(nc):
            up = src[c, y, 1:w + 1]
            mid_l = src[c, y + 1, 0:w]
            mid = src[c, y + 1, 1:w + 1]
            mid_r = src[c, y + 1, 2:w + 2]
            down = src[c, y + 2, 1:w + 1]
            for x in range(w):
                u = mid[x]
                a = up[x] - u
                b = down[x] - u
                e = mid_r[x] - u
                f = mid_l[x] - u
                d2[0, x] += a * a
                d2[1, x] += b * b
                d2[2, x] += e * e
                d2[3, x] += f * f
        g = np.empty((4, w), dtype=np.float32)
        if rational:
            for k in range(4):
                for x in range(w):
                    g[k, x] = one / (one + d2[k, x] * (inv_c * inv_k2))
        else:
            for k in range(4):
                for x in range(w):
                    g[k, x] = table[np.uint64(min(d2[k, x] * (inv_c * table_scale), last))]
        for c in range(nc):
            up = src[c, y, 1:w + 1]
            mid_l = src[c, y + 1, 0:w]
            mid = src[c, y + 1, 1:w + 1]
            mid_r = src[c, y + 1, 2:w + 2]
            down = src[c, y + 2, 1:w + 1]
            out = dst[c, y + 1, 1:w + 1]
            for x in range(w):
                u = mid[x]
                flux = (g[0, x] * (up[x] - u) + g[1, x] * (down[x] - u)
                        + g[2, x] * (mid_r[x] - u) + g[3, x] * (mid_l[x] - u))
                out[x] = u + lam * flux


@parallel_kernel
def curvature_step(src, dst, dt, eps, nx, ny, weight):
    """Mean curvature flow ``u_t = kappa |grad u|``, optionally constrained by a normal field.

    Per channel, with central differences (``u_x = (u_E - u_W) / 2``, ``u_xx = u_E - 2u + u_W``,
    ``u_xy = (u_SE - u_NE - u_SW + u_NW) / 4``)::

        v = (u_xx u_y^2 - 2 u_x u_y u_xy + u_yy u_x^2 + eps/2 (u_xx + u_yy)) / (u_x^2 + u_y^2 + eps)

    which is ``kappa |grad u|`` where the gradient is well above ``sqrt(eps)`` and half the
    Laplacian at critical points (where the curvature is undefined).  With ``weight > 0`` the
    speed is multiplied by ``(1 - weight) + weight s``, ``s = |n . grad u| / sqrt(|grad u|^2 +
    eps)`` for the unit normal field ``(nx, ny)`` (``(H, W)`` each, unpadded): Kang & Lee's
    constraint.  ``dst = u + dt * speed * v``.
    """
    nc, hp, wp = src.shape
    h = hp - 2
    w = wp - 2
    half_eps = np.float32(0.5) * eps
    constrained = weight > 0.0
    keep = np.float32(1.0) - weight
    two = np.float32(2.0)  # float32 literals: a bare 2.0 would promote the arithmetic to float64
    for y in prange(h):
        nxr = nx[y]
        nyr = ny[y]
        for c in range(nc):
            ul = src[c, y, 0:w]
            uc = src[c, y, 1:w + 1]
            ur = src[c, y, 2:w + 2]
            ml = src[c, y + 1, 0:w]
            mc = src[c, y + 1, 1:w + 1]
            mr = src[c, y + 1, 2:w + 2]
            dl = src[c, y + 2, 0:w]
            dc = src[c, y + 2, 1:w + 1]
            dr = src[c, y + 2, 2:w + 2]
            out = dst[c, y + 1, 1:w + 1]
            for x in range(w):
                u = mc[x]
                ix = np.float32(0.5) * (mr[x] - ml[x])
                iy = np.float32(0.5) * (dc[x] - uc[x])
                ixx = mr[x] - two * u + ml[x]
                iyy = dc[x] - two * u + uc[x]
                ixy = np.float32(0.25) * (dr[x] - ur[x] - dl[x] + ul[x])
                g2 = ix * ix + iy * iy
                num = ixx * iy * iy - two * ix * iy * ixy + iyy * ix * ix + half_eps * (ixx + iyy)
                v = num / (g2 + eps)
                if constrained:
                    s = abs(nxr[x] * ix + nyr[x] * iy) / math.sqrt(g2 + eps)
                    v *= keep + weight * s
                out[x] = u + dt * v


@parallel_kernel
def shock_step(src, guide, laplacian, dst, dt, inv_soft):
    """Osher-Rudin shock filter step with minmod derivatives of a guide, for all channels.

    ``laplacian`` (``(H, W)``, unpadded) is ``Laplacian(G_sigma * guide)``; its sign picks the
    direction: negative (near maxima) dilates, positive erodes, 0 leaves the pixel.  Per axis,
    the guide's minmod derivative ``m = minmod(D-, D+)`` is zero at extrema; otherwise the
    pixel moves towards the neighbour on the upwind side (the higher one when dilating, the
    lower one when eroding) with weight ``dt m^2 / (|grad|_mm |D_upwind|)``.  For a gray image
    that is its own guide this is exactly ``u + dt direction |grad u|_minmod`` (Osher & Rudin
    1990); for colour, every channel takes the same neighbours, so edges stay aligned and no
    colour is invented.  For
    ``dt <= 1 / sqrt(2)`` the result is a convex combination of neighbours: no overshoot.
    With ``inv_soft = 1 / lambda > 0`` the step is scaled by ``clip(|laplacian| / lambda - 1, 0, 1)``:
    a soft sign with a dead zone, so a Laplacian weaker than ``lambda`` (noise) leaves the pixel
    alone and one above ``2 lambda`` moves it at full speed; 0 is the hard sign.
    """
    nc, hp, wp = src.shape
    h = hp - 2
    w = wp - 2
    for y in prange(h):
        g_up = guide[y, 1:w + 1]
        g_l = guide[y + 1, 0:w]
        g_c = guide[y + 1, 1:w + 1]
        g_r = guide[y + 1, 2:w + 2]
        g_dn = guide[y + 2, 1:w + 1]
        lrow = laplacian[y]
        for x in range(w):
            lap = lrow[x]
            s = np.float32(-1.0) if lap > 0.0 else (np.float32(1.0) if lap < 0.0 else np.float32(0.0))
            g0 = g_c[x]
            # x axis: backward and forward differences
            bx = g0 - g_l[x]
            fx = g_r[x] - g0
            by = g0 - g_up[x]
            fy = g_dn[x] - g0
            mx = min(abs(bx), abs(fx)) if bx * fx > 0.0 else np.float32(0.0)
            my = min(abs(by), abs(fy)) if by * fy > 0.0 else np.float32(0.0)
            norm2 = mx * mx + my * my
            if s == 0.0 or norm2 < _TINY:
                for c in range(nc):
                    dst[c, y + 1, x + 1] = src[c, y + 1, x + 1]
                continue
            norm = math.sqrt(norm2)
            speed = dt
            if inv_soft > 0.0:
                speed *= min(max(abs(lap) * inv_soft - np.float32(1.0), np.float32(0.0)), np.float32(1.0))
            # upwind neighbour along x: +1 = right/down, -1 = left/up
            ox = 0
            ax = np.float32(0.0)
            if mx > 0.0:
                up_is_right = (fx > 0.0) == (s > 0.0)  # dilation takes the higher side
                ox = 1 if up_is_right else -1
                ax = speed * (mx / norm) * (mx / (abs(fx) if up_is_right else abs(bx)))
            oy = 0
            ay = np.float32(0.0)
            if my > 0.0:
                up_is_down = (fy > 0.0) == (s > 0.0)
                oy = 1 if up_is_down else -1
                ay = speed * (my / norm) * (my / (abs(fy) if up_is_down else abs(by)))
            xs = np.uint64(x + 1 + ox)
            ys = np.uint64(y + 1 + oy)
            for c in range(nc):
                u = src[c, y + 1, x + 1]
                dst[c, y + 1, x + 1] = (u + ax * (src[c, y + 1, xs] - u)
                                        + ay * (src[c, ys, x + 1] - u))


@parallel_kernel
def to_padded(img, out):
    """Interleaved ``(H, W, C)`` -> planar ``(C, H + 2, W + 2)`` with replicated borders."""
    h, w, nc = img.shape
    for yp in prange(h + 2):
        y = min(max(yp - 1, 0), h - 1)
        src = img[y]
        for x in range(w):
            for c in range(nc):
                out[c, yp, x + 1] = src[x, c]
        for c in range(nc):
            out[c, yp, 0] = src[0, c]
            out[c, yp, w + 1] = src[w - 1, c]


@parallel_kernel
def from_padded(buf, out):
    """Planar padded ``(C, H + 2, W + 2)`` -> interleaved ``(H, W, C)``, clipped to [0, 1]."""
    h, w, nc = out.shape
    for y in prange(h):
        dst = out[y]
        for x in range(w):
            for c in range(nc):
                dst[x, c] = min(max(buf[c, y + 1, x + 1], np.float32(0.0)), np.float32(1.0))
