"""Death by density (:func:`brushwork.video._stroke_video.thin_out`) and the births' distance
tests, whose loops over the points run on a grid of cells in numba kernels
(:class:`~brushwork.video._stroke_video.PointGrid`)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from brushwork.video._stroke_video import PointGrid, thin_out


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


@pytest.mark.parametrize("spread", [1.0, 10000.0])
def test_the_generator_is_drawn_only_when_someone_dies(spread):
    """The order of the deaths is drawn from the generator only where two points are close
    (a static shot draws nothing): after thin_out, the generator is where it would be after
    one permutation of the points, or untouched."""
    xy = np.random.default_rng(5).random((300, 2)) * spread
    rng, ref = np.random.default_rng(9), np.random.default_rng(9)
    keep = thin_out(xy, 2.0, rng)
    dies = not keep.all()
    assert dies is (spread == 1.0)
    if dies:
        ref.permutation(len(xy))
    assert rng.bit_generator.state == ref.bit_generator.state
    assert rng.random() == ref.random()


def test_the_survivors_keep_the_distance():
    xy = np.random.default_rng(3).random((2000, 2)) * 100
    keep = thin_out(xy, 3.0, np.random.default_rng(4))
    assert 0 < keep.sum() < len(xy)
    assert not len(cKDTree(xy[keep]).query_pairs(3.0 * (1.0 - 1e-5)))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 150), st.integers(0, 40), st.floats(0.05, 30.0), st.integers(0, 2**31 - 1))
def test_the_grids_tests_are_the_distances_point_by_point(n, m, distance, seed):
    """Close points (a query point near a stored one; a point near an earlier one that is
    kept), including points far apart, off the canvas and on top of each other."""
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * rng.choice([5.0, 60.0, 3000.0])
    xy[: n // 10] = xy[n // 10: 2 * (n // 10)]  # duplicates
    q = rng.random((m, 2)) * 80 - 10
    grid = PointGrid(xy, distance)
    d = np.hypot(*(q[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) if n else np.zeros((m, 0))
    assert np.array_equal(grid.near(q, distance), (d < distance).any(axis=1))
    keep = np.ones(n, bool)
    grid.thin(np.arange(n), distance, keep, earlier=True)
    want = np.ones(n, bool)  # greedy in index order: born unless an earlier one born is close
    for i in range(n):
        dd = np.hypot(*(xy[:i][want[:i]] - xy[i]).T)
        want[i] = not (dd <= distance).any()
    assert np.array_equal(keep, want)


def test_a_grid_refuses_a_distance_wider_than_its_cells():
    grid = PointGrid(np.random.default_rng(0).random((50, 2)) * 10, 1.0)
    with pytest.raises(ValueError, match="wider than the grid's cells"):
        grid.near(np.zeros((1, 2)), 2.0)
