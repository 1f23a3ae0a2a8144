"""Curves against independent formulations: Barry-Goldman Catmull-Rom, the B-spline basis matrix."""

import numpy as np
import pytest

from brushwork.errors import ParameterError
from brushwork.strokes import StrokeSet, bezier_segments, sample_curves, stroke_lengths
from brushwork.strokes.curves import evaluate_bezier

T = np.linspace(0.0, 1.0, 41)


def _strokes(points, curve, **kw):
    return StrokeSet.from_lists(points, 2.0, (0, 0, 0), shape=(200, 200), curve=curve, **kw)


def _extended(p):
    """Control points with the mirrored phantom ends 2 P0 - P1 and 2 Pm-1 - Pm-2."""
    return np.concatenate([[2 * p[0] - p[1]], p, [2 * p[-1] - p[-2]]])


def _barry_goldman(p0, p1, p2, p3, t, alpha):
    """Catmull-Rom point on [p1, p2] by the pyramid of linear interpolations (Barry & Goldman)."""
    k0 = 0.0
    k1 = k0 + np.linalg.norm(p1 - p0) ** alpha
    k2 = k1 + np.linalg.norm(p2 - p1) ** alpha
    k3 = k2 + np.linalg.norm(p3 - p2) ** alpha
    u = (k1 + t * (k2 - k1))[:, None]

    def lerp(a, b, ka, kb):
        return (kb - u) / (kb - ka) * a + (u - ka) / (kb - ka) * b

    a1, a2, a3 = lerp(p0, p1, k0, k1), lerp(p1, p2, k1, k2), lerp(p2, p3, k2, k3)
    b1, b2 = lerp(a1, a2, k0, k2), lerp(a2, a3, k1, k3)
    return lerp(b1, b2, k1, k2)


def _bspline(q0, q1, q2, q3, t):
    t = t[:, None]
    return ((1 - t) ** 3 * q0 + (3 * t ** 3 - 6 * t ** 2 + 4) * q1
            + (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) * q2 + t ** 3 * q3) / 6.0


@pytest.fixture()
def wiggle():
    rng = np.random.default_rng(0)
    return np.cumsum(rng.uniform(-12, 20, (7, 2)), axis=0).astype(np.float32).astype(np.float64) + 50


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
def test_catmull_rom_matches_barry_goldman(wiggle, alpha):
    control, off = bezier_segments(_strokes([wiggle], "catmull-rom"), alpha=alpha)
    q = _extended(wiggle)
    assert off.tolist() == [0, len(wiggle) - 1]
    for j in range(len(wiggle) - 1):
        ref = _barry_goldman(q[j], q[j + 1], q[j + 2], q[j + 3], T, alpha)
        np.testing.assert_allclose(evaluate_bezier(control[j:j + 1], T), ref, atol=1e-9)


def test_bspline_matches_basis_matrix(wiggle):
    control, _ = bezier_segments(_strokes([wiggle], "bspline"))
    q = _extended(wiggle)
    for j in range(len(wiggle) - 1):
        ref = _bspline(q[j], q[j + 1], q[j + 2], q[j + 3], T)
        np.testing.assert_allclose(evaluate_bezier(control[j:j + 1], T), ref, atol=1e-9)


@pytest.mark.parametrize("curve", ["catmull-rom", "bspline", "polyline"])
def test_curves_start_and_end_on_the_end_points(wiggle, curve):
    v, off = sample_curves(_strokes([wiggle], curve))
    np.testing.assert_allclose(v[0], wiggle[0], atol=1e-4)
    np.testing.assert_allclose(v[-1], wiggle[-1], atol=1e-4)


@pytest.mark.parametrize("curve", ["catmull-rom", "polyline"])
def test_interpolating_curves_pass_through_every_control_point(wiggle, curve):
    v, _ = sample_curves(_strokes([wiggle], curve))
    for p in wiggle:
        assert np.min(np.hypot(*(v - p).T)) < 1e-4


def test_bspline_of_collinear_points_stays_on_the_line():
    t = np.array([0.0, 0.7, 2.5, 3.0, 6.0, 6.5])[:, None]
    pts = np.array([10.0, 20.0]) + t * np.array([3.0, 1.5])
    v, _ = sample_curves(_strokes([pts], "bspline"), tolerance=0.01)
    d = np.array([3.0, 1.5]) / np.hypot(3.0, 1.5)
    off_line = (v[:, 0] - 10.0) * d[1] - (v[:, 1] - 20.0) * d[0]
    assert np.abs(off_line).max() < 1e-4


