"""PDE filters (Perona-Malik, mean curvature flow, shock filter, constrained MCF) and Kang & Lee's
shape-simplifying abstraction: the papers' properties, measured, and NumPy references."""

import numpy as np
import pytest

import brushwork
from brushwork import ParameterError, debug
from brushwork.filters import diffusion as D
from brushwork.fields.blur import gaussian_blur
from brushwork.progress import reporting

METHODS = ["perona-malik", "mean-curvature", "shock", "constrained-mean-curvature"]
N = 96
YY, XX = np.mgrid[:N, :N].astype(np.float32)


def disk(r0: float) -> np.ndarray:
    c = (N - 1) / 2
    return (np.hypot(XX - c, YY - c) <= r0).astype(np.float32)


def square() -> np.ndarray:
    img = np.zeros((N, N), np.float32)
    img[24:72, 24:72] = 1.0
    return img


def wedge(half_angle_deg: float = 10.0, reach: int = 80) -> np.ndarray:
    """A thin spike: apex at (x, y) = (20, 48), opening to the right up to x = 80."""
    a = np.tan(np.radians(half_angle_deg))
    return ((XX >= 20) & (XX <= reach) & (np.abs(YY - 48) <= (XX - 20) * a)).astype(np.float32)


def tip_column(img: np.ndarray) -> int:
    """Leftmost column where the shape (above 0.5) still reaches."""
    return int(np.argmax((img > 0.5).any(axis=0)))


# ----------------------------------------------------------------------------- invariants

@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("shape", [(24, 32), (24, 32, 3)])
def test_constant_image_stays_constant(method, shape):
    img = np.full(shape, 0.37, np.float32)
    if len(shape) == 3:
        img[...] = (0.2, 0.5, 0.9)
    out = brushwork.stylize(img, "diffusion", method=method, iterations=10)
    np.testing.assert_array_equal(out, img)


def test_shape_simplify_keeps_a_constant_image():
    img = np.full((24, 32, 3), (0.2, 0.5, 0.9), np.float32)
    np.testing.assert_array_equal(brushwork.stylize(img, "shape-simplify", rounds=2), img)


@pytest.mark.parametrize("method", METHODS)
def test_flip_equivariance(method, coffee):
    img = coffee[:48, :64]
    a = brushwork.stylize(img, "diffusion", method=method, iterations=5)
    b = brushwork.stylize(np.ascontiguousarray(img[:, ::-1]), "diffusion", method=method, iterations=5)
    diff = np.abs(a - b[:, ::-1])
    if method == "shock":  # where the smoothed Laplacian is ~0 its sign may follow rounding
        assert (diff > 1e-5).mean() < 0.005
    else:
        atol = 1e-5 if method != "constrained-mean-curvature" else 2e-3  # the ETF's filter is not symmetric
        assert diff.max() < atol


def test_input_untouched_by_the_helpers(chelsea):
    before = chelsea.copy()
    D.perona_malik(chelsea, iterations=2)
    D.mean_curvature_flow(chelsea, iterations=2)
    D.constrained_mean_curvature_flow(chelsea, iterations=2)
    D.shock_filter(chelsea, iterations=2)
    np.testing.assert_array_equal(chelsea, before)


# ----------------------------------------------------------------------------- Perona-Malik

def test_perona_malik_keeps_the_step_sharp_and_removes_noise(noisy_step_edge):
    out = D.perona_malik(noisy_step_edge, iterations=30, contrast=0.05)
    for sl in (np.s_[:, 4:26], np.s_[:, 38:60]):
        assert out[sl].std() < 0.35 * noisy_step_edge[sl].std()
    jump = np.median(out[:, 32] - out[:, 31])
    assert jump > 0.9 * 0.6  # the 0.2 | 0.8 step is still a one-pixel jump
    # a linear filter with the same noise reduction smears it
    blurred = gaussian_blur(np.ascontiguousarray(noisy_step_edge[..., 0]), 2.0)
    assert np.median(blurred[:, 32] - blurred[:, 31]) < 0.5 * jump


