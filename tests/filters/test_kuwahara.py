"""Kuwahara family: brute-force references, the pykuwahara peer and the papers' claims, measured."""

import numpy as np
import pytest
from helpers import photo as astronaut_crop

from brushwork import debug
from brushwork.errors import ParameterError
from brushwork.fields import structure_tensor, tensor_eigen
from brushwork.filters import kuwahara_weights as kw
from brushwork.filters.kuwahara import (_classic, anisotropic_kuwahara, classic_kuwahara,
                                        generalized_kuwahara, kuwahara, weighted_kuwahara)

METHODS = ["classic", "weighted", "generalized", "anisotropic"]
SMOOTH = METHODS[1:]  # the methods with the smooth combination sum s^-q m / sum s^-q


def _padded(img: np.ndarray, pad: int) -> np.ndarray:
    """float64 (H, W, C) copy mirrored without repeating the edge (= BORDER_REFLECT_101)."""
    img3 = img if img.ndim == 3 else img[..., None]
    return np.pad(img3.astype(np.float64), ((pad, pad), (pad, pad), (0, 0)), mode="reflect")


def _brute_classic(img: np.ndarray, r: int):
    """The tutorial's definition pixel by pixel: W_0..W_3, variance summed over channels."""
    P = _padded(img, r)
    h, w = img.shape[:2]
    out = np.empty((h, w, P.shape[2]))
    variances = np.empty((h, w, 4))
    for y in range(h):
        for x in range(w):
            py, px = y + r, x + r
            regions = [P[py:py + r + 1, px - r:px + 1], P[py:py + r + 1, px:px + r + 1],
                       P[py - r:py + 1, px:px + r + 1], P[py - r:py + 1, px - r:px + 1]]
            var = [float(reg.var(axis=(0, 1)).sum()) for reg in regions]
            variances[y, x] = var
            out[y, x] = regions[int(np.argmin(var))].mean(axis=(0, 1))
    return out.reshape(img.shape), variances


def _combine(means: np.ndarray, second: np.ndarray, q: float) -> np.ndarray:
    """sum w_k m_k / sum w_k with w_k = 1 / (1 + (255 s_k)^q), s_k^2 the summed variance."""
    var = np.maximum(second - (means * means).sum(axis=1), 0.0)
    wk = 1.0 / (1.0 + (255.0 * np.sqrt(var)) ** q)
    return (wk[:, None] * means).sum(axis=0) / wk.sum()


def _brute_sectors(P, y, x, dys, dxs, weights, q):
    """One output pixel from (N, ...) sector weights over offsets dys, dxs of padded P."""
    f = P[y + dys, x + dxs].reshape(-1, P.shape[2])
    wk = weights.reshape(weights.shape[0], -1)
    total = wk.sum(axis=1)
    means = wk @ f / total[:, None]
    second = wk @ (f * f).sum(axis=1) / total
    return _combine(means, second, q)


def _brute_anisotropic(img, y, x, r, q=8.0, alpha=1.0, kind="polynomial"):
    """Pure NumPy over the ellipse of one pixel (Kyprianidis et al. 2009)."""
    eig = tensor_eigen(structure_tensor(img, sigma_smooth=2.0))
    tx, ty = eig.tangent[y, x].astype(np.float64)
    A = float(eig.anisotropy[y, x])
    a = r * np.clip((alpha + A) / alpha, 0.1, 2.0)
    b = r * np.clip(alpha / (alpha + A), 0.1, 2.0)
    pad = 2 * r + 1
    dys, dxs = np.mgrid[-pad:pad + 1, -pad:pad + 1]
    vx = (tx * dxs + ty * dys) / a  # along the tangent, in units of a
    vy = (-ty * dxs + tx * dys) / b  # across it, in units of b
    weights = kw.polynomial_weights(vx, vy) if kind == "polynomial" else kw.convolution_weights(vx, vy)
    return _brute_sectors(_padded(img, pad), y + pad, x + pad, dys, dxs, weights, q)


