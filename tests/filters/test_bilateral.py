"""The bilateral family in Lab (full, xy-separable, orientation-aligned, flow-based): OpenCV and
brute-force references, invariants, edge preservation and the properties the papers claim."""

import cv2
import numpy as np
import pytest

import brushwork
from brushwork import debug
from brushwork.errors import InputError, ParameterError
from brushwork.filters.bilateral import (full_bilateral_lab, gaussian_spatial_kernel,
                                         range_weight_table, xy_separable_bilateral_lab)
from brushwork.filters.oriented_bilateral import flow_bilateral_lab, oriented_bilateral_lab
from brushwork.image import luma, rgb_to_lab


def _pass_1d(lab, axis, sigma_d, sigma_r):
    """Brute-force 1-D bilateral with exact exp weights and replicated borders."""
    r = int(np.ceil(2 * sigma_d))
    out = np.empty_like(lab, dtype=np.float64)
    n = lab.shape[axis]
    moved = np.moveaxis(lab.astype(np.float64), axis, 0)
    res = np.moveaxis(out, axis, 0)
    for i in range(n):
        centre = moved[i]
        num = np.zeros_like(centre)
        den = np.zeros(centre.shape[:-1])
        for k in range(-r, r + 1):
            nb = moved[min(max(i + k, 0), n - 1)]
            d2 = ((nb - centre) ** 2).sum(-1)
            wr = np.exp(-d2 / (2 * sigma_r ** 2)) * (d2 < (4 * sigma_r) ** 2)
            w = np.exp(-k * k / (2 * sigma_d ** 2)) * wr
            num += w[..., None] * nb
            den += w
        res[i] = num / den[..., None]
    return out


def test_matches_brute_force_reference(astronaut):
    lab = rgb_to_lab(astronaut[:20, :24])
    ours = xy_separable_bilateral_lab(lab, sigma_d=2.0, sigma_r=6.0, iterations=2)
    ref = lab.astype(np.float64)
    for _ in range(2):
        ref = _pass_1d(_pass_1d(ref, 1, 2.0, 6.0), 0, 2.0, 6.0)
    np.testing.assert_allclose(ours, ref, atol=0.05)  # Lab units; the LUT quantizes weights


def test_separable_lab_constant_image_stays_constant():
    lab = np.empty((16, 16, 3), np.float32)
    lab[...] = (40.0, 10.0, -5.0)
    out = xy_separable_bilateral_lab(lab, sigma_d=3, sigma_r=4.25, iterations=3)
    np.testing.assert_allclose(out, lab, atol=1e-4)


def test_step_edge_kept_and_noise_reduced(noisy_step_edge):
    lab = rgb_to_lab(noisy_step_edge)
    out = xy_separable_bilateral_lab(lab, sigma_d=3, sigma_r=4.25, iterations=4)
    L_in, L_out = lab[..., 0], out[..., 0]
    # flat sides: noise reduced
    assert L_out[:, 4:26].std() < 0.5 * L_in[:, 4:26].std()
    # across the edge: still a step between adjacent columns
    jump_in = np.median(L_in[:, 32] - L_in[:, 31])
    jump_out = np.median(L_out[:, 32] - L_out[:, 31])
    assert jump_out > 0.9 * jump_in


def test_separable_lab_more_iterations_smooth_more(coffee):
    lab = rgb_to_lab(coffee)
    tv = [np.abs(np.diff(xy_separable_bilateral_lab(lab, sigma_d=3, sigma_r=8, iterations=n)[..., 0],
                         axis=1)).mean() for n in (0, 1, 3)]
    assert tv[0] > tv[1] > tv[2]


def test_flip_equivariance(chelsea):
    lab = rgb_to_lab(chelsea)
    a = xy_separable_bilateral_lab(lab[:, ::-1], sigma_d=2, sigma_r=5, iterations=1)
    b = xy_separable_bilateral_lab(lab, sigma_d=2, sigma_r=5, iterations=1)[:, ::-1]
    np.testing.assert_allclose(a, b, atol=5e-3)  # float summation order differs


