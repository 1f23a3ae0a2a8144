"""numba kernels of paint by relaxation (Hertzmann 2001), imported lazily by :mod:`.relaxation`.

The painting model of the energy (see relaxation.py): every stroke covers the pixels whose
centre lies within its radius of its flattened curve (hard coverage, the renderer's polyline),
and strokes are composited with "over" in slot order (slot = painting order).  Each stroke's
coverage is kept as a bit mask over its bounding box in one pool (``mpool``, ``moff``, ``bbox``),
so the painting of a window is recomposed from masks without measuring distances again.

For a trial on stroke ``k`` the window's other strokes reduce to four maps per pixel: the colour
``U`` painted below ``k``, the transmittance ``T`` and colour ``A`` of the strokes above it, and
whether another stroke covers the pixel.  Whatever ``k`` becomes, the pixel's final colour is
``T (U + a (c - U)) + A`` where it covers, ``T U + A`` elsewhere: every energy change of a
trial is exact and costs one pass over the window.

Nothing here checks its arguments; the public functions do.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ._curves_kernels import bezier_pieces, curve_segment
from ._snake_kernels import snake_dp

U0, U1, U2, TR, A0, A1, A2, COV = range(8)  # planes of the window maps
N_MAPS = 8


@kernel
def polyline(ctrl, m, kind, tol):
    """Flattened curve of one stroke (control points ``ctrl[:m]``), as curves.sample_curves."""
    nseg = max(m - 1, 1)
    total = 1
    for j in range(nseg):
        c = curve_segment(ctrl, 0, m, kind, 0.5, j)
        total += bezier_pieces(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], tol)
    vx = np.empty(total, np.float32)
    vy = np.empty(total, np.float32)
    k = 0
    c = curve_segment(ctrl, 0, m, kind, 0.5, 0)
    for j in range(nseg):
        c = curve_segment(ctrl, 0, m, kind, 0.5, j)
        n = bezier_pieces(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], tol)
        for i in range(n):
            t = i / n
            u = 1.0 - t
            w0, w1, w2, w3 = u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t
            vx[k] = w0 * c[0] + w1 * c[2] + w2 * c[4] + w3 * c[6]
            vy[k] = w0 * c[1] + w1 * c[3] + w2 * c[5] + w3 * c[7]
            k += 1
    vx[k] = c[6]
    vy[k] = c[7]
    return vx, vy


@kernel
def _dist2(px, py, ax, ay, bx, by):
    """Squared distance of ``(px, py)`` to the segment ``a b`` (float64)."""
    dx = bx - ax
    dy = by - ay
    ll = dx * dx + dy * dy
    qx = px - ax
    qy = py - ay
    if ll > 0.0:
        t = min(max((qx * dx + qy * dy) / ll, 0.0), 1.0)
        qx -= t * dx
        qy -= t * dy
    return qx * qx + qy * qy


@kernel
def stroke_box(vx, vy, r, h, w):
    """Pixel box ``x0, y0, x1, y1`` (end exclusive, inside the canvas) of a swept disc."""
    lox = hix = np.float64(vx[0])
    loy = hiy = np.float64(vy[0])
    for k in range(vx.size):
        lox = min(lox, np.float64(vx[k]))
        hix = max(hix, np.float64(vx[k]))
        loy = min(loy, np.float64(vy[k]))
        hiy = max(hiy, np.float64(vy[k]))
    x0 = max(int(math.ceil(lox - r)), 0)
    y0 = max(int(math.ceil(loy - r)), 0)
    x1 = min(int(math.floor(hix + r)) + 1, w)
    y1 = min(int(math.floor(hiy + r)) + 1, h)
    return x0, y0, max(x1, x0), max(y1, y0)


@kernel
def fill_mask(vx, vy, r, x0, y0, x1, y1, out):
    """Coverage bits of the swept disc in the box (row-major into *out*); returns the area."""
    bw = x1 - x0
    out[: bw * (y1 - y0)] = 0
    r2 = np.float64(r) * np.float64(r)
    nv = vx.size
    for k in range(max(nv - 1, 1)):
        ax, ay = np.float64(vx[k]), np.float64(vy[k])
        kb = min(k + 1, nv - 1)
        bx, by = np.float64(vx[kb]), np.float64(vy[kb])
        sx0 = max(int(math.ceil(min(ax, bx) - r)), x0)
        sx1 = min(int(math.floor(max(ax, bx) + r)) + 1, x1)
        sy0 = max(int(math.ceil(min(ay, by) - r)), y0)
        sy1 = min(int(math.floor(max(ay, by) + r)) + 1, y1)
        for y in range(sy0, sy1):
            row = (y - y0) * bw - x0
            for x in range(sx0, sx1):
                if out[row + x] == 0 and _dist2(np.float64(x), np.float64(y), ax, ay, bx, by) <= r2:
                    out[row + x] = 1
    area = 0
    for i in range(bw * (y1 - y0)):
        area += out[i]
    return area


@kernel
def stroke_boxes(ctrl, npts, kind, radius, tol, h, w, boxes):
    """Pixel box of every stroke's coverage (``boxes (n, 4)``)."""
    for s in range(npts.size):
        vx, vy = polyline(ctrl[s], npts[s], kind[s], tol[s])
        x0, y0, x1, y1 = stroke_box(vx, vy, np.float64(radius[s]), h, w)
        boxes[s, 0], boxes[s, 1], boxes[s, 2], boxes[s, 3] = x0, y0, x1, y1