@pytest.mark.parametrize("conductance", ["exponential", "rational"])
def test_perona_malik_maximum_principle(conductance, astronaut):
    out = D.perona_malik(astronaut, iterations=15, contrast=0.2, conductance=conductance)
    assert np.all(out.max(axis=(0, 1)) <= astronaut.max(axis=(0, 1)) + 1e-6)
    assert np.all(out.min(axis=(0, 1)) >= astronaut.min(axis=(0, 1)) - 1e-6)
    assert np.abs(out - astronaut).mean() > 0.005  # it did smooth


def test_perona_malik_gray_equals_its_rgb_copy(chelsea):
    gray = np.ascontiguousarray(chelsea[..., 1])
    rgb = np.repeat(gray[..., None], 3, axis=2)
    a = D.perona_malik(gray, iterations=5)
    b = D.perona_malik(rgb, iterations=5)
    for c in range(3):
        np.testing.assert_allclose(b[..., c], a, atol=1e-6)


def test_larger_contrast_smooths_more(coffee):
    tv = [np.abs(np.diff(D.perona_malik(coffee, iterations=10, contrast=k), axis=1)).mean()
          for k in (0.01, 0.05, 0.3)]
    assert tv[0] > tv[1] > tv[2]


# ----------------------------------------------------------------------------- mean curvature flow

def test_mcf_shrinks_a_disk_at_the_theoretical_rate():
    """A circle of radius r under kappa |grad u| obeys r(t)^2 = r0^2 - 2t."""
    r0 = 20.0
    cur = disk(r0)
    times, r2 = [0.0], [(cur > 0.5).sum() / np.pi]
    for _ in range(3):
        cur = D.mean_curvature_flow(cur, iterations=100, time_step=0.25)
        times.append(times[-1] + 25.0)
        r2.append((cur > 0.5).sum() / np.pi)
    slope = np.polyfit(times, r2, 1)[0]
    assert slope == pytest.approx(-2.0, rel=0.1)
    for t, v in zip(times, r2):
        assert v == pytest.approx(r2[0] - 2.0 * t, abs=8.0)


def test_mcf_rounds_the_corners_of_a_square_but_not_its_sides():
    out = D.mean_curvature_flow(square(), iterations=100)
    corner = out[24:30, 24:30] > 0.5
    assert corner.mean() < 0.5  # the corner is rounded off
    assert (out[46:50, 24] > 0.5).all() and (out[24, 46:50] > 0.5).all()  # the sides stay put


def test_cmcf_keeps_a_sharp_tip_that_mcf_rounds_off():
    spike = wedge(10.0)
    early_m = tip_column(D.mean_curvature_flow(spike, iterations=40))
    early_c = tip_column(D.constrained_mean_curvature_flow(spike, iterations=40))
    late_m = tip_column(D.mean_curvature_flow(spike, iterations=160))
    late_c = tip_column(D.constrained_mean_curvature_flow(spike, iterations=160))
    assert late_m - early_m >= 6  # MCF keeps eating the spike from its tip
    assert late_c - early_c <= 1  # CMCF stops where the level line leaves the flow
    assert late_c <= late_m - 8


@pytest.mark.parametrize("corner_deg, columns, factor", [(20, 20, 3.0), (40, 12, 3.0),
                                                         (60, 12, 2.0), (90, 12, 1.1)])
def test_cmcf_keeps_more_of_a_corner_than_mcf_the_sharper_the_more(corner_deg, columns, factor):
    """The share of a corner's first columns still inside the shape after 160 steps: CMCF
    keeps more at every angle, several times more for acute corners (where the level line
    turns hardest against the smoothed flow) and still more at a right angle."""
    shape = wedge(corner_deg / 2, reach=85)
    tip = (XX < 20 + columns) & (shape > 0.5)
    m = (D.mean_curvature_flow(shape, iterations=160)[tip] > 0.5).mean()
    c = (D.constrained_mean_curvature_flow(shape, iterations=160)[tip] > 0.5).mean()
    assert c >= factor * m and c - m >= 0.05, (c, m)