def test_input_untouched_and_errors(astronaut):
    lab = rgb_to_lab(astronaut)
    before = lab.copy()
    xy_separable_bilateral_lab(lab, sigma_d=3, sigma_r=4.25, iterations=1)
    np.testing.assert_array_equal(lab, before)
    with pytest.raises(InputError, match=r"Lab image must be float \(H, W, 3\), got float32 \(96, 96\)"):
        xy_separable_bilateral_lab(lab[..., 0], sigma_d=3, sigma_r=4.25)
    with pytest.raises(ParameterError, match="sigma_d must be > 0, got 0"):
        gaussian_spatial_kernel(0)
    with pytest.raises(ParameterError, match="sigma_r must be > 0, got -1"):
        range_weight_table(-1)


def test_range_table_matches_gaussian():
    lut, scale = range_weight_table(4.0)
    d2 = np.array([0.0, 1.0, 16.0, 64.0, 200.0])
    idx = np.minimum((d2 * scale).astype(int), lut.size - 1)
    np.testing.assert_allclose(lut[idx], np.exp(-d2 / 32.0), rtol=5e-3, atol=1e-4)


# ----------------------------------------------------------------------------- the family

METHODS = ["full", "separable", "oriented", "flow"]


def _range_weight(d2, sigma_r):
    return np.exp(-d2 / (2 * sigma_r ** 2)) * (d2 < (4 * sigma_r) ** 2)


def _bilinear(padded, px, py):
    x0, y0 = int(np.floor(px)), int(np.floor(py))
    fx, fy = px - x0, py - y0
    return ((1 - fy) * ((1 - fx) * padded[:, y0, x0] + fx * padded[:, y0, x0 + 1])
            + fy * ((1 - fx) * padded[:, y0 + 1, x0] + fx * padded[:, y0 + 1, x0 + 1]))


def _full_ref(lab, sigma_d, sigma_r):
    """Brute-force Tomasi-Manduchi on the disk of radius ceil(2 sigma_d), Euclidean Lab distance."""
    r = int(np.ceil(2 * sigma_d))
    _, h, w = lab.shape
    p = np.pad(lab.astype(np.float64), ((0, 0), (r, r), (r, r)), mode="edge")
    out = np.empty((3, h, w))
    for y in range(h):
        for x in range(w):
            c = p[:, y + r, x + r]
            num, den = np.zeros(3), 0.0
            for dy in range(-r, r + 1):
                for dx in range(-r, r + 1):
                    if dx * dx + dy * dy > r * r:
                        continue
                    v = p[:, y + r + dy, x + r + dx]
                    wgt = np.exp(-(dx * dx + dy * dy) / (2 * sigma_d ** 2)) * _range_weight(((v - c) ** 2).sum(), sigma_r)
                    num += wgt * v
                    den += wgt
            out[:, y, x] = num / den
    return out


def _oriented_pass_ref(lab, direction, sigma_d, sigma_r):
    """One 1-D pass along `direction`: samples x +- k d / max|d| (k = 1..ceil(2 sigma_d)),
    general bilinear interpolation on the edge-padded image, weight by distance k |u|."""
    r = int(np.ceil(2 * sigma_d))
    pad = r + 2
    _, h, w = lab.shape
    p = np.pad(lab.astype(np.float64), ((0, 0), (pad, pad), (pad, pad)), mode="edge")
    out = np.empty((3, h, w))
    for y in range(h):
        for x in range(w):
            d = direction[y, x].astype(np.float64)
            d = d / np.hypot(*d)
            u = d / np.abs(d).max()
            c = p[:, y + pad, x + pad]
            num, den = c.copy(), 1.0
            for k in range(1, r + 1):
                for s in (1, -1):
                    v = _bilinear(p, x + pad + s * k * u[0], y + pad + s * k * u[1])
                    wgt = (np.exp(-(k * k * (u @ u)) / (2 * sigma_d ** 2))
                           * _range_weight(((v - c) ** 2).sum(), sigma_r))
                    num += wgt * v
                    den += wgt
            out[:, y, x] = num / den
    return out


def _flow_pass_ref(lab, tangent, sigma_d, sigma_r):
    """One pass along stream lines: unit Euler steps, tangent and colour of the nearest pixel,
    sign kept consistent, weight by arc length k (positions in float32 like the kernel)."""
    r = int(np.ceil(2 * sigma_d))
    _, h, w = lab.shape
    src = lab.astype(np.float64)
    out = np.empty((3, h, w))

    def near(px, py):
        return (min(max(int(np.floor(py + np.float32(0.5))), 0), h - 1),
                min(max(int(np.floor(px + np.float32(0.5))), 0), w - 1))

    for y in range(h):
        for x in range(w):
            c = src[:, y, x]
            num, den = c.copy(), 1.0
            for s in (1, -1):
                px, py = np.float32(x), np.float32(y)
                v = s * tangent[y, x]
                for k in range(1, r + 1):
                    t = tangent[near(px, py)]
                    if t @ v < 0:
                        t = -t
                    px, py = px + t[0], py + t[1]
                    v = t
                    val = src[(slice(None),) + near(px, py)]
                    wgt = np.exp(-k * k / (2 * sigma_d ** 2)) * _range_weight(((val - c) ** 2).sum(), sigma_r)
                    num += wgt * val
                    den += wgt
            out[:, y, x] = num / den
    return out


