"""The DoG family: isotropic DoG, XDoG (Winnemöller et al. 2012), FDoG (Kang et al. 2007) and
the separable FDoG on the structure tensor (Kyprianidis & Döllner 2008)."""

import math

import numpy as np
import pytest
from skimage.measure import label

import brushwork
from brushwork import InputError, ParameterError, debug
from brushwork.fields import edge_tangent_flow, structure_tensor, tensor_eigen
from brushwork.fields.blur import gaussian_blur
from brushwork.filters.isotropic_dog import (dog_response, dog_smooth_threshold, hatch_threshold,
                                             isotropic_xdog as xdog, soft_threshold, xdog_sharpen)
from brushwork.filters.flow_dog import (KANG_SCALE, coherent_lines, dog_profile, flow_dog, flow_smooth,
                                        flow_xdog, gradient_dog, kang_threshold)
from helpers import rings


def _etf(img):
    return edge_tangent_flow(img, radius=5, iterations=3).tangent


def _tensor(img):
    return tensor_eigen(structure_tensor(img, sigma_smooth=2.0)).tangent


def _variants(gray):
    """Every variant as gray (H, W) in [0, 1] -> edges in [0, 1] (1 paper)."""
    L = gray * np.float32(100.0)
    return {
        "isotropic": soft_threshold(dog_response(L, sigma_e=1.0, tau=0.99), epsilon=0.0, phi=2.0),
        "fdog": flow_dog(L, _etf(gray), sigma_e=1.0, sigma_m=3.0, tau=0.99, phi_e=2.0),
        "separable": flow_dog(L, _tensor(gray), sigma_e=1.0, sigma_m=3.0, tau=0.99, phi_e=2.0),
        "xdog": xdog(L, sigma=1.0, p=40.0, epsilon=0.0, phi=0.1),
        "flow-xdog": flow_xdog(L, _tensor(gray), sigma=1.0, sigma_m=3.0, p=40.0, epsilon=0.0, phi=0.1),
        "coherent-lines": coherent_lines(gray, _etf(gray)),
    }


def _noisy_circle(seed=7):
    """96x96 disk of radius 30 (0.575 on 0.425) under Gaussian noise of sigma 0.04."""
    n = 96
    y, x = np.mgrid[:n, :n]
    r = np.hypot(x - 47.5, y - 47.5)
    img = np.where(r < 30, 0.575, 0.425) + np.random.default_rng(seed).normal(0, 0.04, (n, n))
    return np.clip(img, 0, 1).astype(np.float32), r


def _components(ink, near):
    lab = label(ink & near, connectivity=2)
    sizes = np.bincount(lab.ravel())[1:]
    return int(lab.max()), int(sizes.max()) if sizes.size else 0


# ------------------------------------------------------------------ the edges every variant draws


def test_every_variant_marks_a_step_edge_on_its_dark_side_and_nothing_on_flat():
    step = np.full((48, 48), 0.3, np.float32)
    step[:, 24:] = 0.7
    for name, out in _variants(step).items():
        assert out.dtype == np.float32 and out.min() >= 0 and out.max() <= 1, name
        ink_cols = np.where(out[8:-8].mean(axis=0) < 0.5)[0]
        assert ink_cols.size > 0, name
        assert ink_cols.min() >= 20 and ink_cols.max() <= 23, (name, ink_cols)  # hugs the dark side
        assert (out[:, 30:] > 0.99).all(), name                                  # bright side clean
    for name, out in _variants(np.full((40, 40), 0.55, np.float32)).items():
        np.testing.assert_array_equal(out, 1.0, err_msg=name)