def test_cmcf_with_zero_constraint_is_mcf(rocket):
    a = D.mean_curvature_flow(rocket, iterations=5)
    b = D.constrained_mean_curvature_flow(rocket, iterations=5, constraint=0.0)
    np.testing.assert_array_equal(a, b)


# ----------------------------------------------------------------------------- shock filter

def blurred_step(sigma: float = 2.0) -> np.ndarray:
    step = np.full((32, 64), 0.2, np.float32)
    step[:, 32:] = 0.8
    return gaussian_blur(step, sigma)


def test_shock_filter_sharpens_a_blurred_step_without_overshoot():
    src = blurred_step()
    out = D.shock_filter(src, iterations=10, time_step=0.5, sigma=1.0)
    grad_in = np.abs(np.diff(src, axis=1)).max()
    grad_out = np.abs(np.diff(out, axis=1)).max()
    assert grad_out > 2.5 * grad_in
    assert out.min() >= src.min() - 1e-6 and out.max() <= src.max() + 1e-6
    # the edge stays where it was: the 0.5 crossing between columns 31 and 32
    row = out[16]
    assert row[30] < 0.5 < row[33]
    assert np.abs(out[:, :24] - 0.2).max() < 1e-3 and np.abs(out[:, 40:] - 0.8).max() < 1e-3


def test_shock_filter_invents_no_colour():
    t = blurred_step()
    a, b = np.array([0.8, 0.1, 0.2], np.float32), np.array([0.1, 0.7, 0.3], np.float32)
    s = (t - 0.2) / 0.6
    img = (a + s[..., None] * (b - a)).astype(np.float32)  # every pixel on the segment a-b
    out = D.shock_filter(img, iterations=10, time_step=0.5)
    d = b - a
    rel = out - a
    along = rel @ d / (d @ d)
    off = rel - along[..., None] * d
    assert np.abs(off).max() < 1e-5  # still on the segment: channels moved together
    assert np.abs(np.diff(out[..., 1], axis=1)).max() > 2.5 * np.abs(np.diff(img[..., 1], axis=1)).max()


# ----------------------------------------------------------------------------- NumPy references

def pad(u):
    return np.pad(u, ((0, 0), (1, 1), (1, 1)), mode="edge").astype(np.float64)


def planar(img):
    return img[None] if img.ndim == 2 else np.moveaxis(img, 2, 0)


def ref_perona_malik(img, lam, k, conductance):
    u = planar(img).astype(np.float64)
    p = pad(u)
    out = u.copy()
    for d in (p[:, :-2, 1:-1] - u, p[:, 2:, 1:-1] - u, p[:, 1:-1, 2:] - u, p[:, 1:-1, :-2] - u):
        m = (d * d).mean(axis=0)
        g = np.exp(-m / k ** 2) if conductance == "exponential" else 1.0 / (1.0 + m / k ** 2)
        out += lam * g * d
    return out


def ref_curvature(img, dt, normal=None, weight=0.0, eps=1e-6):
    u = planar(img).astype(np.float64)
    p = pad(u)
    ix = (p[:, 1:-1, 2:] - p[:, 1:-1, :-2]) / 2
    iy = (p[:, 2:, 1:-1] - p[:, :-2, 1:-1]) / 2
    ixx = p[:, 1:-1, 2:] - 2 * u + p[:, 1:-1, :-2]
    iyy = p[:, 2:, 1:-1] - 2 * u + p[:, :-2, 1:-1]
    ixy = (p[:, 2:, 2:] - p[:, :-2, 2:] - p[:, 2:, :-2] + p[:, :-2, :-2]) / 4
    g2 = ix * ix + iy * iy
    v = (ixx * iy * iy - 2 * ix * iy * ixy + iyy * ix * ix + eps / 2 * (ixx + iyy)) / (g2 + eps)
    if normal is not None:
        s = np.abs(normal[0] * ix + normal[1] * iy) / np.sqrt(g2 + eps)
        v *= (1 - weight) + weight * s
    return u + dt * v