@kernel
def stroke_masks(ctrl, npts, kind, radius, tol, boxes, moff, mpool, area):
    """Coverage masks of all strokes into the pool at ``moff`` (boxes from :func:`stroke_boxes`)."""
    for s in range(npts.size):
        vx, vy = polyline(ctrl[s], npts[s], kind[s], tol[s])
        x0, y0, x1, y1 = boxes[s, 0], boxes[s, 1], boxes[s, 2], boxes[s, 3]
        area[s] = fill_mask(vx, vy, np.float64(radius[s]), x0, y0, x1, y1, mpool[moff[s]:])


@kernel
def window_maps(wx0, wy0, wx1, wy1, skip, nslots, alive, bbox, moff, mpool, color, opacity, bg):
    """The maps ``U, T, A, covered`` of the window for every stroke but *skip* (see module doc).

    With ``skip = -1`` every stroke counts as above: the painting is then ``T bg + A``.
    """
    maps = np.empty((wy1 - wy0, wx1 - wx0, N_MAPS), np.float32)
    for y in range(wy1 - wy0):
        for x in range(wx1 - wx0):
            m = maps[y, x]
            m[U0], m[U1], m[U2] = bg[0], bg[1], bg[2]
            m[TR] = 1.0
            m[A0] = m[A1] = m[A2] = m[COV] = 0.0
    for s in range(nslots):
        if alive[s] == 0 or s == skip:
            continue
        bx0, by0, bx1, by1 = bbox[s, 0], bbox[s, 1], bbox[s, 2], bbox[s, 3]
        ix0, iy0, ix1, iy1 = max(bx0, wx0), max(by0, wy0), min(bx1, wx1), min(by1, wy1)
        if ix0 >= ix1 or iy0 >= iy1:
            continue
        a = opacity[s]
        c0, c1, c2 = color[s, 0], color[s, 1], color[s, 2]
        bw = bx1 - bx0
        base = moff[s]
        for y in range(iy0, iy1):
            row = base + (y - by0) * bw - bx0
            for x in range(ix0, ix1):
                if mpool[row + x]:
                    m = maps[y - wy0, x - wx0]
                    m[COV] = 1.0
                    if s > skip:
                        m[TR] *= 1.0 - a
                        m[A0] += a * (c0 - m[A0])
                        m[A1] += a * (c1 - m[A1])
                        m[A2] += a * (c2 - m[A2])
                    else:
                        m[U0] += a * (c0 - m[U0])
                        m[U1] += a * (c1 - m[U1])
                        m[U2] += a * (c2 - m[U2])
    return maps


