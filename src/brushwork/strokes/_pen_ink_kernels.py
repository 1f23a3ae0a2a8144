"""numba kernels of the pen-and-ink hatcher (:mod:`.pen_ink`).

Imported lazily; nothing here checks its arguments.  Arrays are C-contiguous, float32 unless
noted; coordinates are pixels with centres on integers (``image[y, x]`` lies at ``(x, y)``).

* :func:`hatch_layer` places one direction of hatching: evenly spaced streamlines (Jobard &
  Lefer 1997) whose separation map is set from the target tone, grown along a tangent field,
  stopped near other lines of the layer, at edges, at the length drawn for the stroke and where
  the tone asks for no ink; each accepted line is made wavy and written as control points.
* :func:`edge_pixels` and :func:`edge_chains` give the outline strokes: non-maximum
  suppressed edge pixels linked into 8-connected chains.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel, parallel_kernel, prange
from ._sampling_kernels import bilinear

_COS_TURN = 0.7071  # a streamline stops where it turns more than 45 degrees in one step
_GAP = 1.0           # px: free paper a line needs ahead of it
_PROBE = 0.25        # px: step of the probe across a line
FINE = _FINE = 4            # occupancy cells per pixel (per axis)


@kernel
def _direction(tangent, x, y, ux, uy, rc, rs):
    """The tangent field at ``(x, y)``, bilinear after turning each corner's vector to agree
    with ``(ux, uy)`` (an orientation has no sign), then rotated by ``(rc, rs)`` = cos, sin."""
    h, w = tangent.shape[0], tangent.shape[1]
    xc = min(max(x, 0.0), w - 1.0)
    yc = min(max(y, 0.0), h - 1.0)
    x0 = min(int(xc), max(w - 2, 0))
    y0 = min(int(yc), max(h - 2, 0))
    fx = xc - x0
    fy = yc - y0
    sx = 0.0
    sy = 0.0
    for k in range(4):
        yy = min(y0 + (k >> 1), h - 1)
        xx = min(x0 + (k & 1), w - 1)
        wgt = (fx if k & 1 else 1.0 - fx) * (fy if k >> 1 else 1.0 - fy)
        # the corner's vector turned by the rotation, then signed to continue along (ux, uy)
        tx = np.float64(tangent[yy, xx, 0])
        ty = np.float64(tangent[yy, xx, 1])
        vx = tx * rc - ty * rs
        vy = tx * rs + ty * rc
        if vx * ux + vy * uy < 0.0:
            vx = -vx
            vy = -vy
        sx += wgt * vx
        sy += wgt * vy
    n = math.sqrt(sx * sx + sy * sy)
    if n < 1e-6:
        return ux, uy
    return sx / n, sy / n


@kernel
def _hit(occ, x, y):
    """Whether the occupancy cell of ``(x, y)`` (a :data:`_FINE`-times finer grid) is taken."""
    ix = int(math.floor((x + 0.5) * _FINE))
    iy = int(math.floor((y + 0.5) * _FINE))
    if ix < 0 or iy < 0 or ix >= occ.shape[1] or iy >= occ.shape[0]:
        return False
    return occ[np.uint64(iy), np.uint64(ix)] != 0


@kernel
def _blocked(occ, x, y, ux, uy, r):
    """Whether another line of the layer passes within *r* pixels across the direction
    ``(ux, uy)`` at ``(x, y)``, or lies up to :data:`_GAP` pixels ahead (so that consecutive
    strokes on one line keep a small gap, as a pen lifted between them does)."""
    k = int(_GAP / _PROBE)
    for i in range(k + 1):
        if _hit(occ, x + i * _PROBE * ux, y + i * _PROBE * uy):
            return True
    k = int(r / _PROBE)
    for i in range(1, k + 1):
        t = i * _PROBE
        if _hit(occ, x - t * uy, y + t * ux) or _hit(occ, x + t * uy, y - t * ux):
            return True
    return False


@kernel
def _stamp(occ, line, m):
    """Mark the cells of the polyline ``line[:m]`` as a 4-connected trail (so that no probe
    slips between its cells)."""
    h, w = occ.shape
    px, py = -1, -1
    for i in range(m):
        a = max(i - 1, 0)
        n = int(math.ceil(_FINE * max(abs(line[i, 0] - line[a, 0]), abs(line[i, 1] - line[a, 1])))) + 1
        for j in range(n):
            f = (j + 1.0) / n
            x = line[a, 0] + f * (line[i, 0] - line[a, 0])
            y = line[a, 1] + f * (line[i, 1] - line[a, 1])
            ix = min(max(int(math.floor((x + 0.5) * _FINE)), 0), w - 1)
            iy = min(max(int(math.floor((y + 0.5) * _FINE)), 0), h - 1)
            occ[iy, ix] = 1
            if px >= 0 and px != ix and py != iy:
                occ[py, ix] = 1
            px, py = ix, iy


@kernel
def _nearest(a, x, y):
    """The 2-D array *a* at the pixel nearest to ``(x, y)`` (clamped to the canvas)."""
    h, w = a.shape
    ix = min(max(int(math.floor(x + 0.5)), 0), w - 1)
    iy = min(max(int(math.floor(y + 0.5)), 0), h - 1)
    return np.float64(a[iy, ix])


@kernel
def _trace(tangent, sep, mag, occ, x, y, ux, uy, rc, rs, half, kappa, clip, threshold, buf):
    """Grow a streamline from ``(x, y)`` along ``(ux, uy)`` in unit steps (midpoint rule);
    store the points in *buf*; returns how many.  Stops at the canvas border, a sharp turn,
    paper-white tone (``sep == 0``), another line within ``kappa * sep``, the crest of an edge
    (with *clip*: the magnitude falls after reaching *threshold*) or after *half* pixels."""
    h, w = sep.shape
    n = 0
    m_prev = bilinear(mag, x, y)
    while n < buf.shape[0] and n + 1.0 <= half:
        ax, ay = _direction(tangent, x, y, ux, uy, rc, rs)
        bx, by = _direction(tangent, x + 0.5 * ax, y + 0.5 * ay, ax, ay, rc, rs)
        if bx * ux + by * uy < _COS_TURN:
            break
        nx = x + bx
        ny = y + by
        if nx < -0.5 or ny < -0.5 or nx > w - 0.5 or ny > h - 0.5:
            break
        d = _nearest(sep, nx, ny)
        if d <= 0.0 or _blocked(occ, nx, ny, bx, by, kappa * d):
            break
        if clip:
            m = bilinear(mag, nx, ny)
            if m < m_prev and m_prev >= threshold:
                break
            m_prev = m
        buf[n, 0] = nx
        buf[n, 1] = ny
        n += 1
        x, y, ux, uy = nx, ny, bx, by
    return n


@kernel
def _emit(line, m, every, amp, lam, phase, pts, off, counts):
    """Append the polyline ``line[:m]`` as a stroke of control points every *every* points (and
    the last), each moved along the normal by ``amp sin(2 pi i / lam + phase)`` -- a hand-drawn
    wobble, faded in over the first and last pixels so the ends stay where they were traced.
    ``counts = [strokes, points, overflow]``; returns False (and sets the overflow) when full."""
    every = max(every, 1)
    n_ctrl = (m - 1) // every + 1 + (1 if (m - 1) % every else 0)
    s, p = counts[0], counts[1]
    if s + 1 >= off.shape[0] or p + n_ctrl > pts.shape[0]:
        counts[2] = 1
        return False
    j = 0
    for i in range(m):
        if i % every and i != m - 1:
            continue
        o = 0.0
        if amp > 0.0:
            a = max(i - 1, 0)
            b = min(i + 1, m - 1)
            tx = line[b, 0] - line[a, 0]
            ty = line[b, 1] - line[a, 1]
            tn = math.sqrt(tx * tx + ty * ty) + 1e-12
            fade = min(1.0, min(i, m - 1 - i) / 3.0)
            o = amp * fade * math.sin(2.0 * math.pi * i / lam + phase) / tn
            pts[p + j, 0] = line[i, 0] - o * ty
            pts[p + j, 1] = line[i, 1] + o * tx
        else:
            pts[p + j, 0] = line[i, 0]
            pts[p + j, 1] = line[i, 1]
        j += 1
    off[s + 1] = p + j
    counts[0] = s + 1
    counts[1] = p + j
    return True


@kernel
def _try_stroke(tangent, sep, length_hi, mag, occ, sx, sy, rnd, cfg, clip, fwd, bwd, line,
                pts, off, seeds, counts):
    """Try to start a hatching line at ``(sx, sy)``; on success append it to ``pts``/``off``
    (``counts = [strokes, points, overflow]``) and stamp it into *occ*."""
    h, w = sep.shape
    if sx < -0.5 or sy < -0.5 or sx > w - 0.5 or sy > h - 0.5:
        return
    d = _nearest(sep, sx, sy)
    length_lo, kappa, seed_ratio, angle_jitter = cfg[0], cfg[1], cfg[2], cfg[3]
    amp, wave_len, every, min_len, threshold = cfg[4], cfg[5], cfg[6], cfg[7], cfg[8]
    if d <= 0.0:
        return
    turn = (2.0 * rnd[0] - 1.0) * angle_jitter
    rc, rs = math.cos(turn), math.sin(turn)
    ux, uy = _direction(tangent, sx, sy, 1.0, 0.0, rc, rs)
    if _blocked(occ, sx, sy, ux, uy, seed_ratio * d):
        return
    hi = _nearest(length_hi, sx, sy)
    length = length_lo + rnd[1] * max(hi - length_lo, 0.0)
    share = 0.3 + 0.4 * rnd[2]
    nf = _trace(tangent, sep, mag, occ, sx, sy, ux, uy, rc, rs, share * length, kappa, clip, threshold, fwd)
    nb = _trace(tangent, sep, mag, occ, sx, sy, -ux, -uy, rc, rs, (1.0 - share) * length, kappa, clip,
                threshold, bwd)
    m = nb + 1 + nf
    if m - 1 < min_len:
        return
    for i in range(nb):
        line[i, 0] = bwd[nb - 1 - i, 0]
        line[i, 1] = bwd[nb - 1 - i, 1]
    line[nb, 0] = sx
    line[nb, 1] = sy
    for i in range(nf):
        line[nb + 1 + i, 0] = fwd[i, 0]
        line[nb + 1 + i, 1] = fwd[i, 1]
    if not _emit(line, m, int(every), amp, wave_len * (0.7 + 0.6 * rnd[3]), 2.0 * math.pi * rnd[4],
                 pts, off, counts):
        return
    _stamp(occ, line, m)
    seeds[counts[0] - 1, 0] = sx
    seeds[counts[0] - 1, 1] = sy


@kernel
def hatch_layer(tangent, sep, length_hi, mag, occ, cand, rnd, cfg, clip, sep_jitter, max_len,
                pts, off, seeds, counts):
    """One direction of hatching (see the module docstring).

    *cand* ``(M, 2)`` are fallback seeds in random order; after each, the lines found so far
    are used as seeds in turn (Jobard & Lefer): from every control point a seed is tried on
    either side at the local separation, jittered by ``+- sep_jitter``.  *rnd* ``(K, 5)`` are
    uniforms, one row per attempt (cycled).  *cfg* = length_lo, kappa, seed_ratio,
    angle_jitter, amplitude, wave length, control-point spacing, min length, clip threshold.
    Output strokes go to ``pts``/``off``/``seeds`` from ``counts``; ``counts[2]`` is set when
    a buffer is full (the caller grows them and starts again).
    """
    steps = int(max_len) + 2
    fwd = np.empty((steps, 2), np.float64)
    bwd = np.empty((steps, 2), np.float64)
    line = np.empty((2 * steps + 1, 2), np.float64)
    k_rnd = rnd.shape[0]
    attempt = 0
    head = counts[0]
    for c in range(cand.shape[0]):
        _try_stroke(tangent, sep, length_hi, mag, occ, cand[c, 0], cand[c, 1], rnd[attempt % k_rnd], cfg,
                    clip, fwd, bwd, line, pts, off, seeds, counts)
        attempt += 1
        while head < counts[0] and counts[2] == 0:
            a, b = off[head], off[head + 1]
            for i in range(a, b):
                i0 = max(i - 1, a)
                i1 = min(i + 1, b - 1)
                tx = np.float64(pts[i1, 0] - pts[i0, 0])
                ty = np.float64(pts[i1, 1] - pts[i0, 1])
                tn = math.sqrt(tx * tx + ty * ty)
                if tn < 1e-9:
                    continue
                px = np.float64(pts[i, 0])
                py = np.float64(pts[i, 1])
                d = _nearest(sep, px, py)
                if d <= 0.0:
                    continue
                for side in (-1.0, 1.0):
                    r = rnd[attempt % k_rnd]
                    dd = d * (1.0 + sep_jitter * (2.0 * r[0] - 1.0)) * side
                    _try_stroke(tangent, sep, length_hi, mag, occ, px - dd * ty / tn, py + dd * tx / tn,
                                rnd[(attempt + 7) % k_rnd], cfg, clip, fwd, bwd, line, pts, off, seeds,
                                counts)
                    attempt += 1
            head += 1
        if counts[2]:
            return


# --------------------------------------------------------------------------- outlines


@parallel_kernel
def edge_pixels(mag, gx, gy, threshold, out):
    """``out = 1`` on pixels whose magnitude is at least *threshold* and a maximum along the
    gradient direction (quantised to 4 directions; ties go to the first pixel)."""
    h, w = mag.shape
    for y in prange(h):
        for x in range(w):
            out[y, x] = 0
            m = mag[y, x]
            if m < threshold or x == 0 or y == 0 or x == w - 1 or y == h - 1:
                continue
            ax = abs(gx[y, x])
            ay = abs(gy[y, x])
            if ay <= 0.4142 * ax:
                dx, dy = 1, 0
            elif ax <= 0.4142 * ay:
                dx, dy = 0, 1
            elif gx[y, x] * gy[y, x] > 0:
                dx, dy = 1, 1
            else:
                dx, dy = 1, -1
            if m > mag[y - dy, x - dx] and m >= mag[y + dy, x + dx]:
                out[y, x] = 1


@kernel
def _walk(edge, visited, x, y, dx, dy, buf):
    """Follow unvisited edge pixels from ``(x, y)``, first towards ``(dx, dy)`` when non-zero,
    each step to the 8-neighbour that turns least; returns the number of pixels stored."""
    h, w = edge.shape
    n = 0
    while n < buf.shape[0]:
        best = -3.0
        bx, by = 0, 0
        for k in range(8):
            ox = (1, 1, 0, -1, -1, -1, 0, 1)[k]
            oy = (0, 1, 1, 1, 0, -1, -1, -1)[k]
            xx, yy = x + ox, y + oy
            if xx < 0 or yy < 0 or xx >= w or yy >= h or not edge[yy, xx] or visited[yy, xx]:
                continue
            score = (ox * dx + oy * dy) / math.sqrt(ox * ox + oy * oy)
            if dx == 0 and dy == 0:
                score = -abs(ox) - abs(oy)  # first step: prefer a 4-neighbour
            if score > best:
                best, bx, by = score, xx, yy
        if best < -2.5 or (best < 0.0 and (dx != 0 or dy != 0)):
            break
        visited[by, bx] = 1
        dx, dy = bx - x, by - y
        x, y = bx, by
        buf[n, 0] = x
        buf[n, 1] = y
        n += 1
    return n


@kernel
def edge_chains(edge, min_len, every, pts, off, counts):
    """Link the edge pixels into chains (both ways from the first pixel found in scan order)
    and write those of at least *min_len* pixels as control points every *every* pixels."""
    h, w = edge.shape
    visited = np.zeros((h, w), np.uint8)
    cap = 1
    for y in range(h):
        for x in range(w):
            cap += edge[y, x] != 0
    fwd = np.empty((cap, 2), np.int64)
    bwd = np.empty((cap, 2), np.int64)
    line = np.empty((cap + 1, 2), np.float64)
    for y0 in range(h):
        for x0 in range(w):
            if not edge[y0, x0] or visited[y0, x0]:
                continue
            visited[y0, x0] = 1
            nf = _walk(edge, visited, x0, y0, 0, 0, fwd)
            dx, dy = 0, 0
            if nf:
                dx, dy = x0 - fwd[0, 0], y0 - fwd[0, 1]
            nb = _walk(edge, visited, x0, y0, dx, dy, bwd)
            m = nb + 1 + nf
            if m < min_len:
                continue
            for i in range(m):
                if i < nb:
                    line[i, 0], line[i, 1] = bwd[nb - 1 - i, 0], bwd[nb - 1 - i, 1]
                elif i == nb:
                    line[i, 0], line[i, 1] = x0, y0
                else:
                    line[i, 0], line[i, 1] = fwd[i - nb - 1, 0], fwd[i - nb - 1, 1]
            if not _emit(line, m, every, 0.0, 1.0, 0.0, pts, off, counts):
                return
