"""The rasterizer against NumPy references: area, anti-aliased edges, caps, order, opacity."""

import numpy as np
import pytest

from brushwork.errors import InputError, ParameterError
from brushwork.strokes import RenderParams, StrokeSet, rasterize, render_strokes, sample_curves

FLAT = dict(brush_texture=False)


def _one(points, r, shape=(40, 60), curve="polyline", **kw):
    return StrokeSet.from_lists([points], r, (0, 0, 0), shape=shape, curve=curve, **kw)


def _coverage(s, **kw):
    return rasterize(s, alpha=True, **FLAT, **kw).alpha


def _distance_to_polylines(v, off, h, w, step=1.0, offset=0.0):
    """Per pixel (or sub-sample) centre, the distance to each stroke's polyline: (n, H', W')."""
    ys = np.arange(0, h, step) + offset
    xs = np.arange(0, w, step) + offset
    yy, xx = np.meshgrid(ys, xs, indexing="ij")
    out = []
    for i in range(len(off) - 1):
        p = v[off[i]:off[i + 1]].astype(np.float64)
        d = np.full(yy.shape, np.inf)
        for (ax, ay), (bx, by) in zip(p[:-1], p[1:]):
            dx, dy = bx - ax, by - ay
            L2 = dx * dx + dy * dy
            t = np.clip(((xx - ax) * dx + (yy - ay) * dy) / L2, 0, 1) if L2 > 0 else 0.0
            d = np.minimum(d, np.hypot(xx - ax - t * dx, yy - ay - t * dy))
        out.append(d)
    return np.array(out)


def _box_coverage(d, r):
    return np.maximum(np.minimum(d + r, 0.5) - np.maximum(d - r, -0.5), 0.0)


def _supersampled(s, n=16):
    """Exact area of the stroke (within r of its polyline) in every pixel, by n x n sub-samples."""
    v, off = sample_curves(s, tolerance=0.01)
    d = _distance_to_polylines(v, off, s.height, s.width, 1.0 / n, 0.5 / n - 0.5)[0]
    inside = d < s.radius[0]
    return inside.reshape(s.height, n, s.width, n).mean(axis=(1, 3))


@pytest.mark.parametrize("r", [1.0, 2.0, 4.5])
@pytest.mark.parametrize("end", [(50.0, 20.0), (45.0, 33.0)])
def test_straight_stroke_area(r, end):
    start = (10.0, 8.0) if end[1] > 30 else (10.0, 20.0)
    s = _one([start, end], r)
    length = np.hypot(end[0] - start[0], end[1] - start[1])
    assert _coverage(s).sum() == pytest.approx(2 * r * length + np.pi * r * r, rel=0.01)


def test_edge_pixel_centred_on_the_edge_gets_half():
    cov = _coverage(_one([(5, 10), (55, 10)], 5.0))
    col = cov[:, 30]
    np.testing.assert_allclose(col[[5, 15]], 0.5, atol=1e-6)  # edges at y = 5 and y = 15
    np.testing.assert_allclose(col[6:15], 1.0, atol=1e-6)
    assert col[:5].max() == 0 and col[16:].max() == 0
    shifted = _coverage(_one([(5, 10.25), (55, 10.25)], 5.0))[:, 30]
    assert shifted[15] == pytest.approx(0.75, abs=1e-6) and shifted[5] == pytest.approx(0.25, abs=1e-6)


def test_thin_line_coverage_is_its_width():
    cov = _coverage(_one([(5, 10), (55, 10)], 0.2))
    assert cov[10, 30] == pytest.approx(0.4, abs=1e-6) and cov[9, 30] == 0


def test_round_caps_against_supersampled_area():
    s = _one([(15.0, 20.0), (40.0, 20.0)], 6.0)
    cov = _coverage(s)
    ref = _supersampled(s)
    assert np.abs(cov - ref).max() < 0.08  # a box filter on a curved edge
    assert np.abs(cov - ref).mean() < 0.005
    cap = cov[:, 41:].sum() + 0.5 * cov[:, 40].sum()  # beyond x = 40
    assert cap == pytest.approx(np.pi * 36 / 2, rel=0.02)


@pytest.mark.parametrize("curve", ["polyline", "catmull-rom", "bspline"])
def test_coverage_is_the_distance_to_the_nearest_segment(curve):
    """Random wiggles, hairpins and repeated points: exact against brute force over all segments."""
    rng = np.random.default_rng(1)
    for trial in range(40):
        m = int(rng.integers(1, 8))
        pts = rng.uniform(4, 36, (m, 2))
        if trial % 3 == 0 and m > 3:
            pts[1] = pts[0]
            pts[-1] = pts[-3] + rng.normal(0, 0.3, 2)
        r = float(rng.choice([0.4, 1.5, 3.0, 7.0, 12.0]))
        s = _one(pts, r, shape=(40, 44), curve=curve)
        v, off = sample_curves(s)
        ref = _box_coverage(_distance_to_polylines(v, off, 40, 44)[0], r)
        np.testing.assert_allclose(_coverage(s), ref, atol=2e-5)