@kernel
def _cost(g, wgt, f0, f1, f2, covered, wcov):
    """Energy of one pixel: ``w_app |P - G|`` plus ``w_cov`` if nothing covers it."""
    d = math.sqrt((f0 - g[0]) ** 2 + (f1 - g[1]) ** 2 + (f2 - g[2]) ** 2)
    return wgt * d + (np.float32(0.0) if covered else wcov)


@kernel
def _cost_with(m, g, wgt, a, c0, c1, c2, wcov):
    """Pixel energy when the trial stroke (colour c, opacity a) covers it."""
    t = m[TR]
    f0 = t * (m[U0] + a * (c0 - m[U0])) + m[A0]
    f1 = t * (m[U1] + a * (c1 - m[U1])) + m[A1]
    f2 = t * (m[U2] + a * (c2 - m[U2])) + m[A2]
    return _cost(g, wgt, f0, f1, f2, True, wcov)


@kernel
def _cost_without(m, g, wgt, wcov):
    t = m[TR]
    return _cost(g, wgt, t * m[U0] + m[A0], t * m[U1] + m[A1], t * m[U2] + m[A2], m[COV] > 0, wcov)


@kernel
def _claim(s, x0, y0, x1, y1, new_area, bbox, moff, area, counters):
    """Make the mask just drawn at the pool's free end stroke *s*'s mask."""
    bbox[s, 0], bbox[s, 1], bbox[s, 2], bbox[s, 3] = x0, y0, x1, y1
    moff[s] = counters[1]
    area[s] = new_area
    counters[1] += (x1 - x0) * (y1 - y0)


@kernel
def _mean_color(mask, x0, y0, x1, y1, maps, wx0, wy0, g, wmap, fallback):
    """Colour of a stroke: the source's mean under it, weighted by ``w_app`` and visibility T."""
    bw = x1 - x0
    s0 = s1 = s2 = sw = 0.0
    for y in range(y0, y1):
        for x in range(x0, x1):
            if mask[(y - y0) * bw + x - x0]:
                wt = np.float64(wmap[y, x]) * maps[y - wy0, x - wx0, TR]
                s0 += wt * g[y, x, 0]
                s1 += wt * g[y, x, 1]
                s2 += wt * g[y, x, 2]
                sw += wt
    if sw <= 1e-12:
        return fallback[0], fallback[1], fallback[2]
    return (np.float32(min(max(s0 / sw, 0.0), 1.0)), np.float32(min(max(s1 / sw, 0.0), 1.0)),
            np.float32(min(max(s2 / sw, 0.0), 1.0)))


@kernel
def _commit(maps, wx0, wy0, wx1, wy1, mask, x0, y0, x1, y1, a, c0, c1, c2, paint, cov):
    """Write the window's painting with the trial stroke's *mask* (empty box: deleted)."""
    bw = x1 - x0
    for y in range(wy0, wy1):
        for x in range(wx0, wx1):
            m = maps[y - wy0, x - wx0]
            inside = x0 <= x < x1 and y0 <= y < y1 and mask[(y - y0) * bw + x - x0] != 0
            t = m[TR]
            if inside:
                paint[y, x, 0] = t * (m[U0] + a * (c0 - m[U0])) + m[A0]
                paint[y, x, 1] = t * (m[U1] + a * (c1 - m[U1])) + m[A1]
                paint[y, x, 2] = t * (m[U2] + a * (c2 - m[U2])) + m[A2]
                cov[y, x] = 1
            else:
                paint[y, x, 0] = t * m[U0] + m[A0]
                paint[y, x, 1] = t * m[U1] + m[A1]
                paint[y, x, 2] = t * m[U2] + m[A2]
                cov[y, x] = 1 if m[COV] > 0 else 0


