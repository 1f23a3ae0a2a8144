"""numba kernels of a planar Delaunay triangulation for Litwinowicz's births
(:class:`~._stroke_video.Triangulation`).

Construction is a sweep-hull (the points in order of their distance from a seed triangle's
circumcentre, each joined to the part of the convex hull it sees, then Lawson's edge flips),
the scheme of Mapbox's Delaunator (V. Agafonkin), written anew here: triangles as vertex
triples, each edge's twin in ``halfedges`` (-1 on the hull).  Points are inserted later into
the triangle that contains them (a walk from the last one inserted), split in three and the
edges flipped again.  OpenCV's ``Subdiv2D`` did the same work in 15 ms for a frame's 19 000
centres at 640 x 272 (insertion) plus 1.4 ms per triangle list, and Litwinowicz's births ask
for the list once per subdivision pass and layer.

The predicates are plain float64 (as Delaunator's): for the centres of a painting, float32
positions on a pixel grid, the cocircular and collinear cases they may decide either way
give an equally valid triangulation.

Nothing here checks its arguments.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel

_STACK = 512  # depth of the flip stack (Delaunator's); deeper chains are left as they are


@kernel
def _orient(px, py, qx, qy, rx, ry):
    """Whether ``r`` lies to the side of the directed line ``p -> q`` that the sweep treats
    as 'visible' (Delaunator's sign convention)."""
    return (qy - py) * (rx - qx) - (qx - px) * (ry - qy) < 0.0


@kernel
def _in_circle(ax, ay, bx, by, cx, cy, px, py):
    dx, dy = ax - px, ay - py
    ex, ey = bx - px, by - py
    fx, fy = cx - px, cy - py
    ap = dx * dx + dy * dy
    bp = ex * ex + ey * ey
    cp = fx * fx + fy * fy
    return dx * (ey * cp - bp * fy) - dy * (ex * cp - bp * fx) + ap * (ex * fy - ey * fx) < 0.0


@kernel
def _circumcentre_offset(ax, ay, bx, by, cx, cy):
    """The circumcentre of ``(a, b, c)`` less ``a`` (infinite for collinear points)."""
    dx, dy = bx - ax, by - ay
    ex, ey = cx - ax, cy - ay
    bl = dx * dx + dy * dy
    cl = ex * ex + ey * ey
    d = dx * ey - dy * ex
    if d == 0.0:
        return np.inf, np.inf
    d = 0.5 / d
    return (ey * bl - dy * cl) * d, (dx * cl - ex * bl) * d


@kernel
def _circumradius2(ax, ay, bx, by, cx, cy):
    x, y = _circumcentre_offset(ax, ay, bx, by, cx, cy)
    return x * x + y * y


@kernel
def _pseudo_angle(dx, dy):
    s = abs(dx) + abs(dy)
    p = dx / s if s > 0 else 0.0
    return (3.0 - p if dy > 0 else 1.0 + p) / 4.0


@kernel
def _link(halfedges, a, b):
    halfedges[a] = b
    if b != -1:
        halfedges[b] = a


@kernel
def _add(tri, halfedges, t, i0, i1, i2, a, b, c):
    tri[t] = i0
    tri[t + 1] = i1
    tri[t + 2] = i2
    _link(halfedges, t, a)
    _link(halfedges, t + 1, b)
    _link(halfedges, t + 2, c)


@kernel
def _legalize(xy, tri, halfedges, a, stack, hull_tri, hull_prev, hull_start):
    """Lawson's flips from edge *a* (whose opposite vertex is the newest point); returns the
    edge that ends up opposite it (Delaunator's bookkeeping).  *hull_start* < 0: the hull is
    no longer kept (insertion after construction)."""
    i = 0
    ar = 0
    while True:
        b = halfedges[a]
        a0 = a - a % 3
        ar = a0 + (a + 2) % 3
        if b == -1:
            if i == 0:
                break
            i -= 1
            a = stack[i]
            continue
        b0 = b - b % 3
        al = a0 + (a + 1) % 3
        bl = b0 + (b + 2) % 3
        p0, pr, pl, p1 = tri[ar], tri[a], tri[al], tri[bl]
        if _in_circle(xy[p0, 0], xy[p0, 1], xy[pr, 0], xy[pr, 1], xy[pl, 0], xy[pl, 1],
                      xy[p1, 0], xy[p1, 1]):
            tri[a] = p1
            tri[b] = p0
            hbl = halfedges[bl]
            if hbl == -1 and hull_start >= 0:  # the flipped edge was on the hull
                e = hull_start
                while True:
                    if hull_tri[e] == bl:
                        hull_tri[e] = a
                        break
                    e = hull_prev[e]
                    if e == hull_start:
                        break
            _link(halfedges, a, hbl)
            _link(halfedges, b, halfedges[ar])
            _link(halfedges, ar, bl)
            br = b0 + (b + 1) % 3
            if i < stack.shape[0]:
                stack[i] = br
                i += 1
        else:
            if i == 0:
                break
            i -= 1
            a = stack[i]
    return ar


@kernel
def triangulate(xy, tri, halfedges):
    """Delaunay triangulation of the points *xy* ``(n, 2)`` float64: vertex triples into
    *tri* (int64, at least ``3 (2n - 5)``) and each edge's twin into *halfedges* (-1 on the
    hull).  Returns the number of entries used (three a triangle); 0 when the points are
    all collinear or fewer than three.  Points closer than 1e-12 to one taken earlier are
    left out."""
    n = xy.shape[0]
    if n < 3:
        return 0
    minx, miny, maxx, maxy = np.inf, np.inf, -np.inf, -np.inf
    for i in range(n):
        minx = min(minx, xy[i, 0])
        miny = min(miny, xy[i, 1])
        maxx = max(maxx, xy[i, 0])
        maxy = max(maxy, xy[i, 1])
    cx, cy = 0.5 * (minx + maxx), 0.5 * (miny + maxy)
    i0, i1, i2 = 0, 0, 0
    best = np.inf
    for i in range(n):  # the seed: the point nearest the middle, its nearest neighbour, ...
        d = (xy[i, 0] - cx) ** 2 + (xy[i, 1] - cy) ** 2
        if d < best:
            i0, best = i, d
    x0, y0 = xy[i0, 0], xy[i0, 1]
    best = np.inf
    for i in range(n):
        if i == i0:
            continue
        d = (xy[i, 0] - x0) ** 2 + (xy[i, 1] - y0) ** 2
        if 0.0 < d < best:
            i1, best = i, d
    x1, y1 = xy[i1, 0], xy[i1, 1]
    best = np.inf
    for i in range(n):  # ... and the point making the smallest circumcircle with both
        if i == i0 or i == i1:
            continue
        r = _circumradius2(x0, y0, x1, y1, xy[i, 0], xy[i, 1])
        if r < best:
            i2, best = i, r
    if best == np.inf:
        return 0
    x2, y2 = xy[i2, 0], xy[i2, 1]
    if _orient(x0, y0, x1, y1, x2, y2):
        i1, i2 = i2, i1
        x1, y1, x2, y2 = x2, y2, x1, y1
    ox, oy = _circumcentre_offset(x0, y0, x1, y1, x2, y2)
    ccx, ccy = x0 + ox, y0 + oy
    dist = np.empty(n)
    for i in range(n):
        dist[i] = (xy[i, 0] - ccx) ** 2 + (xy[i, 1] - ccy) ** 2
    ids = np.argsort(dist)
    hash_size = max(int(np.ceil(np.sqrt(n))), 1)
    hull_prev = np.zeros(n, np.int64)
    hull_next = np.zeros(n, np.int64)
    hull_tri = np.zeros(n, np.int64)
    hull_hash = np.full(hash_size, -1, np.int64)
    stack = np.empty(_STACK, np.int64)
    hull_start = i0
    hull_next[i0] = i1
    hull_prev[i2] = i1
    hull_next[i1] = i2
    hull_prev[i0] = i2
    hull_next[i2] = i0
    hull_prev[i1] = i0
    hull_tri[i0], hull_tri[i1], hull_tri[i2] = 0, 1, 2
    for v in (i0, i1, i2):
        k = int(np.floor(_pseudo_angle(xy[v, 0] - ccx, xy[v, 1] - ccy) * hash_size)) % hash_size
        hull_hash[k] = v
    _add(tri, halfedges, 0, i0, i1, i2, -1, -1, -1)
    used = 3
    xp, yp = np.nan, np.nan
    for k in range(n):
        i = ids[k]
        x, y = xy[i, 0], xy[i, 1]
        if abs(x - xp) <= 1e-12 and abs(y - yp) <= 1e-12:  # a duplicate of the last one
            continue
        xp, yp = x, y
        if i == i0 or i == i1 or i == i2:
            continue
        key = int(np.floor(_pseudo_angle(x - ccx, y - ccy) * hash_size)) % hash_size
        start = 0
        for j in range(hash_size):  # a hull edge near the point's angle
            start = hull_hash[(key + j) % hash_size]
            if start != -1 and start != hull_next[start]:
                break
        start = hull_prev[start]
        e = start
        while True:  # ... walked to one the point sees
            q = hull_next[e]
            if _orient(x, y, xy[e, 0], xy[e, 1], xy[q, 0], xy[q, 1]):
                break
            e = q
            if e == start:
                e = -1
                break
        if e == -1:  # on the hull already (a near-duplicate)
            continue
        t = used
        _add(tri, halfedges, t, e, i, hull_next[e], -1, -1, hull_tri[e])
        used += 3
        hull_tri[i] = _legalize(xy, tri, halfedges, t + 2, stack, hull_tri, hull_prev,
                                hull_start)
        hull_tri[e] = t
        nn = hull_next[e]
        while True:  # forwards along the hull, the edges it sees
            q = hull_next[nn]
            if not _orient(x, y, xy[nn, 0], xy[nn, 1], xy[q, 0], xy[q, 1]):
                break
            t = used
            _add(tri, halfedges, t, nn, i, q, hull_tri[i], -1, hull_tri[nn])
            used += 3
            hull_tri[i] = _legalize(xy, tri, halfedges, t + 2, stack, hull_tri, hull_prev,
                                    hull_start)
            hull_next[nn] = nn  # off the hull
            nn = q
        if e == start:  # and backwards
            while True:
                q = hull_prev[e]
                if not _orient(x, y, xy[q, 0], xy[q, 1], xy[e, 0], xy[e, 1]):
                    break
                t = used
                _add(tri, halfedges, t, q, i, e, -1, hull_tri[e], hull_tri[q])
                used += 3
                _legalize(xy, tri, halfedges, t + 2, stack, hull_tri, hull_prev, hull_start)
                hull_tri[q] = t
                hull_next[e] = e
                e = q
        hull_start = e
        hull_prev[i] = e
        hull_next[e] = i
        hull_prev[nn] = i
        hull_next[i] = nn
        hull_hash[int(np.floor(_pseudo_angle(x - ccx, y - ccy) * hash_size)) % hash_size] = i
        hull_hash[int(np.floor(_pseudo_angle(xy[e, 0] - ccx, xy[e, 1] - ccy) * hash_size))
                  % hash_size] = e
    return used


@kernel
def _side(xy, a, b, px, py):
    """Twice the signed area of ``(a, b, p)``."""
    return (xy[b, 0] - xy[a, 0]) * (py - xy[a, 1]) - (xy[b, 1] - xy[a, 1]) * (px - xy[a, 0])


@kernel
def insert(xy, first, tri, halfedges, used, start):
    """Insert the points ``xy[first:]`` into the triangulation (``tri[:used]``): each is
    found by a walk from the triangle of the one before (*start*: an edge to begin with),
    its triangle split in three, the edges flipped.  Points outside the triangulation or on
    a vertex are left out.  *tri* and *halfedges* must have room for two more triangles a
    point.  Returns the entries used."""
    stack = np.empty(_STACK, np.int64)
    none = np.zeros(1, np.int64)
    t = start - start % 3
    for i in range(first, xy.shape[0]):
        px, py = xy[i, 0], xy[i, 1]
        found = False
        for step in range(used):  # the walk: across an edge the point lies beyond
            a, b, c = tri[t], tri[t + 1], tri[t + 2]
            sign = _side(xy, a, b, xy[c, 0], xy[c, 1])
            moved = False
            for j in range(3):  # (the first edge tried turns: no walk goes round in circles)
                k = (j + step) % 3
                h = halfedges[t + k]
                if sign == 0.0:  # a flat triangle (points along the border): through it
                    if h != -1:
                        t = h - h % 3
                        moved = True
                        break
                    continue
                if _side(xy, tri[t + k], tri[t + (k + 1) % 3], px, py) * sign < 0.0:
                    if h != -1:
                        t = h - h % 3
                        moved = True
                    break
            if not moved:
                found = True
                break
        if not found:
            continue
        a, b, c = tri[t], tri[t + 1], tri[t + 2]
        if (xy[a, 0] == px and xy[a, 1] == py) or (xy[b, 0] == px and xy[b, 1] == py) or \
                (xy[c, 0] == px and xy[c, 1] == py):
            continue
        # outside the hull (a walk stopped at a hull edge): left out
        if min(_side(xy, a, b, px, py) * _side(xy, a, b, xy[c, 0], xy[c, 1]),
               _side(xy, b, c, px, py) * _side(xy, b, c, xy[a, 0], xy[a, 1]),
               _side(xy, c, a, px, py) * _side(xy, c, a, xy[b, 0], xy[b, 1])) < 0.0:
            continue
        h0, h1, h2 = halfedges[t], halfedges[t + 1], halfedges[t + 2]
        t1, t2 = used, used + 3
        used += 6
        # (a, b, p) in t, (b, c, p) in t1, (c, a, p) in t2: the orientation of (a, b, c)
        _add(tri, halfedges, t, a, b, i, h0, t1 + 2, t2 + 1)
        _add(tri, halfedges, t1, b, c, i, h1, t2 + 2, t + 1)
        _add(tri, halfedges, t2, c, a, i, h2, t + 2, t1 + 1)
        _legalize(xy, tri, halfedges, t, stack, none, none, -1)
        _legalize(xy, tri, halfedges, t1, stack, none, none, -1)
        _legalize(xy, tri, halfedges, t2, stack, none, none, -1)
    return used


@kernel
def big_centroids(xy, tri, used, min_area, out):
    """Centroids ``out[:k]`` of the triangles of ``tri[:used]`` with an area above
    *min_area*; returns *k*."""
    k = 0
    for t in range(0, used, 3):
        a, b, c = tri[t], tri[t + 1], tri[t + 2]
        area = 0.5 * abs(_side(xy, a, b, xy[c, 0], xy[c, 1]))
        if area > min_area:
            out[k, 0] = (xy[a, 0] + xy[b, 0] + xy[c, 0]) / 3.0
            out[k, 1] = (xy[a, 1] + xy[b, 1] + xy[c, 1]) / 3.0
            k += 1
    return k
