"""Orientation interpolation from strong edges (brushwork.strokes.orientation)."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from brushwork.errors import InputError
from brushwork.fields import sobel_gradients
from brushwork.fields.blur import gaussian_blur
from brushwork.fields.orientation import fill_orientation, gradient_tangent, guide_field, stroke_orientation
from brushwork.guides import check_mask


def _angle_between(a, b):
    """Angle in degrees between orientation fields (mod 180)."""
    dot = np.abs((a * b).sum(axis=-1))
    return np.degrees(np.arccos(np.clip(dot, 0.0, 1.0)))


def _direct_fill(tangent, known):
    """Reference: Laplace equation of (cos 2t, sin 2t) solved exactly with a sparse solver."""
    h, w = known.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    diag = np.zeros(h * w)
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        ys, xs = np.mgrid[:h, :w]
        ok = (ys + dy >= 0) & (ys + dy < h) & (xs + dx >= 0) & (xs + dx < w) & ~known
        rows.append(idx[ok])
        cols.append(idx[ys[ok] + dy, xs[ok] + dx])
        vals.append(-np.ones(ok.sum()))
        diag[idx[ok]] += 1
    diag[known.ravel()] = 1
    A = sp.csr_matrix((np.concatenate(vals + [diag]),
                       (np.concatenate(rows + [np.arange(h * w)]), np.concatenate(cols + [np.arange(h * w)]))),
                      shape=(h * w, h * w))
    tx, ty = tangent[..., 0].astype(np.float64), tangent[..., 1].astype(np.float64)
    c = sla.spsolve(A, np.where(known, tx * tx - ty * ty, 0).ravel())
    s = sla.spsolve(A, np.where(known, 2 * tx * ty, 0).ravel())
    theta = 0.5 * np.arctan2(s, c).reshape(h, w)
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def _rings(n=128, width=16):
    """Concentric step rings: strong edges whose tangents are circles around the centre."""
    y, x = np.mgrid[:n, :n].astype(np.float64)
    c = (n - 1) / 2
    r = np.hypot(x - c, y - c)
    img = np.where((r // width) % 2 == 0, 0.25, 0.75).astype(np.float32)
    circle = np.stack([-(y - c), x - c], axis=-1) / np.maximum(r, 1e-9)[..., None]
    return img, r, circle


def test_fill_agrees_with_a_direct_sparse_solve(astronaut):
    gray = gaussian_blur(np.ascontiguousarray(astronaut.mean(axis=2)), 2.0)
    gx, gy = sobel_gradients(gray)
    known = np.hypot(gx, gy) >= 0.03
    assert 0.05 < known.mean() < 0.6
    t = gradient_tangent(gx, gy)
    ours = fill_orientation(t, known)
    ref = _direct_fill(t, known)
    err = _angle_between(ours, ref)[~known]
    assert err.mean() < 2.5 and np.percentile(err, 90) < 6.0


def test_interpolation_reproduces_a_smooth_field_away_from_the_edges():
    img, r, circle = _rings()
    gx, gy = sobel_gradients(gaussian_blur(img, 1.5))
    tangent, known = stroke_orientation(gx, gy, threshold=0.02)
    away = ~known & (r > 20) & (r < 60)
    assert away.sum() > 3000
    err = _angle_between(tangent, circle)[away]
    assert err.mean() < 3.0 and np.percentile(err, 95) < 8.0
    # without interpolation the weak gradients between the rings point anywhere
    raw, _ = stroke_orientation(gx, gy, threshold=0.02, interpolate=False)
    assert _angle_between(raw, circle)[away].mean() > 3 * err.mean()


def test_strong_edges_keep_their_own_tangent():
    img, r, circle = _rings()
    gx, gy = sobel_gradients(gaussian_blur(img, 1.5))
    tangent, known = stroke_orientation(gx, gy, threshold=0.02)
    np.testing.assert_array_equal(tangent[known], gradient_tangent(gx, gy)[known])
    inside = known & (r > 10) & (r < 60)
    assert _angle_between(tangent, circle)[inside].mean() < 4.0
    np.testing.assert_allclose(np.hypot(tangent[..., 0], tangent[..., 1]), 1.0, atol=1e-5)


def test_constant_constraints_give_a_constant_field():
    t = np.zeros((50, 70, 2), np.float32)
    a = np.radians(30.0)
    t[...] = (np.cos(a), np.sin(a))
    known = np.zeros((50, 70), bool)
    known[10, 5], known[40, 60], known[25, 30:40] = True, True, True
    out = fill_orientation(t, known)
    assert _angle_between(out, t).max() < 0.01


def test_guide_angles_and_vectors():
    angles = np.full((20, 30), np.nan)
    angles[5, :] = np.pi / 2  # a vertical guide line; the rest unknown
    t, known = guide_field(angles, (20, 30))
    assert known.sum() == 30 and np.allclose(t[5], (0.0, 1.0), atol=1e-6)
    filled, _ = stroke_orientation(np.zeros((20, 30), np.float32), np.zeros((20, 30), np.float32),
                                   threshold=0.1, orientation=angles)
    assert np.abs(filled[..., 1]).min() > 0.999  # the guide's direction fills the canvas
    vec = np.zeros((20, 30, 2))
    vec[:, :, 0] = -3.0  # length and sign do not matter
    t, known = guide_field(vec, (20, 30))
    assert known.all() and np.allclose(np.abs(t[..., 0]), 1.0)


@pytest.mark.parametrize("bad, match", [
    (np.zeros((5, 5)), "shape"),
    (np.full((20, 30), np.nan), "no direction"),
    (np.zeros((20, 30, 2)), "no direction"),
    (np.full((20, 30), np.inf), "infinite"),
    (np.zeros((20, 30), dtype=object), "dtype"),
])
def test_guide_errors(bad, match):
    with pytest.raises(InputError, match=match):
        guide_field(bad, (20, 30))


def test_mask_checks():
    assert check_mask(np.ones((4, 6, 3)), (4, 6)).shape == (4, 6)
    with pytest.raises(InputError, match="4x6"):
        check_mask(np.ones((5, 6)), (4, 6))
    with pytest.raises(InputError, match=r"\[0, 1\]"):
        check_mask(np.full((4, 6), 2.0), (4, 6))
    with pytest.raises(InputError, match="as_float32"):
        check_mask(np.ones((4, 6), np.uint8), (4, 6))