@kernel
def _visit(s, st, paint, cov, g, wmap, w_area, w_nstr, w_cov, half, step, energy, stats, bg):
    """One relaxation step on stroke *s*: delete it, or move it by DP and recolour it, if E falls.

    Returns False (and changes nothing) when the pool lacks room for a new mask.
    """
    ctrl, npts, kind, radius, tol, color, opacity, alive, bbox, moff, mpool, area, counters = st
    h, w = cov.shape
    m = npts[s]
    r = np.float64(radius[s])
    a = opacity[s]
    lox, hix = np.float64(ctrl[s, 0, 0]), np.float64(ctrl[s, 0, 0])
    loy, hiy = np.float64(ctrl[s, 0, 1]), np.float64(ctrl[s, 0, 1])
    for i in range(m):
        lox, hix = min(lox, ctrl[s, i, 0]), max(hix, ctrl[s, i, 0])
        loy, hiy = min(loy, ctrl[s, i, 1]), max(hiy, ctrl[s, i, 1])
    pad = half * step + r + 2.0
    wx0 = max(min(int(math.floor(lox - pad)), bbox[s, 0]), 0)
    wy0 = max(min(int(math.floor(loy - pad)), bbox[s, 1]), 0)
    wx1 = min(max(int(math.ceil(hix + pad)) + 1, bbox[s, 2]), w)
    wy1 = min(max(int(math.ceil(hiy + pad)) + 1, bbox[s, 3]), h)
    if counters[1] + (wx1 - wx0) * (wy1 - wy0) > mpool.size:
        return False
    stats[3] += 1
    maps = window_maps(wx0, wy0, wx1, wy1, s, counters[0], alive, bbox, moff, mpool, color, opacity, bg)
    c0, c1, c2 = color[s, 0], color[s, 1], color[s, 2]
    ww, wh = wx1 - wx0, wy1 - wy0
    e_without = np.empty((wh, ww), np.float32)
    dmap = np.empty((wh, ww), np.float32)
    e_area = np.float32(w_area)
    for y in range(wh):
        for x in range(ww):
            mm = maps[y, x]
            e0 = _cost_without(mm, g[y + wy0, x + wx0], wmap[y + wy0, x + wx0], w_cov)
            e1 = _cost_with(mm, g[y + wy0, x + wx0], wmap[y + wy0, x + wx0], a, c0, c1, c2, w_cov)
            e_without[y, x] = e0
            dmap[y, x] = e1 - e0 + e_area
    # the stroke's current energy share, and the change if it is deleted
    ox0, oy0, ox1, oy1 = bbox[s, 0], bbox[s, 1], bbox[s, 2], bbox[s, 3]
    obw = ox1 - ox0
    old_mask = mpool[moff[s]:moff[s] + obw * (oy1 - oy0)]
    share = 0.0
    for y in range(oy0, oy1):
        for x in range(ox0, ox1):
            if old_mask[(y - oy0) * obw + x - ox0]:
                share += dmap[y - wy0, x - wx0]
    share += w_nstr
    if share > 0.0:  # E falls by deleting the stroke
        alive[s] = 0
        energy[0] -= share
        stats[1] += 1
        _commit(maps, wx0, wy0, wx1, wy1, old_mask, ox0, oy0, ox0, oy0, a, c0, c1, c2, paint, cov)  # empty box
        return True
    new_ctrl, _ = snake_dp(ctrl[s], m, r, dmap, wx0, wy0, half, step)
    for i in range(m):
        new_ctrl[i, 0] = min(max(new_ctrl[i, 0], np.float32(0.0)), np.float32(w - 1))
        new_ctrl[i, 1] = min(max(new_ctrl[i, 1], np.float32(0.0)), np.float32(h - 1))
    vx, vy = polyline(new_ctrl, m, kind[s], tol[s])
    x0, y0, x1, y1 = stroke_box(vx, vy, r, h, w)
    if x0 < wx0 or y0 < wy0 or x1 > wx1 or y1 > wy1 or x1 <= x0 or y1 <= y0:
        return True
    new_area = fill_mask(vx, vy, r, x0, y0, x1, y1, mpool[counters[1]:])
    mask = mpool[counters[1]:counters[1] + (x1 - x0) * (y1 - y0)]
    n0, n1, n2 = _mean_color(mask, x0, y0, x1, y1, maps, wx0, wy0, g, wmap, color[s])
    bw = x1 - x0
    delta = w_area * (new_area - area[s])
    for y in range(wh):
        for x in range(ww):
            yy, xx = y + wy0, x + wx0
            mm = maps[y, x]
            if x0 <= xx < x1 and y0 <= yy < y1 and mask[(yy - y0) * bw + xx - x0]:
                e_new = _cost_with(mm, g[yy, xx], wmap[yy, xx], a, n0, n1, n2, w_cov)
            else:
                e_new = e_without[y, x]
            if ox0 <= xx < ox1 and oy0 <= yy < oy1 and old_mask[(yy - oy0) * obw + xx - ox0]:
                e_old = dmap[y, x] - e_area + e_without[y, x]
            else:
                e_old = e_without[y, x]
            delta += e_new - e_old
    if delta < 0.0:
        _claim(s, x0, y0, x1, y1, new_area, bbox, moff, area, counters)
        ctrl[s, :m] = new_ctrl
        color[s, 0], color[s, 1], color[s, 2] = n0, n1, n2
        energy[0] += delta
        stats[0] += 1
        _commit(maps, wx0, wy0, wx1, wy1, mask, x0, y0, x1, y1, a, n0, n1, n2, paint, cov)
    return True