def ref_shock(img, dt, sigma):
    u = planar(img).astype(np.float64)
    p = pad(u)
    guide = p[0] if u.shape[0] == 1 else np.tensordot([0.2126, 0.7152, 0.0722], p, axes=1)
    lap = D.smoothed_laplacian(guide.astype(np.float32), sigma)
    out = u.copy()
    _, h, w = u.shape
    for y in range(h):
        for x in range(w):
            s = -np.sign(lap[y, x])
            c = guide[y + 1, x + 1]
            moves = []
            for (dy, dx) in ((0, 1), (1, 0)):
                back = c - guide[y + 1 - dy, x + 1 - dx]
                fwd = guide[y + 1 + dy, x + 1 + dx] - c
                m = min(abs(back), abs(fwd)) if back * fwd > 0 else 0.0
                if m > 0:
                    forward = (fwd > 0) == (s > 0)  # the higher side when dilating
                    o = 1 if forward else -1
                    moves.append((m, abs(fwd) if forward else abs(back), dy * o, dx * o))
            norm = np.sqrt(sum(m * m for m, *_ in moves))
            if s == 0 or norm == 0:
                continue
            for m, diff, oy, ox in moves:
                out[:, y, x] += dt * m / norm * m / diff * (p[:, y + 1 + oy, x + 1 + ox] - u[:, y, x])
    return out


def unplanar(u, gray):
    return u[0] if gray else np.moveaxis(u, 0, 2)


@pytest.fixture(params=["gray", "rgb"])
def tiny(request):
    rng = np.random.default_rng(11)
    img = rng.random((7, 9, 3)).astype(np.float32) * 0.8 + 0.1
    return np.ascontiguousarray(img[..., 0]) if request.param == "gray" else img


@pytest.mark.parametrize("conductance", ["exponential", "rational"])
def test_perona_malik_step_matches_numpy(tiny, conductance):
    got = D.perona_malik(tiny, iterations=1, time_step=0.2, contrast=0.3, conductance=conductance)
    want = unplanar(ref_perona_malik(tiny, 0.2, 0.3, conductance), tiny.ndim == 2)
    np.testing.assert_allclose(got, want, atol=1e-4 if conductance == "exponential" else 1e-6)


def test_curvature_step_matches_numpy(tiny):
    got = D.mean_curvature_flow(tiny, iterations=1, time_step=0.2)
    want = unplanar(ref_curvature(tiny, 0.2), tiny.ndim == 2)
    np.testing.assert_allclose(got, np.clip(want, 0, 1), atol=1e-5)


def test_constrained_curvature_step_matches_numpy(tiny):
    rng = np.random.default_rng(3)
    ang = rng.uniform(0, np.pi, tiny.shape[:2])
    normal = (np.cos(ang).astype(np.float32), np.sin(ang).astype(np.float32))
    got = D.constrained_mean_curvature_flow(tiny, iterations=1, time_step=0.2, constraint=0.7, normal=normal)
    want = unplanar(ref_curvature(tiny, 0.2, normal, 0.7), tiny.ndim == 2)
    np.testing.assert_allclose(got, np.clip(want, 0, 1), atol=1e-5)


def test_shock_step_matches_numpy(tiny):
    got = D.shock_filter(tiny, iterations=1, time_step=0.5, sigma=1.0)
    want = unplanar(ref_shock(tiny, 0.5, 1.0), tiny.ndim == 2)
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert np.abs(got - tiny).max() > 0.01  # the step did something


# ----------------------------------------------------------------------------- shape-simplify

def test_shape_simplify_flattens_and_cleans_a_photo(chelsea):
    out = brushwork.stylize(chelsea, "shape-simplify:light")
    tv = lambda im: np.abs(np.diff(im, axis=0)).mean() + np.abs(np.diff(im, axis=1)).mean()
    assert tv(out) < 0.6 * tv(chelsea)  # flat shapes
    # yet the edges left are steps: the steepest steps keep (most of) their height
    grad = lambda im: np.percentile(np.abs(np.diff(im.mean(-1), axis=1)), 99.5)
    assert grad(out) > 0.6 * grad(chelsea)