def test_flow_dog_draws_more_connected_lines_than_isotropic_dog_on_a_noisy_contour():
    kw = dict(sigma_e=1.0, tau=0.99, phi_e=2.0)
    totals = {name: np.zeros(3) for name in ("isotropic", "fdog", "separable", "coherent-lines")}
    for seed in range(4):
        img, r = _noisy_circle(seed)
        L = img * np.float32(100.0)
        near = (r > 26) & (r < 34)  # the contour is r = 30
        inks = {
            "isotropic": soft_threshold(dog_response(L, sigma_e=1.0, tau=0.99), epsilon=0.0, phi=2.0) < 0.5,
            "fdog": flow_dog(L, _etf(img), sigma_m=3.0, **kw) < 0.5,
            "separable": flow_dog(L, _tensor(img), sigma_m=3.0, **kw) < 0.5,
            "coherent-lines": coherent_lines(img, _etf(img)) < 0.5,
        }
        for name, ink in inks.items():
            n, big = _components(ink, near)
            totals[name] += (n, big, (ink & ~near).sum())
        assert _components(inks["separable"], near)[0] <= 2  # the circle in one or two pieces
    n_iso, big_iso, noise_iso = totals.pop("isotropic")
    assert n_iso >= 4 * 8  # the isotropic DoG breaks the circle up and marks the noise
    for name, (n, big, noise) in totals.items():
        assert n <= 0.5 * n_iso, (name, n, n_iso)            # fewer pieces along the contour
        assert big >= 1.3 * big_iso, (name, big, big_iso)    # a longer longest piece
        assert noise <= 0.15 * noise_iso, (name, noise, noise_iso)  # far less ink off the contour


def test_iterated_fdog_closes_gaps():
    img, r = _noisy_circle(seed=2)
    near = (r > 26) & (r < 34)
    etf = _etf(img)
    once = coherent_lines(img, etf, iterations=1) < 0.5
    thrice = coherent_lines(img, etf, iterations=3) < 0.5
    assert _components(thrice, near)[0] <= _components(once, near)[0]
    assert _components(thrice, near)[1] >= _components(once, near)[1]
    assert (thrice | ~once).mean() > 0.99  # earlier lines are kept


# ------------------------------------------------------------------ XDoG


def test_xdog_with_epsilon_zero_is_winnemollers_dog():
    L = rings(64)[0] * np.float32(100.0)
    for p_, phi in [(20.0, 0.1), (99.0, 0.02)]:
        got = xdog(L, sigma=1.2, p=p_, epsilon=0.0, phi=phi)
        want = dog_smooth_threshold(L, sigma_e=1.2, tau=p_ / (1 + p_), phi_e=(1 + p_) * phi)
        np.testing.assert_allclose(got, want, atol=2e-4)
        t = _tensor(rings(64)[0])
        got = flow_xdog(L, t, sigma=1.2, sigma_m=2.0, p=p_, epsilon=0.0, phi=phi)
        want = flow_dog(L, t, sigma_e=1.2, sigma_m=2.0, tau=p_ / (1 + p_), phi_e=(1 + p_) * phi)
        np.testing.assert_allclose(got, want, atol=2e-4)


def test_xdog_with_p_zero_thresholds_the_blurred_image():
    L = np.tile(np.linspace(0, 100, 80, dtype=np.float32), (20, 1))
    np.testing.assert_allclose(xdog_sharpen(L, sigma=1.5, p=0.0), gaussian_blur(L, 1.5), atol=1e-5)
    hard = xdog(L, sigma=1.5, p=0.0, epsilon=40.0, phi=50.0)
    blurred = gaussian_blur(L, 1.5)
    assert ((hard < 0.5) == (blurred < 40.0))[:, 5:-5].all()


def test_xdog_sharpening_keeps_flat_regions_and_overshoots_edges():
    L = np.full((40, 40), 30.0, np.float32)
    L[:, 20:] = 70.0
    s = xdog_sharpen(L, sigma=1.0, p=20.0)
    np.testing.assert_allclose(s[:, :10], 30.0, atol=1e-3)
    np.testing.assert_allclose(s[:, 30:], 70.0, atol=1e-3)
    assert s[:, 18].max() < 30.0 - 20 and s[:, 21].min() > 70.0 + 20  # p times the DoG


def test_phi_controls_softness_and_epsilon_shifts_the_threshold():
    ramp = np.tile(np.linspace(0, 100, 201, dtype=np.float32), (4, 1))
    soft = soft_threshold(ramp, epsilon=50.0, phi=0.05)
    hard = soft_threshold(ramp, epsilon=50.0, phi=5.0)
    mid = lambda t: int(((t > 0.05) & (t < 0.95)).sum())
    assert mid(hard) < mid(soft) / 10
    assert np.all(np.diff(soft[0]) >= 0)  # monotonic in the tone
    np.testing.assert_array_equal(hard[ramp >= 50], 1.0)
    assert hard[ramp < 49].max() < 0.01
    ink = [(soft_threshold(ramp, epsilon=e, phi=5.0) < 0.5).mean() for e in (20.0, 50.0, 80.0)]
    assert ink[0] < ink[1] < ink[2]
    np.testing.assert_allclose(ink, [0.2, 0.5, 0.8], atol=0.01)  # ink exactly below epsilon