@kernel
def _add(j, add_ctrl, add_n, add_r, add_a, st, paint, cov, g, wmap, w_area, w_nstr, w_cov, energy, stats):
    """Propose a new stroke on top of the painting; keep it if E falls.  False: pool full."""
    ctrl, npts, kind, radius, tol, color, opacity, alive, bbox, moff, mpool, area, counters = st
    h, w = cov.shape
    s = counters[0]
    m = add_n[j]
    r = np.float64(add_r[j])
    t = min(max(r / 16.0, 0.05), 0.25)
    vx, vy = polyline(add_ctrl[j], m, np.uint8(2), t)
    x0, y0, x1, y1 = stroke_box(vx, vy, r, h, w)
    if x1 <= x0 or y1 <= y0:
        return True
    if counters[1] + (x1 - x0) * (y1 - y0) > mpool.size or s >= npts.size:
        return False
    stats[3] += 1
    new_area = fill_mask(vx, vy, r, x0, y0, x1, y1, mpool[counters[1]:])
    mask = mpool[counters[1]:counters[1] + (x1 - x0) * (y1 - y0)]
    bw = x1 - x0
    s0 = s1 = s2 = sw = 0.0
    for y in range(y0, y1):
        for x in range(x0, x1):
            if mask[(y - y0) * bw + x - x0]:
                wt = np.float64(wmap[y, x])
                s0 += wt * g[y, x, 0]
                s1 += wt * g[y, x, 1]
                s2 += wt * g[y, x, 2]
                sw += wt
    if sw <= 1e-12:
        return True
    c0 = np.float32(min(max(s0 / sw, 0.0), 1.0))
    c1 = np.float32(min(max(s1 / sw, 0.0), 1.0))
    c2 = np.float32(min(max(s2 / sw, 0.0), 1.0))
    delta = w_area * new_area + w_nstr
    for y in range(y0, y1):
        for x in range(x0, x1):
            if mask[(y - y0) * bw + x - x0]:
                p0, p1, p2 = paint[y, x, 0], paint[y, x, 1], paint[y, x, 2]
                f0, f1, f2 = p0 + add_a * (c0 - p0), p1 + add_a * (c1 - p1), p2 + add_a * (c2 - p2)
                delta += (_cost(g[y, x], wmap[y, x], f0, f1, f2, True, w_cov)
                          - _cost(g[y, x], wmap[y, x], p0, p1, p2, cov[y, x] != 0, w_cov))
    if delta >= 0.0:
        return True
    ctrl[s, :m] = add_ctrl[j, :m]
    npts[s], kind[s], radius[s], tol[s] = m, np.uint8(2), add_r[j], t
    color[s, 0], color[s, 1], color[s, 2] = c0, c1, c2
    opacity[s] = add_a
    alive[s] = 1
    counters[0] = s + 1
    _claim(s, x0, y0, x1, y1, new_area, bbox, moff, area, counters)
    for y in range(y0, y1):
        for x in range(x0, x1):
            if mask[(y - y0) * bw + x - x0]:
                paint[y, x, 0] += add_a * (c0 - paint[y, x, 0])
                paint[y, x, 1] += add_a * (c1 - paint[y, x, 1])
                paint[y, x, 2] += add_a * (c2 - paint[y, x, 2])
                cov[y, x] = 1
    energy[0] += delta
    stats[2] += 1
    return True