def _swirl(h, w):
    """A smoothly turning unit field (curved stream lines)."""
    y, x = np.mgrid[:h, :w].astype(np.float32)
    angle = 0.3 + 0.15 * x + 0.1 * y
    return np.ascontiguousarray(np.stack([np.cos(angle), np.sin(angle)], axis=-1), dtype=np.float32)


def test_full_matches_opencv_where_both_compute_the_same(astronaut):
    # On one channel OpenCV's range distance |f(x) - f(x0)| is the Euclidean one of the
    # formula, so a gray Lab image (a = b = 0) must give OpenCV's result on L:
    #   cv2.bilateralFilter(L, 2 * ceil(2 sigma_d) + 1, sigma_r, sigma_d, borderType=cv2.BORDER_REPLICATE)
    # (on three channels OpenCV sums absolute channel differences, an L1 distance).
    lab = rgb_to_lab(np.repeat(luma(astronaut)[..., None], 3, axis=2), planar=True)
    lab[1:] = 0.0
    for sigma_d, sigma_r in ((2.0, 6.0), (3.0, 10.0)):
        r = int(np.ceil(2 * sigma_d))
        ours = full_bilateral_lab(lab, sigma_d=sigma_d, sigma_r=sigma_r)
        ref = cv2.bilateralFilter(np.ascontiguousarray(lab[0]), 2 * r + 1, sigma_r, sigma_d,
                                  borderType=cv2.BORDER_REPLICATE)
        np.testing.assert_allclose(ours[0], ref, atol=0.03)  # L units; OpenCV's LUT vs our exp
        np.testing.assert_array_equal(ours[1:], 0.0)
        assert np.abs(ref - lab[0]).mean() > 0.5  # the filter did something


def test_full_matches_brute_force_in_colour(coffee):
    lab = rgb_to_lab(coffee[:12, :14], planar=True)
    ours = full_bilateral_lab(lab, sigma_d=1.5, sigma_r=8.0)
    np.testing.assert_allclose(ours, _full_ref(lab, 1.5, 8.0), atol=0.01)


def test_oriented_matches_brute_force(astronaut):
    lab = rgb_to_lab(astronaut[20:32, 30:44], planar=True)
    t = _swirl(12, 14)
    g = np.stack([-t[..., 1], t[..., 0]], axis=-1)
    ours = oriented_bilateral_lab(lab, t, sigma_d=1.5, sigma_r=8.0, iterations=1)
    ref = _oriented_pass_ref(_oriented_pass_ref(lab, g, 1.5, 8.0), t, 1.5, 8.0)
    np.testing.assert_allclose(ours, ref, atol=0.01)


def test_flow_matches_brute_force(astronaut):
    lab = rgb_to_lab(astronaut[20:32, 30:44], planar=True)
    t = _swirl(12, 14)
    g = np.stack([-t[..., 1], t[..., 0]], axis=-1)
    ours = flow_bilateral_lab(lab, t, sigma_d=1.5, sigma_r=8.0, sigma_g=1.0, iterations=1)
    ref = _oriented_pass_ref(_flow_pass_ref(lab, t, 1.5, 8.0), g, 1.0, 8.0)
    np.testing.assert_allclose(ours, ref, atol=0.01)


def test_axis_aligned_oriented_filter_is_the_separable_one(chelsea):
    lab = rgb_to_lab(chelsea, planar=True)
    vertical = np.zeros(lab.shape[1:] + (2,), np.float32)
    vertical[..., 1] = 1.0  # tangent along y: gradient pass along x first, as the separable filter
    ours = oriented_bilateral_lab(lab, vertical, sigma_d=2.0, sigma_r=5.0, iterations=2)
    sep = xy_separable_bilateral_lab(lab, sigma_d=2.0, sigma_r=5.0, iterations=2, planar=True)
    np.testing.assert_allclose(ours, sep, atol=0.02)  # polynomial exp vs lookup table


