"""The Delaunay triangulation of Litwinowicz's births (:mod:`brushwork.video._delaunay_kernels`,
:class:`~brushwork.video._stroke_video.Triangulation`): the same triangles as Qhull's
(``scipy.spatial.Delaunay``) for points in general position, built at once or point by point."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay

from brushwork.video import _delaunay_kernels as K
from brushwork.video._stroke_video import Triangulation


def _triangles(tri) -> set:
    return {tuple(sorted(t)) for t in np.asarray(tri).reshape(-1, 3).tolist()}


def _check_twins(tri, halfedges, used):
    """Every edge's twin runs the other way between the same two vertices."""
    for e in range(used):
        h = halfedges[e]
        if h == -1:
            continue
        assert halfedges[h] == e
        nxt = lambda k: k - k % 3 + (k + 1) % 3  # noqa: E731
        assert (tri[e], tri[nxt(e)]) == (tri[nxt(h)], tri[h])


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 400), st.integers(0, 2**31 - 1))
def test_the_sweep_gives_qhulls_triangles(n, seed):
    xy = np.random.default_rng(seed).random((n, 2)) * [640.0, 272.0]
    tri = np.empty(3 * (2 * n + 2), np.int64)
    he = np.empty_like(tri)
    used = K.triangulate(xy, tri, he)
    assert _triangles(tri[:used]) == _triangles(Delaunay(xy).simplices)
    _check_twins(tri, he, used)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 300), st.integers(0, 2**31 - 1))
def test_points_inserted_one_by_one_give_qhulls_triangles(n, seed):
    rng = np.random.default_rng(seed)
    corners = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 60.0], [100.0, 60.0]])
    xy = np.concatenate([corners, rng.random((n, 2)) * [99.0, 59.0] + 0.5])
    tri = np.empty(3 * (2 * len(xy) + 2), np.int64)
    he = np.empty_like(tri)
    used = K.triangulate(xy[:4], tri, he)
    used = K.insert(xy, 4, tri, he, used, 0)
    got = _triangles(tri[:used])
    want = _triangles(Delaunay(xy).simplices)
    # the corners are cocircular: either diagonal of a cell with no point inside is Delaunay
    assert len(got) == len(want) == 2 * len(xy) - 6
    assert len(got ^ want) <= 4
    _check_twins(tri, he, used)


def test_a_canvas_triangulation_finds_the_big_triangles_and_skips_duplicates():
    rng = np.random.default_rng(5)
    h, w = 90, 160
    gy, gx = np.mgrid[2:h - 2:4.0, 2:w - 2:4.0]
    xy = np.stack([gx.ravel(), gy.ravel()], 1) + rng.uniform(-1.0, 1.0, (gx.size, 2))
    xy = xy[rng.random(len(xy)) > 0.05]  # holes
    t = Triangulation((h, w), np.concatenate([xy, xy[:50]]))  # with duplicates
    corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]])
    pts = np.concatenate([corners, xy.astype(np.float32)])
    assert t.used // 3 == 2 * len(pts) - 6  # every point once, the canvas covered
    ref = Delaunay(pts)
    tri = pts[ref.simplices]
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    want = np.sort(tri[area > 12.0].mean(axis=1), axis=0)
    got = np.sort(t.centroids(12.0), axis=0)
    assert len(want) > 10
    assert got.shape == want.shape and np.allclose(got, want)
    more = rng.uniform([1, 1], [w - 2, h - 2], (30, 2))
    t.insert(more)
    assert t.used // 3 == 2 * (len(pts) + 30) - 6
    assert len(t.triangles()) == t.used // 3