@kernel
def sweep(ops, st, add_ctrl, add_n, add_r, add_a, paint, cov, g, wmap, bg, w_area, w_nstr, w_cov, half, step,
          energy, stats):
    """Run relaxation steps *ops* in order (``k >= 0``: visit slot k; ``-j - 1``: add proposal j).

    Returns how many were done: fewer than ``ops.size`` when the mask pool is full (the caller
    compacts it and goes on).
    """
    alive = st[7]
    for i in range(ops.size):
        k = ops[i]
        if k >= 0:
            if alive[k] and not _visit(k, st, paint, cov, g, wmap, w_area, w_nstr, w_cov, half, step,
                                       energy, stats, bg):
                return i
        elif not _add(-k - 1, add_ctrl, add_n, add_r, add_a, st, paint, cov, g, wmap, w_area, w_nstr, w_cov,
                      energy, stats):
            return i
    return ops.size


@kernel
def compact(nslots, alive, bbox, moff, mpool, out):
    """Copy the masks of live strokes into *out*, contiguous; returns the pool's new fill."""
    k = 0
    for s in range(nslots):
        if alive[s]:
            n = (bbox[s, 2] - bbox[s, 0]) * (bbox[s, 3] - bbox[s, 1])
            out[k:k + n] = mpool[moff[s]:moff[s] + n]
            moff[s] = k
            k += n
    return k


@kernel
def pixel_energy(paint, cov, g, wmap, w_cov, out):
    """``out = w_app |P - G| + w_cov [empty]`` per pixel; returns ``(E_app, empty pixels)``."""
    h, w = cov.shape
    app = np.zeros(h, np.float64)
    empty = np.zeros(h, np.int64)
    for y in range(h):
        ta = 0.0
        te = 0
        for x in range(w):
            e = _cost(g[y, x], wmap[y, x], paint[y, x, 0], paint[y, x, 1], paint[y, x, 2], True, w_cov)
            ta += e
            if cov[y, x] == 0:
                te += 1
                e += w_cov
            out[y, x] = e
        app[y] = ta
        empty[y] = te
    return app.sum(), empty.sum()


@kernel
def hidden_strokes(nslots, alive, bbox, moff, mpool, opacity, h, w):
    """Strokes no pixel of which shows (opaque strokes above cover them): a reverse "over" pass."""
    trans = np.ones((h, w), np.float32)
    hidden = np.zeros(nslots, np.uint8)
    for s in range(nslots - 1, -1, -1):
        if alive[s] == 0:
            continue
        bx0, by0, bx1, by1 = bbox[s, 0], bbox[s, 1], bbox[s, 2], bbox[s, 3]
        bw = bx1 - bx0
        base = moff[s]
        keep = np.float32(1.0) - opacity[s]
        seen = False
        for y in range(by0, by1):
            row = base + (y - by0) * bw - bx0
            for x in range(bx0, bx1):
                if mpool[row + x]:
                    if trans[y, x] > 0:
                        seen = True
                    trans[y, x] *= keep
        hidden[s] = 0 if seen else 1
    return hidden