def _noisy(clean, seed=7, sigma=0.03):
    rng = np.random.default_rng(seed)
    return np.clip(clean + rng.normal(0.0, sigma, clean.shape), 0, 1).astype(np.float32)


@pytest.mark.parametrize("method", METHODS)
def test_step_edge_kept_sharp_and_noise_reduced(method, noisy_step_edge):
    out = luma(brushwork.stylize(noisy_step_edge, "bilateral", method=method, iterations=3))
    before = luma(noisy_step_edge)
    assert out[:, 4:26].std() < 0.5 * before[:, 4:26].std()
    assert out[:, 38:60].std() < 0.5 * before[:, 38:60].std()
    jump = np.median(out[:, 32] - out[:, 31])
    assert jump > 0.9 * 0.6  # the clean step is 0.6 between adjacent columns


@pytest.mark.parametrize("method", METHODS)
def test_corner_kept_sharp(method):
    clean = np.full((64, 64), 0.2, np.float32)
    clean[32:, 32:] = 0.8
    noisy = np.repeat(_noisy(clean)[..., None], 3, axis=2)
    out = luma(brushwork.stylize(noisy, "bilateral", method=method, iterations=3))
    window = (slice(28, 36), slice(28, 36))  # 8x8 around the corner
    assert np.abs(out[window] - clean[window]).max() < 0.06
    assert np.abs(out - clean).mean() < 0.5 * np.abs(luma(noisy) - clean).mean()


@pytest.mark.parametrize("method", METHODS)
def test_constant_image_stays_constant(method):
    img = np.empty((24, 20, 3), np.float32)
    img[...] = (0.7, 0.4, 0.2)
    out = brushwork.stylize(img, "bilateral", method=method, iterations=2)
    np.testing.assert_allclose(out, img, atol=2e-3)  # Lab round trip
    lab = np.empty((3, 24, 20), np.float32)
    lab[:] = np.array([40.0, 10.0, -5.0], np.float32)[:, None, None]
    t = _swirl(24, 20)
    for f in (full_bilateral_lab, lambda a, **kw: oriented_bilateral_lab(a, t, **kw),
              lambda a, **kw: flow_bilateral_lab(a, t, **kw)):
        np.testing.assert_allclose(f(lab, sigma_d=3.0, sigma_r=4.0, iterations=2), lab, atol=1e-4)


@pytest.mark.parametrize("method", METHODS)
def test_more_iterations_smooth_more(method, coffee):
    tv = []
    for n in (1, 2, 4):
        out = luma(brushwork.stylize(coffee, "bilateral", method=method, iterations=n, range_sigma=8.0))
        tv.append(np.abs(np.diff(out, axis=0)).mean() + np.abs(np.diff(out, axis=1)).mean())
    tv0 = np.abs(np.diff(luma(coffee), axis=0)).mean() + np.abs(np.diff(luma(coffee), axis=1)).mean()
    assert tv0 > tv[0] > tv[1] > tv[2]


def _thin_line(shape, n=80, amp=0.2, seed=1):
    """A 2-px anti-aliased line (straight at 30 degrees, or a circle) on noisy gray, the signed
    distance to it and the position along it."""
    y, x = np.mgrid[:n, :n].astype(np.float64)
    if shape == "line":
        a = np.deg2rad(30)
        d = (x - n / 2) * np.cos(a) + (y - n / 2) * np.sin(a)
        s = -(x - n / 2) * np.sin(a) + (y - n / 2) * np.cos(a)
        bins = np.arange(-24, 24, 2.0)
    else:
        d = np.hypot(x - n / 2, y - n / 2) - 24
        s = np.arctan2(y - n / 2, x - n / 2) * 24
        bins = np.arange(-72, 72, 4.0)
    clean = (0.4 + amp * np.clip(1.5 - np.abs(d), 0, 1)).astype(np.float32)
    return clean, _noisy(clean, seed), d, s, bins


def _line_contrast(img, d, s, bins):
    """Line minus nearby background, per stretch of the line (shows breaks)."""
    on, off = np.abs(d) < 0.75, (np.abs(d) > 5) & (np.abs(d) < 9)
    step = bins[1] - bins[0]
    return np.array([img[on & (s >= b) & (s < b + step)].mean() - img[off & (s >= b) & (s < b + step)].mean()
                     for b in bins])