def test_hatching_inks_more_as_the_tone_darkens():
    ramp = np.tile(np.linspace(100, 0, 200, dtype=np.float32), (60, 1))
    out = hatch_threshold(ramp, epsilon=70.0, phi=2.0, layers=2, spacing=6.0, depth=30.0)
    ink = (out < 0.5).mean(axis=0)
    assert ink[: int(200 * 0.3) - 2].max() == 0.0       # tones above epsilon: paper
    blocks = ink.reshape(10, 20).mean(axis=1)
    assert np.all(np.diff(blocks) >= -0.02) and blocks[-1] > 0.95  # darker: more ink, then solid
    one = (hatch_threshold(ramp, epsilon=70.0, phi=2.0, layers=1) < 0.5).mean()
    assert one < (out < 0.5).mean()
    lines = out[:, 75:95] < 0.5  # the mid-tone band is lines, not solid
    assert 0.1 < lines.mean() < 0.9


# ------------------------------------------------------------------ the kernels against NumPy


def _bilinear(src, px, py):
    h, w = src.shape
    px = min(max(px, 0.0), w - 1.0)
    py = min(max(py, 0.0), h - 1.0)
    x0, y0 = int(px), int(py)
    x1, y1 = min(x0 + 1, w - 1), min(y0 + 1, h - 1)
    fx, fy = px - x0, py - y0
    top = src[y0, x0] * (1 - fx) + src[y0, x1] * fx
    bot = src[y1, x0] * (1 - fx) + src[y1, x1] * fx
    return top * (1 - fy) + bot * fy


def _ref_across(src, t, profile, x, y):
    r = (profile.size - 1) // 2
    nx, ny = -t[y, x, 1], t[y, x, 0]
    return sum(profile[i + r] * _bilinear(src, x + i * nx, y + i * ny) for i in range(-r, r + 1))


def _ref_along(src, t, weights, x, y):
    h, w = src.shape
    acc, wsum = weights[0] * src[y, x], weights[0]
    for sgn in (1.0, -1.0):
        px, py = float(x), float(y)
        vx, vy = sgn * t[y, x, 0], sgn * t[y, x, 1]
        for i in range(1, weights.size):
            ax, ay = t[int(py + 0.5), int(px + 0.5)]
            if ax * vx + ay * vy < 0:
                ax, ay = -ax, -ay
            mx = min(max(px + 0.5 * ax, 0.0), w - 1.0)
            my = min(max(py + 0.5 * ay, 0.0), h - 1.0)
            bx, by = t[int(my + 0.5), int(mx + 0.5)]
            if bx * ax + by * ay < 0:
                bx, by = -bx, -by
            px, py = px + bx, py + by
            if not (0 <= px <= w - 1 and 0 <= py <= h - 1):
                break
            vx, vy = bx, by
            acc += weights[i] * _bilinear(src, px, py)
            wsum += weights[i]
    return acc / wsum


def test_fdog_kernels_match_a_brute_force_reference():
    rng = np.random.default_rng(0)
    h, w = 14, 17
    src = (rng.random((h, w)) * 100).astype(np.float32)
    yy, xx = np.mgrid[:h, :w]
    ang = 0.7 + 0.35 * np.sin(xx / 4.0) + 0.2 * np.cos(yy / 3.0)  # generic, smooth
    t = np.dstack([np.cos(ang), np.sin(ang)]).astype(np.float32)
    profile = dog_profile(1.0, 1.6, 1.0, 0.99)
    across = gradient_dog(src, t, sigma_e=1.0, tau=0.99)
    ref = np.array([[_ref_across(src, t, profile, x, y) for x in range(w)] for y in range(h)])
    np.testing.assert_allclose(across, ref, rtol=1e-4, atol=1e-3)
    weights = np.exp(-0.5 * (np.arange(5) / 2.0) ** 2)  # sigma_m = 2: 2 sigma_m = 4 steps
    along = flow_smooth(across, t, sigma_m=2.0)
    for x, y in [(8, 7), (0, 0), (16, 13), (3, 10)]:
        assert along[y, x] == pytest.approx(_ref_along(across, t, weights, x, y), rel=1e-4, abs=1e-3)
    # one FDoG pixel end to end: Kang's H and his threshold
    H = _ref_along(across, t, weights, 8, 7)
    edges, resp = flow_dog(src, t, sigma_e=1.0, sigma_m=2.0, tau=0.99, phi_e=2.0, return_response=True)
    assert resp[7, 8] == pytest.approx(H, rel=1e-4, abs=1e-3)
    assert edges[7, 8] == pytest.approx(1.0 if H > 0 else 1 + math.tanh(2.0 * H), abs=1e-4)
    lines = kang_threshold(resp, tau=0.5)
    assert lines[7, 8] == (0.0 if (H < 0 and 1 + math.tanh(H) < 0.5) else 1.0)