def test_later_stroke_is_on_top_and_order_keys_decide():
    pts = [[(10, 20), (50, 20)], [(30, 5), (30, 35)]]
    s = StrokeSet.from_lists(pts, 4, [(1, 0, 0), (0, 0, 1)], shape=(40, 60), curve="polyline")
    img = render_strokes(s, **FLAT)
    np.testing.assert_allclose(img[20, 30], (0, 0, 1))
    np.testing.assert_allclose(img[20, 15], (1, 0, 0))
    swapped = render_strokes(s.replace(order=[1.0, 0.0]), **FLAT)
    np.testing.assert_allclose(swapped[20, 30], (1, 0, 0))


def test_opacity_composites_over():
    s = StrokeSet.from_lists([[(10, 20), (50, 20)], [(30, 5), (30, 35)]], 4, [(0, 0, 0), (0, 0, 1)],
                             [0.5, 0.5], shape=(40, 60), curve="polyline")
    img = render_strokes(s, **FLAT, canvas=(1.0, 1.0, 1.0))
    np.testing.assert_allclose(img[20, 15], (0.5, 0.5, 0.5), atol=1e-6)
    np.testing.assert_allclose(img[20, 30], (0.25, 0.25, 0.75), atol=1e-6)  # blue over grey


@pytest.mark.parametrize("curve", ["polyline", "catmull-rom"])
def test_no_double_darkening_at_joints(curve):
    zigzag = [(5, 30), (20, 8), (26, 34), (40, 6), (41, 30), (55, 12)]
    s = _one(zigzag, 3.5, curve=curve, opacity=0.5)
    img = render_strokes(s, **FLAT, canvas=1.0)[..., 0]
    full = _coverage(s.replace(opacity=[1.0])) > 0.999
    assert full.sum() > 300
    np.testing.assert_allclose(img[full], 0.5, atol=1e-6)
    assert img.min() >= 0.5 - 1e-6


def test_layer_by_layer_equals_all_at_once():
    rng = np.random.default_rng(2)
    pts = [rng.uniform(0, 60, (4, 2)) for _ in range(40)]
    s = StrokeSet.from_lists(pts, rng.uniform(1, 6, 40), rng.random((40, 3)), rng.uniform(0.3, 1, 40),
                             shape=(50, 64))
    a, b = s.select(np.arange(20)), s.select(np.arange(20, 40))
    whole = render_strokes(s, seed=3)
    layered = render_strokes(b, canvas=render_strokes(a, seed=3), seed=3)
    np.testing.assert_allclose(layered, whole, atol=1e-6)


def test_window_is_a_crop_of_the_full_rendering():
    rng = np.random.default_rng(3)
    pts = [rng.uniform(-10, 90, (3, 2)) for _ in range(60)]
    s = StrokeSet.from_lists(pts, rng.uniform(1, 8, 60), rng.random((60, 3)), shape=(70, 80))
    full = rasterize(s, seed=1, alpha=True, height=True)
    part = rasterize(s, seed=1, alpha=True, height=True, window=(13, 21, 50, 77))
    np.testing.assert_allclose(part.image, full.image[13:50, 21:77], atol=1e-6)
    np.testing.assert_allclose(part.alpha, full.alpha[13:50, 21:77], atol=1e-6)
    np.testing.assert_allclose(part.height, full.height[13:50, 21:77], atol=1e-6)


def test_strokes_off_the_canvas_are_clipped():
    s = StrokeSet.from_lists([[(-30, -30), (-5, -5)], [(-20, 10), (80, 10)], [(1e6, 5), (2e6, 5)]], 3,
                             (0, 0, 0), shape=(20, 30), curve="polyline")
    cov = _coverage(s)
    assert cov[:, :].sum() == pytest.approx(2 * 3 * 30, rel=0.01)  # only the crossing stroke
    assert cov[0, 0] == pytest.approx(_coverage(StrokeSet.from_lists(
        [[(-30, -30), (-5, -5)]], 3, (0, 0, 0), shape=(20, 30)))[0, 0]) == 0


def test_paint_stays_inside_the_bounds():
    rng = np.random.default_rng(4)
    s = StrokeSet.from_lists([rng.uniform(5, 55, (5, 2)) for _ in range(8)], rng.uniform(1, 5, 8),
                             (0, 0, 0), shape=(60, 60), curve="catmull-rom")
    b = s.bounds()
    yy, xx = np.mgrid[:60, :60]
    for i in range(len(s)):
        cov = _coverage(s.select([i]))
        outside = (xx < b[i, 0]) | (xx > b[i, 2]) | (yy < b[i, 1]) | (yy > b[i, 3])
        assert cov[outside].max(initial=0) == 0 and cov.sum() > 0