@pytest.mark.parametrize("shape", ["line", "ring"])
def test_flow_filter_keeps_thin_lines_better(shape):
    # Kang et al.: "excellent preservation of highly anisotropic image features".  A line of
    # ~16 L units against sigma_r = 6 on noise: the full and separable filters average much
    # of it into the background, the flow-based one smooths along it and only a little across.
    clean, noisy, d, s, bins = _thin_line(shape)
    c0 = _line_contrast(clean, d, s, bins).mean()
    rgb = np.repeat(noisy[..., None], 3, axis=2)
    kw = dict(spatial_sigma=3.0, range_sigma=6.0, iterations=3)
    got = {m: _line_contrast(luma(brushwork.stylize(rgb, "bilateral", method=m, **kw)), d, s, bins) / c0
           for m in METHODS}
    assert got["flow"].mean() > 1.15 * got["full"].mean()
    assert got["flow"].min() > 1.5 * got["full"].min()  # the full filter thins it in places
    assert got["flow"].mean() > 1.5 * got["separable"].mean()
    assert got["flow"].min() > 0.5  # no breaks
    # the orientation-aligned filter keeps the line more continuous than the separable one,
    # which breaks it into fragments; its linear interpolation across a 2-px line costs
    # contrast, so against the full filter it loses (not asserted: measured 0.39 vs 0.64)
    assert got["oriented"].min() > 1.2 * got["separable"].min()


def _edge_jaggedness(L, deg, n):
    """RMS deviation of a diagonal edge's per-row position from a straight line (pixels)."""
    rows = np.arange(15, n - 15)
    pos = []
    for r in rows:
        c = int(round(n / 2 + (r - n / 2) * np.tan(np.deg2rad(deg))))
        lo, hi = L[r, c - 12:c - 8].mean(), L[r, c + 9:c + 13].mean()
        pos.append(c + 8.5 - np.clip((L[r, c - 8:c + 9] - lo) / (hi - lo), 0, 1).sum())
    pos = np.array(pos)
    return np.sqrt(np.mean((pos - np.polyval(np.polyfit(rows, pos, 1), rows)) ** 2))


@pytest.mark.parametrize("deg", [30, 45])
def test_separable_staircases_diagonal_edges_oriented_does_not(deg):
    n = 80
    y, x = np.mgrid[:n, :n].astype(np.float64)
    d = (x - n / 2) - (y - n / 2) * np.tan(np.deg2rad(deg))
    clean = (0.3 + 0.4 * np.clip(d + 0.5, 0, 1)).astype(np.float32)
    rgb = np.repeat(_noisy(clean, seed=1)[..., None], 3, axis=2)
    jag = {}
    for m in ("separable", "oriented"):
        out = brushwork.stylize(rgb, "bilateral", method=m, iterations=4, range_sigma=8.0)
        jag[m] = _edge_jaggedness(rgb_to_lab(out)[..., 0], deg, n)
    assert jag["oriented"] < 0.6 * jag["separable"]


def test_bad_parameters_and_inputs(astronaut):
    lab = rgb_to_lab(astronaut[:16, :16], planar=True)
    t = _swirl(16, 16)
    with pytest.raises(ParameterError, match="method"):
        brushwork.stylize(astronaut, "bilateral", method="median")
    for bad, allowed in ((dict(spatial_sigma=0.0), r"\[0.5, 10\]"),
                         (dict(range_sigma=-1.0), r"\[0.5, 50\]"),
                         (dict(iterations=0), r"\[1, 12\]"), (dict(iterations=13), r"\[1, 12\]"),
                         (dict(gradient_sigma=20.0), r"\[0.5, 10\]"),
                         (dict(tensor_sigma=-1.0), r"\[0, 10\]")):
        (name, value), = bad.items()
        with pytest.raises(ParameterError,
                           match=rf"bilateral: invalid value {value} for '{name}' .*allowed: {allowed}"):
            brushwork.stylize(astronaut, "bilateral", **bad)
    for f in (full_bilateral_lab, lambda a, **kw: oriented_bilateral_lab(a, t, **kw),
              lambda a, **kw: flow_bilateral_lab(a, t, **kw)):
        with pytest.raises(ParameterError, match="sigma_d"):
            f(lab, sigma_d=0.0, sigma_r=4.0)
        with pytest.raises(ParameterError, match="sigma_r"):
            f(lab, sigma_d=2.0, sigma_r=float("nan"))
        with pytest.raises(ParameterError, match="iterations"):
            f(lab, sigma_d=2.0, sigma_r=4.0, iterations=-1)
        with pytest.raises(InputError, match=r"Lab image must be a float \(3, H, W\) array, "
                                             r"got float32 \(16, 16, 3\)"):
            f(np.moveaxis(lab, 0, 2), sigma_d=2.0, sigma_r=4.0)  # interleaved, not planar
    with pytest.raises(ParameterError, match="sigma_g"):
        flow_bilateral_lab(lab, t, sigma_d=2.0, sigma_r=4.0, sigma_g=0.0)
    with pytest.raises(InputError, match="tangent"):
        oriented_bilateral_lab(lab, t[:8], sigma_d=2.0, sigma_r=4.0)
    nan = t.copy()
    nan[3, 3] = np.nan
    with pytest.raises(InputError, match="NaN"):
        flow_bilateral_lab(lab, nan, sigma_d=2.0, sigma_r=4.0)