def test_shape_simplify_constraint_protects_an_elongated_feature():
    bar = np.zeros((N, N), np.float32)
    bar[46:50, 20:76] = 1.0  # 4 x 56 pixels
    length = lambda im: int(((im > 0.5).sum(axis=0) > 0).sum())
    plain = brushwork.stylize(bar, "shape-simplify", flow="mean-curvature", rounds=8, iterations=20)
    kept = brushwork.stylize(bar, "shape-simplify", flow="constrained", rounds=8, iterations=20)
    assert length(kept) >= length(plain) + 8


def test_more_rounds_simplify_more(coffee):
    tv = [np.abs(np.diff(brushwork.stylize(coffee, "shape-simplify", rounds=r), axis=1)).mean()
          for r in (1, 3, 6)]
    assert tv[0] > tv[1] > tv[2]


# ----------------------------------------------------------------------------- plumbing

def test_progress_is_reported_per_iteration(rocket):
    calls = []
    with reporting(lambda done, total, label: calls.append((done, total))):
        brushwork.stylize(rocket, "diffusion", method="shock", iterations=4)
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]
    calls.clear()
    with reporting(lambda done, total, label: calls.append((done, total))):
        brushwork.stylize(rocket, "shape-simplify", rounds=2, iterations=3, shock_iterations=1)
    assert [d for d, _ in calls] == list(range(1, 9)) and {t for _, t in calls} == {8}


def test_debug_views(astronaut):
    got = {}
    with debug.collecting(lambda name, pic: got.setdefault(name.split("-", 1)[1], pic)):
        brushwork.stylize(astronaut, "diffusion", method="shock", iterations=2)
        brushwork.stylize(astronaut, "diffusion", method="constrained-mean-curvature", iterations=2)
        brushwork.stylize(astronaut, "diffusion", iterations=2)
        brushwork.stylize(astronaut, "shape-simplify", rounds=2, iterations=2)
    for name in ("shock-laplacian", "shock-direction", "edge-tangent-flow", "conductance",
                 "constraint-speed", "after-curvature-flow"):
        assert name in got
        assert got[name].shape[:2] == astronaut.shape[:2]


@pytest.mark.parametrize("technique, bad, match", [
    ("diffusion", {"method": "heat"}, "method"),
    ("diffusion", {"time_step": 0.3}, "at most 0.25"),
    ("diffusion", {"time_step": 0.6, "method": "shock"}, "time_step"),
    ("diffusion", {"iterations": 0}, "iterations"),
    ("diffusion", {"diffusion_contrast": 0.0}, "contrast"),
    ("diffusion", {"conductance": "linear"}, "conductance"),
    ("diffusion", {"constraint": 1.5}, "constraint"),
    ("shape-simplify", {"time_step": 0.3}, "time_step"),
    ("shape-simplify", {"flow": "heat"}, "flow"),
    ("shape-simplify", {"rounds": 0}, "rounds"),
])
def test_bad_parameters(technique, bad, match, rocket):
    with pytest.raises(ParameterError, match=match):
        brushwork.stylize(rocket, technique, **bad)


def test_helpers_refuse_bad_steps(rocket):
    with pytest.raises(ParameterError, match="iterations"):
        D.mean_curvature_flow(rocket, iterations=-1)
    with pytest.raises(ParameterError, match="time_step"):
        D.mean_curvature_flow(rocket, time_step=0.3)
    with pytest.raises(ParameterError, match="time_step"):
        D.shock_filter(rocket, time_step=0.75)
    with pytest.raises(ParameterError, match="contrast"):
        D.perona_malik(rocket, contrast=-1.0)
    with pytest.raises(ParameterError, match="sigma"):
        D.shock_filter(rocket, sigma=0.0)