def _noisy(img: np.ndarray, sigma: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(img + rng.normal(0.0, sigma, img.shape), 0.0, 1.0).astype(np.float32)


# --------------------------------------------------------------------------- references


@pytest.mark.parametrize("r", [1, 2, 5, 24])
@pytest.mark.parametrize("channels", [3, 1])
def test_classic_equals_brute_force_including_borders(r, channels):
    rng = np.random.default_rng(r)
    img = rng.random((20, 24, channels) if channels == 3 else (20, 24), dtype=np.float32)
    ref, variances = _brute_classic(img, r)
    np.testing.assert_allclose(classic_kuwahara(img, radius=r), ref, atol=1e-6, rtol=0)
    # the chosen sub-region too, wherever the minimum is unique (mirrored borders make ties)
    _, chosen = _classic(img, r)
    srt = np.sort(variances, axis=2)
    unique = srt[..., 1] - srt[..., 0] > 1e-9
    np.testing.assert_array_equal(chosen[unique], np.argmin(variances, axis=2)[unique])


def test_classic_agrees_with_pykuwahara():
    pykuwahara = pytest.importorskip("pykuwahara")
    # pykuwahara: window 2r+1, four (r+1)x(r+1) quadrants, BORDER_REFLECT_101 like ours.
    img, r = astronaut_crop(), 4
    gray = np.ascontiguousarray(img.mean(axis=2))
    # Gray: the same selection rule, so the same picture (near-ties aside: pykuwahara's
    # float32 E[x^2] - E[x]^2 against our float64 sums).
    diff = np.abs(classic_kuwahara(gray, radius=r) - pykuwahara.kuwahara(gray, method="mean", radius=r))
    assert np.mean(diff <= 1 / 255) > 0.999
    assert np.median(diff) < 1e-6
    # RGB: pykuwahara picks by the variance of a BGR->gray conversion, we by the summed channel
    # variances (Kyprianidis), so a few percent of interior pixels pick another quadrant.
    diff = np.abs(classic_kuwahara(img, radius=r) - pykuwahara.kuwahara(img, method="mean", radius=r))
    inner = diff[2 * r:-2 * r, 2 * r:-2 * r]
    assert inner.mean() < 1 / 255
    assert np.mean(inner.max(axis=2) <= 1 / 255) > 0.9


@pytest.mark.parametrize("kind", ["polynomial", "convolution"])
def test_anisotropic_pixels_equal_brute_force_over_the_ellipse(kind):
    img = astronaut_crop()[:64, :80].copy()
    out = anisotropic_kuwahara(img, radius=5, weights=kind)
    eig = tensor_eigen(structure_tensor(img, sigma_smooth=2.0))
    pixels = [(0, 0), (63, 79), (31, 2), (20, 40), (45, 60)]
    pixels.append(np.unravel_index(np.argmax(eig.anisotropy[8:-8, 8:-8]), (48, 64)))
    pixels[-1] = (pixels[-1][0] + 8, pixels[-1][1] + 8)  # the most elongated ellipse
    for y, x in pixels:
        np.testing.assert_allclose(out[y, x], _brute_anisotropic(img, y, x, 5, kind=kind),
                                   atol=1e-4, err_msg=f"pixel {(y, x)}")


@pytest.mark.parametrize("kind", ["polynomial", "convolution"])
def test_generalized_pixels_equal_brute_force(kind):
    img, r = astronaut_crop()[:48, :48].copy(), 5
    out = generalized_kuwahara(img, radius=r, weights=kind)
    dys, dxs = np.mgrid[-r:r + 1, -r:r + 1]
    weights = (kw.polynomial_weights if kind == "polynomial" else kw.convolution_weights)(dxs / r, dys / r)
    if kind == "convolution":  # the entries drop weights below 1e-4 of the largest
        weights = np.where(weights > 1e-4 * weights.max(), weights, 0.0)
    P = _padded(img, r)
    for y, x in [(0, 0), (47, 47), (10, 30), (25, 3)]:
        np.testing.assert_allclose(out[y, x], _brute_sectors(P, y + r, x + r, dys, dxs, weights, 8.0),
                                   atol=1e-4)


def test_weighted_pixels_equal_brute_force():
    img, r = astronaut_crop()[:40, :40].copy(), 4
    out = weighted_kuwahara(img, radius=r)
    dys, dxs = np.mgrid[-r:r + 1, -r:r + 1]
    g = np.exp(-(dxs**2 + dys**2) / (2 * (r / 2) ** 2))
    masks = [(dxs <= 0) & (dys >= 0), (dxs >= 0) & (dys >= 0),  # W_0, W_1 (y = row, down)
             (dxs >= 0) & (dys <= 0), (dxs <= 0) & (dys <= 0)]  # W_2, W_3
    weights = np.array([np.where(m, g, 0.0) for m in masks])
    P = _padded(img, r)
    for y, x in [(0, 0), (39, 39), (20, 11)]:
        np.testing.assert_allclose(out[y, x], _brute_sectors(P, y + r, x + r, dys, dxs, weights, 8.0),
                                   atol=1e-4)


def test_sector_weights_are_a_partition_of_a_gaussian():
    v = np.linspace(-0.99, 0.99, 41)
    vx, vy = np.meshgrid(v, v)
    inside = vx**2 + vy**2 <= 1
    poly = kw.polynomial_weights(vx, vy).sum(axis=0)
    np.testing.assert_allclose(poly[inside], np.exp(-(vx**2 + vy**2) / (2 * 0.4**2))[inside], rtol=1e-9)
    conv = kw.convolution_weights(vx, vy)
    np.testing.assert_allclose(conv.sum(axis=0)[inside],
                               np.exp(-(vx**2 + vy**2) / (2 * 0.5**2))[inside], rtol=2e-3)
    # sector 0 points along +x: its weight is largest on the +x axis, nil on the -x axis
    assert conv[0][20, 35] > 10 * conv[0][20, 5] and kw.polynomial_weights(-0.8, 0.0)[0] == 0.0


# --------------------------------------------------------------------------- paper properties


@pytest.mark.parametrize("method", METHODS)
def test_step_edge_and_corner_stay_sharp_while_noise_is_reduced(method, noisy_step_edge):
    out = kuwahara(noisy_step_edge, method=method, radius=4)
    profile = out[8:-8].mean(axis=(0, 2))
    np.testing.assert_allclose(profile[26:31], 0.2, atol=0.01)  # no blur up to the edge ...
    np.testing.assert_allclose(profile[32:37], 0.8, atol=0.01)  # ... on either side
    for side in (slice(8, 26), slice(38, 56)):
        assert out[8:-8, side].std() < 0.35 * noisy_step_edge[8:-8, side].std()
    corner = np.full((64, 64, 3), 0.2, np.float32)
    corner[32:, 32:] = 0.8
    out = kuwahara(_noisy(corner, 0.03, seed=2), method=method, radius=4).mean(axis=2)
    assert np.abs(out - corner[..., 0])[27:37, 27:37].max() < 0.03  # the corner is not rounded


def _lag_statistics(out: np.ndarray, r: int):
    """Fraction of pixels repeated exactly r pixels away, and autocorrelation at lags r-1, r."""
    same_x = np.abs(out[:, r:] - out[:, :-r]) < 1e-7
    same_y = np.abs(out[r:] - out[:-r]) < 1e-7
    dup = (same_x.mean() + same_y.mean()) / 2
    z = out[8:-8, 8:-8] - out[8:-8, 8:-8].mean()
    ac = [float((z[:, k:] * z[:, :-k]).mean() / (z * z).mean()) for k in (r - 1, r)]
    return dup, ac


@pytest.mark.parametrize("method", METHODS)
def test_only_classic_leaves_block_artifacts(method):
    # Classic copies one square's mean to the up to four pixels at its corners: on a noisy flat
    # image a third of the pixels reappear exactly r pixels away, and the autocorrelation has a
    # bump at lag r (square blocks).  The smooth combinations have neither.
    r = 4
    flat = _noisy(np.full((96, 96), 0.5, np.float32), 0.05, seed=3)
    dup, (ac_before, ac_at) = _lag_statistics(kuwahara(flat, method=method, radius=r), r)
    if method == "classic":
        assert dup > 0.2 and ac_at > 0.95 * ac_before
    else:
        assert dup < 0.01 and ac_at < 0.75 * ac_before


def test_anisotropic_window_follows_a_diagonal_edge():
    yy, xx = np.mgrid[:96, :96]
    stripes = (0.5 + 0.3 * np.sign(np.sin(2 * np.pi * (xx + yy) / 12 + 0.3))).astype(np.float32)
    noisy = _noisy(stripes, 0.08, seed=4)

    def along(img):  # differences along the stripes, direction (1, -1)
        return np.abs(img[1:, :-1] - img[:-1, 1:])[8:-8, 8:-8].mean()

    def contrast(img):
        return np.median(img[stripes > 0.5]) - np.median(img[stripes < 0.5])

    aniso = kuwahara(noisy, method="anisotropic", radius=4)
    iso = kuwahara(noisy, method="generalized", radius=4)
    assert along(aniso) < 0.15 * along(noisy)  # smoothed along the stripes ...
    assert along(aniso) < 0.7 * along(iso)  # ... more than the isotropic disc can
    assert contrast(aniso) > 0.95 * contrast(stripes)  # contrast across them is kept
    eig = tensor_eigen(structure_tensor(noisy, sigma_smooth=2.0))
    assert np.median(np.abs(eig.tangent[8:-8, 8:-8] @ np.array([1, -1]) / np.sqrt(2))) > 0.95


@pytest.mark.parametrize("method", SMOOTH[:2])
def test_higher_sharpness_gives_crisper_boundaries(method, step_edge):
    # Papari et al.: q controls the sharpness of colour boundaries.  (Not asserted for the
    # anisotropic filter: along an edge its ellipse is only r / 2 wide across it, so the
    # blurred ramp stays inside most sectors whatever q is.)
    import cv2

    blurred = cv2.GaussianBlur(step_edge, (0, 0), 2.0)
    steep = [np.abs(np.diff(kuwahara(blurred, method=method, radius=5, sharpness=q)[20:44].mean(0))).max()
             for q in (2, 4, 8, 16)]
    assert all(a < b for a, b in zip(steep, steep[1:]))


# --------------------------------------------------------------------------- invariants


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("gray", [False, True])
def test_constant_image_stays_constant(method, gray):
    img = np.full((33, 41) if gray else (33, 41, 3), 0.37, np.float32)
    np.testing.assert_allclose(kuwahara(img, method=method, radius=5), 0.37, atol=1e-6)


@pytest.mark.parametrize("method", METHODS)
def test_bigger_radius_is_smoother(method):
    img = _noisy(astronaut_crop(), 0.03, seed=5)

    def variation(out):
        return np.abs(np.diff(out, axis=0)).mean() + np.abs(np.diff(out, axis=1)).mean()

    tv = [variation(kuwahara(img, method=method, radius=r)) for r in (2, 3, 4, 6, 8)]
    assert variation(img) > tv[0] and all(a > b for a, b in zip(tv, tv[1:]))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("weights", ["polynomial", "convolution"])
def test_flip_and_transpose_equivariance(method, weights):
    if method in ("classic", "weighted") and weights == "convolution":
        pytest.skip("weights only apply to generalized and anisotropic")
    # A dithered photo: 8-bit data has exact ties between squares, which classic breaks by
    # the index order (not flip-symmetric).  The smooth methods are equivariant up to float32
    # rounding, which the steep weights 1 / (1 + s^8) amplify a little.
    img = _noisy(astronaut_crop()[:50, :70], 0.01, seed=6)
    tol = 1e-6 if method == "classic" else 2e-4

    def f(a):
        return kuwahara(np.ascontiguousarray(a), method=method, radius=4, weights=weights)

    out = f(img)
    np.testing.assert_allclose(f(img[:, ::-1]), out[:, ::-1], atol=tol)
    np.testing.assert_allclose(f(img[::-1]), out[::-1], atol=tol)
    np.testing.assert_allclose(f(img.transpose(1, 0, 2)), out.transpose(1, 0, 2), atol=tol)


@pytest.mark.parametrize("method", METHODS)
def test_gray_and_rgb_layouts(method, photo):
    out = kuwahara(photo, method=method, radius=3)
    assert out.shape == photo.shape and out.dtype == np.float32 and 0 <= out.min() <= out.max() <= 1
    gray = np.ascontiguousarray(photo[..., 1])
    out = kuwahara(gray, method=method, radius=3)
    assert out.shape == gray.shape and np.isfinite(out).all()


def test_classic_gray_is_each_channel_of_equal_rgb():
    gray = _noisy(astronaut_crop()[..., 0], 0.01, seed=7)  # dithered: no exact ties
    rgb = np.repeat(gray[..., None], 3, axis=2)
    np.testing.assert_allclose(classic_kuwahara(rgb, radius=3), classic_kuwahara(gray, radius=3)[..., None]
                               .repeat(3, axis=2), atol=1e-6)


def test_debug_views():
    views = {}
    img = astronaut_crop()[:32, :32].copy()
    with debug.collecting(lambda name, arr: views.setdefault(name.split("-", 1)[1], arr)):
        kuwahara(img, method="anisotropic", radius=3)
        kuwahara(img, method="classic", radius=3)
    assert {"tangent", "tangent-flow", "anisotropy", "subregion"} <= set(views)
    assert all(v.shape[:2] == (32, 32) for v in views.values())


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("bad, match", [
    ({"radius": 0}, "radius"), ({"radius": 25}, "radius"), ({"radius": 2.5}, "radius"),
    ({"sharpness": 0.5}, "sharpness"), ({"sharpness": 17}, "sharpness"),
    ({"alpha": 0.0}, "alpha"), ({"tensor_sigma": 10.5}, "tensor_sigma"),
    ({"method": "mean"}, "method"), ({"weights": "texture"}, "weights"), ({"sectors": 4}, "sectors"),
])
def test_bad_parameters_raise(bad, match):
    img = np.full((16, 16, 3), 0.5, np.float32)
    with pytest.raises(ParameterError, match=match):
        kuwahara(img, **bad)


def test_function_forms_validate_too():
    img = np.full((16, 16), 0.5, np.float32)
    with pytest.raises(ParameterError, match="radius"):
        classic_kuwahara(img, radius=-1)
    with pytest.raises(ParameterError, match="alpha"):
        anisotropic_kuwahara(img, alpha=20.0)
    with pytest.raises(ParameterError, match="weights"):
        generalized_kuwahara(img, weights="box")