def test_lab_functions_leave_inputs_alone_and_accept_any_field_scale(chelsea):
    lab = rgb_to_lab(chelsea[:32, :32], planar=True)
    t = _swirl(32, 32)
    before, t_before = lab.copy(), t.copy()
    a = oriented_bilateral_lab(lab, t, sigma_d=2.0, sigma_r=5.0, iterations=2)
    b = flow_bilateral_lab(lab, 3.0 * t, sigma_d=2.0, sigma_r=5.0, iterations=2)  # length ignored
    np.testing.assert_array_equal(lab, before)
    np.testing.assert_array_equal(t, t_before)
    np.testing.assert_allclose(b, flow_bilateral_lab(lab, t, sigma_d=2.0, sigma_r=5.0, iterations=2), atol=1e-3)
    assert a.shape == b.shape == lab.shape and a.dtype == np.float32
    zero = np.zeros_like(t)  # no direction anywhere: (1, 0) is used, no NaN
    assert np.isfinite(oriented_bilateral_lab(lab, zero, sigma_d=2.0, sigma_r=5.0)).all()
    np.testing.assert_array_equal(oriented_bilateral_lab(lab, t, sigma_d=2.0, sigma_r=5.0, iterations=0), lab)


def test_on_iteration_sees_every_round(coffee):
    lab = rgb_to_lab(coffee[:24, :24], planar=True)
    t = _swirl(24, 24)
    for f in (full_bilateral_lab, lambda a, **kw: oriented_bilateral_lab(a, t, **kw),
              lambda a, **kw: flow_bilateral_lab(a, t, **kw)):
        seen = []
        out = f(lab, sigma_d=2.0, sigma_r=5.0, iterations=3,
                on_iteration=lambda i, cur: seen.append((i, np.array(cur))))
        assert [i for i, _ in seen] == [1, 2, 3]
        np.testing.assert_allclose(seen[-1][1], out)
        assert seen[0][1].shape == lab.shape


@pytest.mark.parametrize("method, views", [
    ("oriented", ["tensor-orientation", "anisotropy", "iteration-1", "iteration-2"]),
    ("flow", ["edge-tangent-flow", "gradient-magnitude", "iteration-1", "iteration-2"]),
    ("full", ["iteration-1", "iteration-2"]),
])
def test_debug_views(method, views, astronaut):
    got = {}
    with debug.collecting(lambda name, pic: got.setdefault(name, pic)):
        brushwork.stylize(astronaut, "bilateral", method=method, iterations=2)
    assert [n.split("-", 1)[1] for n in sorted(got)] == views
    for pic in got.values():
        assert pic.shape[:2] == astronaut.shape[:2] and pic.min() >= 0 and pic.max() <= 1


def test_full_flip_equivariance(chelsea):
    lab = rgb_to_lab(chelsea, planar=True)
    a = full_bilateral_lab(np.ascontiguousarray(lab[:, :, ::-1]), sigma_d=2.0, sigma_r=5.0)
    b = full_bilateral_lab(lab, sigma_d=2.0, sigma_r=5.0)[:, :, ::-1]
    np.testing.assert_allclose(a, b, atol=5e-3)


def test_gray_in_gray_out(astronaut):
    gray = np.ascontiguousarray(luma(astronaut))
    for m in METHODS:
        out = brushwork.stylize(gray, "bilateral", method=m)
        assert out.shape == gray.shape and out.dtype == np.float32
        assert np.abs(out - gray).mean() < 0.05