@pytest.mark.parametrize("curve, alpha", [("bspline", 0.5), ("polyline", 0.5), ("catmull-rom", 0.0)])
def test_affine_invariance(wiggle, curve, alpha):
    A = np.array([[1.3, 0.4], [-0.2, 0.7]])
    b = np.array([5.0, -3.0])
    c1, _ = bezier_segments(_strokes([wiggle], curve), alpha=alpha)
    c2, _ = bezier_segments(_strokes([wiggle @ A.T + b], curve), alpha=alpha)
    np.testing.assert_allclose(c2, c1 @ A.T + b, atol=1e-3)  # float32 control points


def test_centripetal_catmull_rom_is_similarity_invariant(wiggle):
    th = 0.6
    R = 1.7 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    c1, _ = bezier_segments(_strokes([wiggle], "catmull-rom"))
    c2, _ = bezier_segments(_strokes([wiggle @ R.T + 3.0], "catmull-rom"))
    np.testing.assert_allclose(c2, c1 @ R.T + 3.0, atol=1e-3)


@pytest.mark.parametrize("tol", [0.02, 0.25, 1.0])
def test_flattening_stays_within_tolerance(wiggle, tol):
    s = _strokes([wiggle, wiggle[:3] * 0.3 + 20], "catmull-rom")
    v, off = sample_curves(s, tolerance=tol)
    control, seg = bezier_segments(s)
    dense = np.linspace(0, 1, 400)
    for i in range(len(s)):
        poly = v[off[i]:off[i + 1]].astype(np.float64)
        a, b = poly[:-1], poly[1:]
        pts = np.concatenate([evaluate_bezier(control[g:g + 1], dense) for g in range(seg[i], seg[i + 1])])
        ab = b - a
        t = np.clip(((pts[:, None] - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0, 1)
        dist = np.hypot(*(pts[:, None] - a - t[..., None] * ab).transpose(2, 0, 1)).min(axis=1)
        assert dist.max() <= tol + 1e-4
    coarse, _ = sample_curves(s, tolerance=1.0)
    fine, _ = sample_curves(s, tolerance=0.02)
    assert len(fine) > len(coarse)


def test_dabs_and_repeated_points():
    s = _strokes([[(5, 5)], [(1, 1), (1, 1), (1, 1), (4, 4)], [(2, 2), (2, 2)]], "catmull-rom")
    v, off = sample_curves(s)
    assert np.isfinite(v).all()
    np.testing.assert_array_equal(v[off[0]:off[1]], [[5, 5], [5, 5]])
    np.testing.assert_array_equal(np.unique(v[off[2]:off[3]], axis=0), [[2, 2]])
    np.testing.assert_allclose(stroke_lengths(s), [0.0, np.hypot(3, 3), 0.0], atol=1e-3)


def test_straight_and_circular_lengths():
    th = np.linspace(0, np.pi, 9)
    circle = np.stack([50 + 30 * np.cos(th), 50 + 30 * np.sin(th)], axis=1)
    s = _strokes([[(0, 0), (30, 40)], circle], "catmull-rom")
    lengths = stroke_lengths(s)
    assert lengths[0] == pytest.approx(50.0, abs=1e-3)
    assert lengths[1] == pytest.approx(30 * np.pi, rel=2e-3)  # centripetal CR through 9 points of a circle


def test_alpha_and_tolerance_checked():
    s = _strokes([[(0, 0), (1, 1)]], "catmull-rom")
    with pytest.raises(ParameterError, match=r"alpha must be in \[0, 1\]"):
        bezier_segments(s, alpha=2.0)
    with pytest.raises(ParameterError, match="tolerance must be > 0"):
        sample_curves(s, tolerance=0.0)


def test_kernel_curve_codes_follow_the_model():
    from brushwork.strokes import CURVES, _curves_kernels as _kernels

    assert (_kernels.POLYLINE, _kernels.CATMULL_ROM, _kernels.BSPLINE) == tuple(
        CURVES.index(k) for k in ("polyline", "catmull-rom", "bspline"))