def test_flow_smoothing_runs_along_the_tangent():
    stripes = np.tile((np.arange(40) % 6 < 3).astype(np.float32), (40, 1))  # vertical stripes
    along = np.dstack([np.zeros((40, 40)), np.ones((40, 40))]).astype(np.float32)
    across = np.dstack([np.ones((40, 40)), np.zeros((40, 40))]).astype(np.float32)
    np.testing.assert_allclose(flow_smooth(stripes, along, sigma_m=3.0), stripes, atol=1e-6)
    blurred = flow_smooth(stripes, across, sigma_m=3.0)
    assert blurred[:, 10:30].std() < 0.3 * stripes.std()
    const = np.full((20, 20), 42.0, np.float32)
    np.testing.assert_allclose(flow_smooth(const, _tensor(rings(20)[0]), sigma_m=4.0), 42.0, rtol=1e-6)


def test_gradient_dog_of_flat_region_is_one_minus_tau_times_the_value():
    L = np.full((20, 20), 60.0, np.float32)
    t = np.dstack([np.cos(np.full((20, 20), 0.3)), np.sin(np.full((20, 20), 0.3))]).astype(np.float32)
    np.testing.assert_allclose(gradient_dog(L, t, sigma_e=1.0, tau=0.98), 0.02 * 60.0, atol=1e-4)
    np.testing.assert_allclose(dog_response(L, sigma_e=1.0, tau=0.98), 0.02 * 60.0, atol=1e-4)


# ------------------------------------------------------------------ invariants and contracts


def test_flip_and_transpose_equivariance():
    img = rings(64)[0]
    L = img * np.float32(100.0)
    t = _tensor(img)
    iso = dog_response(L, sigma_e=1.0, tau=0.99)
    mirrored = dog_response(L[:, ::-1].copy(), sigma_e=1.0, tau=0.99)
    np.testing.assert_allclose(mirrored, iso[:, ::-1], atol=1e-4)
    np.testing.assert_allclose(dog_response(L.T.copy(), sigma_e=1.0, tau=0.99), iso.T, atol=1e-4)
    base = flow_dog(L, t, return_response=True)[1]
    flipped_t = np.ascontiguousarray(t[:, ::-1] * np.array([-1, 1], np.float32))
    flipped = flow_dog(np.ascontiguousarray(L[:, ::-1]), flipped_t, return_response=True)[1]
    transposed = flow_dog(np.ascontiguousarray(L.T), np.ascontiguousarray(t.transpose(1, 0, 2)[..., ::-1]),
                          return_response=True)[1]
    for got, want in [(flipped, base[:, ::-1]), (transposed, base.T)]:
        np.testing.assert_allclose(got, want, atol=1e-3)  # |response| is ~2.6 on average


def test_technique_flips_with_the_image(chelsea):
    for spec in ("dog", "xdog:threshold"):
        spec_iso = dict(method="isotropic")
        a = brushwork.stylize(chelsea[:, ::-1].copy(), spec, **spec_iso)
        b = brushwork.stylize(chelsea, spec, **spec_iso)[:, ::-1]
        # the bilateral prefilter sums its samples in another order once flipped (float rounding)
        np.testing.assert_allclose(a, b, atol=1e-3)


def test_inputs_are_not_modified():
    img = rings(32)[0]
    L = img * np.float32(100.0)
    t = _tensor(img)
    L0, t0, img0 = L.copy(), t.copy(), img.copy()
    flow_dog(L, t)
    flow_xdog(L, t)
    flow_smooth(L, t, sigma_m=2.0)
    coherent_lines(img, t, iterations=2)
    xdog(L, sigma=1.0, p=20.0, epsilon=50.0, phi=1.0)
    hatch_threshold(L, epsilon=50.0, phi=1.0)
    np.testing.assert_array_equal(L, L0)
    np.testing.assert_array_equal(t, t0)
    np.testing.assert_array_equal(img, img0)


