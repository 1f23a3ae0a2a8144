"""Death by density (:func:`brushwork.video._stroke_video.thin_out`), whose loop over the
points in random order is a numba kernel (``_stroke_video_kernels.thin_in_order``)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from brushwork.video._stroke_video import thin_out


def _brute_force(xy, distance, rng):
    """The rule with no index: points in the order of a random permutation's ranks, each dies
    if a point still alive lies closer than the distance."""
    n = len(xy)
    keep = np.ones(n, bool)
    if n < 2:
        return keep
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    close = (d < distance * (1.0 - 1e-5)) & ~np.eye(n, dtype=bool)
    rank = rng.permutation(n)
    for i in np.argsort(rank).tolist():
        if close[i].any() and keep[close[i]].any():
            keep[i] = False
    return keep


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 200), st.floats(0.5, 20.0), st.integers(0, 2**31 - 1))
def test_the_compiled_deaths_are_the_rule_applied_point_by_point(n, distance, seed):
    xy = np.random.default_rng(seed).random((n, 2)) * 60
    got = thin_out(xy, distance, np.random.default_rng(seed + 1))
    assert np.array_equal(got, _brute_force(xy, distance, np.random.default_rng(seed + 1)))


def test_the_survivors_keep_the_distance():
    xy = np.random.default_rng(3).random((2000, 2)) * 100
    keep = thin_out(xy, 3.0, np.random.default_rng(4))
    assert 0 < keep.sum() < len(xy)
    assert not len(cKDTree(xy[keep]).query_pairs(3.0 * (1.0 - 1e-5)))
