"""numba kernels of the orientation fill (:mod:`brushwork.fields.orientation`): the cascadic
multigrid that solves the Laplace equation of the doubled-angle vectors.

Imported lazily; nothing here checks its arguments.  Arrays are C-contiguous float32 unless
noted.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel, parallel_kernel, prange


@kernel
def sor_solve(c, s, known, omega, sweeps):
    """In-place lexicographic SOR for the Laplace equation of the planes *c* and *s* (serial: for
    the small coarsest grid).  Unknown pixels move towards the mean of their neighbours; missing
    neighbours at the border are left out (zero normal derivative)."""
    h, w = c.shape
    for _ in range(sweeps):
        for y in range(h):
            for x in range(w):
                if known[y, x]:
                    continue
                sc = 0.0
                ss = 0.0
                n = 0.0
                if x > 0:
                    sc += c[y, x - 1]
                    ss += s[y, x - 1]
                    n += 1.0
                if x + 1 < w:
                    sc += c[y, x + 1]
                    ss += s[y, x + 1]
                    n += 1.0
                if y > 0:
                    sc += c[y - 1, x]
                    ss += s[y - 1, x]
                    n += 1.0
                if y + 1 < h:
                    sc += c[y + 1, x]
                    ss += s[y + 1, x]
                    n += 1.0
                if n > 0.0:
                    c[y, x] += omega * (sc / n - c[y, x])
                    s[y, x] += omega * (ss / n - s[y, x])


@parallel_kernel
def jacobi_step(c, s, free, omega, oc, os):
    """One damped Jacobi iteration of both planes into ``oc``, ``os``:
    ``u + free * omega * (mean of the 4 neighbours - u)``.  A border pixel's missing neighbour is
    itself, which has the same fixed point as leaving it out (zero normal derivative)."""
    h, w = c.shape
    for y in prange(h):
        ym = y - 1 if y > 0 else 0
        yp = y + 1 if y + 1 < h else h - 1
        for x in range(w):
            xm = x - 1 if x > 0 else 0
            xp = x + 1 if x + 1 < w else w - 1
            f = free[y, x] * omega
            v = c[y, x]
            oc[y, x] = v + f * (np.float32(0.25) * (c[y, xm] + c[y, xp] + c[ym, x] + c[yp, x]) - v)
            v = s[y, x]
            os[y, x] = v + f * (np.float32(0.25) * (s[y, xm] + s[y, xp] + s[ym, x] + s[yp, x]) - v)


@parallel_kernel
def restrict(c, s, known, oc, os, ok):
    """2x2 block means of the known values of *c*, *s* into the coarse planes (``ok``: the block
    has a known pixel); blocks past an odd border hold only their inside pixels."""
    h, w = c.shape
    hh, ww = oc.shape
    for j in prange(hh):
        for i in range(ww):
            sc = np.float32(0.0)
            ss = np.float32(0.0)
            n = 0
            for y in range(2 * j, min(2 * j + 2, h)):
                for x in range(2 * i, min(2 * i + 2, w)):
                    if known[y, x]:
                        sc += c[y, x]
                        ss += s[y, x]
                        n += 1
            ok[j, i] = n > 0
            oc[j, i] = sc / n if n > 0 else np.float32(0.0)
            os[j, i] = ss / n if n > 0 else np.float32(0.0)


@kernel
def prolong(coarse, known, fine):
    """Unknown pixels of *fine* get the bilinear interpolation of the coarse grid (fine pixel
    ``x`` sits at coarse coordinate ``(x - 0.5) / 2``); known ones keep their value.  Serial:
    a call is a fraction of a millisecond at 640 x 272, less than a parallel launch (1.7 ms a
    call in the video pipeline, ten a frame), and its compile for ``jit.sized`` rounded some
    interpolations differently from the parallel one."""
    h, w = fine.shape
    hh, ww = coarse.shape
    for y in range(h):
        cy = min(max((y - 0.5) * 0.5, 0.0), hh - 1.0)
        y0 = min(int(cy), max(hh - 2, 0))
        y1 = min(y0 + 1, hh - 1)
        fy = np.float32(cy - y0)
        for x in range(w):
            if known[y, x]:
                continue
            cx = min(max((x - 0.5) * 0.5, 0.0), ww - 1.0)
            x0 = min(int(cx), max(ww - 2, 0))
            x1 = min(x0 + 1, ww - 1)
            fx = np.float32(cx - x0)
            top = coarse[y0, x0] + fx * (coarse[y0, x1] - coarse[y0, x0])
            bot = coarse[y1, x0] + fx * (coarse[y1, x1] - coarse[y1, x0])
            fine[y, x] = top + fy * (bot - top)


@parallel_kernel
def doubled_angle(tangent, known, c, s):
    """``(c, s) = (cos 2t, sin 2t)`` of the unit tangents at the known pixels, 0 elsewhere."""
    h, w = c.shape
    for y in prange(h):
        for x in range(w):
            k = np.float32(1.0) if known[y, x] else np.float32(0.0)
            tx = tangent[y, x, 0]
            ty = tangent[y, x, 1]
            c[y, x] = k * (tx * tx - ty * ty)
            s[y, x] = k * (np.float32(2.0) * tx * ty)


@parallel_kernel
def tangent_from_doubled(c, s, tangent, known, out):
    """Unit tangents ``(cos t, sin t)`` from doubled-angle vectors ``(c, s) ~ (cos 2t, sin 2t)``
    (``(1, 0)`` where the vector vanishes); known pixels copy *tangent*."""
    h, w = c.shape
    for y in prange(h):
        for x in range(w):
            if known[y, x]:
                out[y, x, 0] = tangent[y, x, 0]
                out[y, x, 1] = tangent[y, x, 1]
                continue
            a = np.float64(c[y, x])
            b = np.float64(s[y, x])
            r = math.sqrt(a * a + b * b)
            if r < 1e-12:
                out[y, x, 0] = 1.0
                out[y, x, 1] = 0.0
                continue
            cos2 = a / r
            ct = math.sqrt(max(0.5 * (1.0 + cos2), 0.0))
            st = math.sqrt(max(0.5 * (1.0 - cos2), 0.0))
            if b < 0.0:
                st = -st
            out[y, x, 0] = ct
            out[y, x, 1] = st