def test_outputs_have_the_input_layout(astronaut):
    gray = np.ascontiguousarray(astronaut.mean(axis=2))
    for spec in ("dog", "dog:flow", "dog:separable", "xdog", "xdog:woodcut", "coherent-lines"):
        rgb = brushwork.stylize(astronaut, spec)
        assert rgb.shape == astronaut.shape
        np.testing.assert_array_equal(rgb[..., 0], rgb[..., 1])
        np.testing.assert_array_equal(rgb[..., 0], rgb[..., 2])
        assert brushwork.stylize(gray, spec).shape == gray.shape
    tinted = brushwork.stylize(astronaut, "xdog:colour-sketch")
    assert np.abs(tinted[..., 0] - tinted[..., 2]).mean() > 0.05  # real colour
    assert np.all(tinted <= astronaut + 1e-6)                      # ink only darkens


def test_coherent_lines_are_black_on_white(coffee):
    out = brushwork.stylize(coffee, "coherent-lines:iterated")
    assert set(np.unique(out)) <= {0.0, 1.0}
    assert 0.01 < (out == 0).mean() < 0.5
    soft = brushwork.stylize(coffee, "coherent-lines", binary=False)
    assert ((soft > 0) & (soft < 1)).any()


def test_debug_views_show_flow_response_and_edges(astronaut):
    for spec, want in [("dog", ["edge-prefilter", "dog-response", "dog-edges"]),
                       ("dog:flow", ["etf", "edge-prefilter", "fdog-across", "fdog-response", "dog-edges"]),
                       ("dog:separable", ["tensor-flow", "edge-prefilter", "fdog-across", "fdog-response",
                                          "dog-edges"]),
                       ("xdog", ["tensor-flow", "edge-prefilter", "xdog-sharpened", "xdog"]),
                       ("coherent-lines", ["etf", "edge-prefilter", "fdog-response", "lines"])]:
        got = {}
        with debug.collecting(lambda name, pic: got.setdefault(name, pic)):
            brushwork.stylize(astronaut, spec)
        assert [n.split("-", 1)[1] for n in sorted(got)] == want, spec
        assert all(pic.shape[:2] == astronaut.shape[:2] for pic in got.values())


def test_bad_parameters_and_inputs_are_refused():
    L = np.zeros((8, 8), np.float32)
    t = np.dstack([np.ones((8, 8)), np.zeros((8, 8))]).astype(np.float32)
    with pytest.raises(ParameterError, match="sigma_e"):
        flow_dog(L, t, sigma_e=0.0)
    with pytest.raises(ParameterError, match="sigma_m"):
        flow_smooth(L, t, sigma_m=-1.0)
    with pytest.raises(ParameterError, match="k"):
        dog_response(L, sigma_e=1.0, k=1.0)
    with pytest.raises(ParameterError, match="p"):
        xdog_sharpen(L, sigma=1.0, p=-1.0)
    with pytest.raises(ParameterError, match="phi"):
        soft_threshold(L, epsilon=0.0, phi=0.0)
    with pytest.raises(ParameterError, match="epsilon"):
        soft_threshold(L, epsilon=float("nan"), phi=1.0)
    with pytest.raises(ParameterError, match="tau"):
        kang_threshold(L, tau=1.5)
    with pytest.raises(ParameterError, match="iterations"):
        coherent_lines(L, t, iterations=0)
    with pytest.raises(ParameterError, match="layers"):
        hatch_threshold(L, epsilon=0.0, phi=1.0, layers=5)
    with pytest.raises(InputError, match="differ in size"):
        flow_dog(L, t[:4])
    with pytest.raises(InputError, match="NaN"):
        flow_dog(L, np.full((8, 8, 2), np.nan, np.float32))
    with pytest.raises(InputError, match=r"\(H, W, 2\)"):
        gradient_dog(L, np.ones((8, 8), np.float32), sigma_e=1.0)
    img = np.zeros((16, 16, 3), np.float32)
    with pytest.raises(ParameterError, match="method"):
        brushwork.stylize(img, "dog", method="canny")
    with pytest.raises(ParameterError, match="allowed"):
        brushwork.stylize(img, "xdog", p=-3)
    with pytest.raises(ParameterError, match="allowed"):
        brushwork.stylize(img, "coherent-lines", line_threshold=2.0)
    assert KANG_SCALE == 255.0