def test_bristles_streak_along_the_stroke():
    # mid-tone paint (black paint stays black: tests/strokes/test_paint_look.py); the streaks'
    # contrast grows from the head to the tail, their pattern across the stroke stays the same
    s = _one([(5, 20), (75, 20)], 12.0, shape=(40, 80)).replace(color=[(0.6, 0.45, 0.3)])
    img = render_strokes(s, canvas=1.0, seed=5)[..., 0]
    inner = img[12:29, 20:60]  # inside the stroke, away from the caps
    assert inner.std(axis=0).mean() > 0.01  # varies across the stroke
    dev = inner - inner.mean(axis=0)
    assert np.corrcoef(dev[:, 0], dev[:, -1])[0, 1] > 0.99  # the same streaks all along
    assert dev[:, -1].std() > dev[:, 0].std() * 1.1         # stronger towards the tail
    assert render_strokes(s, canvas=1.0, seed=6)[..., 0][12:29, 20:60].tolist() != inner.tolist()


def test_texture_follows_ids_not_array_positions():
    rng = np.random.default_rng(5)
    s = StrokeSet.from_lists([rng.uniform(0, 50, (3, 2)) for _ in range(10)], 5, rng.random((10, 3)),
                             shape=(50, 50), id=rng.permutation(100)[:10])
    perm = rng.permutation(10)
    np.testing.assert_array_equal(render_strokes(s, seed=1), render_strokes(s.select(perm), seed=1))


def test_deterministic_with_a_seed_and_contract_output():
    rng = np.random.default_rng(6)
    s = StrokeSet.from_lists([rng.uniform(0, 40, (4, 2)) for _ in range(30)], 3, rng.random((30, 3)),
                             rng.random(30), shape=(40, 48))
    a = render_strokes(s, seed=9, paint_texture=True)
    assert a.dtype == np.float32 and a.flags.c_contiguous and a.shape == (40, 48, 3)
    assert 0 <= a.min() and a.max() <= 1
    np.testing.assert_array_equal(a, render_strokes(s, seed=9, paint_texture=True))
    assert not np.array_equal(a, render_strokes(s, seed=10, paint_texture=True))
    np.testing.assert_array_equal(render_strokes(s, seed=1, **FLAT), render_strokes(s, seed=2, **FLAT))


def test_json_round_trip_renders_the_same(tmp_path):
    rng = np.random.default_rng(7)
    s = StrokeSet.from_lists([rng.uniform(0, 40, (4, 2)) for _ in range(30)], rng.uniform(1, 4, 30),
                             rng.random((30, 3)), shape=(40, 48), curve="catmull-rom")
    t = StrokeSet.from_json(s.to_json(tmp_path / "s.json"))
    np.testing.assert_array_equal(render_strokes(t, seed=4, paint_texture=True),
                                  render_strokes(s, seed=4, paint_texture=True))


def test_canvas_choices_and_input_untouched():
    s = _one([(10, 10), (30, 10)], 3, shape=(20, 40), background=(0.2, 0.4, 0.6))
    np.testing.assert_allclose(render_strokes(s, **FLAT)[0, 0], (0.2, 0.4, 0.6), atol=1e-7)
    np.testing.assert_allclose(render_strokes(s, **FLAT, canvas=0.5)[0, 0], (0.5, 0.5, 0.5))
    gray = np.full((20, 40), 0.25, np.float64)
    np.testing.assert_allclose(render_strokes(s, **FLAT, canvas=gray)[0, 0], (0.25,) * 3)
    img = np.random.default_rng(0).random((20, 40, 3)).astype(np.float32)
    before = img.copy()
    out = render_strokes(s, canvas=img)
    np.testing.assert_array_equal(img, before)
    np.testing.assert_array_equal(out[0], img[0])
    assert render_strokes(StrokeSet.empty((5, 6)), canvas=(0, 1, 0))[2, 3].tolist() == [0, 1, 0]


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(canvas=np.zeros((5, 5, 3), np.float32)), InputError, "canvas must be 20x40"),
    (dict(canvas=np.zeros((20, 40), np.uint8)), InputError, "integer"),
    (dict(canvas=(2.0, 0, 0)), ParameterError, r"canvas colour must be in \[0, 1\]"),
    (dict(canvas="white"), ParameterError, "canvas must be None, a gray level"),
    (dict(seed=-1), ParameterError, "seed must be a non-negative integer"),
    (dict(window=(0, 0, 30, 10)), ParameterError, "must lie inside the canvas"),
    (dict(window=(1, 2)), ParameterError, r"window must be \(y0, x0, y1, x1\)"),
    (dict(bristle_width=0.1), ParameterError, "bristle_width"),
    (dict(sharpness=2), ParameterError, "unknown parameter 'sharpness'"),
])
def test_bad_arguments(kwargs, error, match):
    s = _one([(10, 10), (30, 10)], 3, shape=(20, 40))
    with pytest.raises(error, match=match):
        render_strokes(s, **kwargs)


def test_needs_a_stroke_set():
    with pytest.raises(InputError, match="strokes must be a StrokeSet"):
        render_strokes(np.zeros((3, 2)))


def test_painter_parameters_inherit_the_render_controls():
    class PainterParams(RenderParams):
        """A painter's parameters."""

    s = _one([(10, 10), (30, 10)], 3, shape=(20, 40))
    p = PainterParams(brush_texture=False)
    np.testing.assert_array_equal(render_strokes(s, p), render_strokes(s, **FLAT))
    np.testing.assert_array_equal(render_strokes(s, p, brush_texture=True, seed=2),
                                  render_strokes(s, seed=2))
