"""Litwinowicz 1997 impressionist strokes (brushwork.strokes.litwinowicz)."""

import numpy as np
import pytest

import brushwork
from brushwork.errors import ParameterError
from brushwork.fields import structure_tensor, tensor_eigen
from brushwork.strokes import StrokeSet, rasterize, sample_curves
from brushwork.strokes.litwinowicz import LitwinowiczParams, litwinowicz, seed_grid

EDGE_X = 31.5  # the step_edge fixture changes between columns 31 and 32


def _crossings(strokes: StrokeSet, edge_x: float = EDGE_X) -> int:
    """Strokes whose sampled curve has points on both sides of x = edge_x by more than their radius."""
    v, off = sample_curves(strokes)
    lo = np.minimum.reduceat(v[:, 0], off[:-1])
    hi = np.maximum.reduceat(v[:, 0], off[:-1])
    r = strokes.radius
    return int(np.sum((lo < edge_x - r) & (hi > edge_x + r)))


def _main(strokes: StrokeSet) -> StrokeSet:
    """The seeded strokes, without the gap-filling dabs (painted first, negative order keys)."""
    return strokes.select(strokes.order >= 0)


def _directions(strokes: StrokeSet):
    p = strokes.points.reshape(-1, 2, 2).astype(np.float64)
    d = p[:, 1] - p[:, 0]
    length = np.hypot(d[:, 0], d[:, 1])
    return d, length, p.mean(axis=1)


HORIZONTAL = np.zeros((64, 64))  # orientation guide: every stroke wants to run across the edge


@pytest.mark.parametrize("curved", [False, True])
def test_clipped_strokes_never_cross_a_strong_edge(step_edge, curved):
    s = litwinowicz(step_edge, seed=2, orientation=HORIZONTAL, length_min=8, length_max=20,
                    spacing=2, curved=curved)
    assert len(s) > 900
    assert _crossings(s) == 0
    # the image's own orientation runs along the edge; nothing crosses either
    assert _crossings(litwinowicz(step_edge, seed=2, length_max=20)) == 0


def test_unclipped_strokes_cross_the_edge(step_edge):
    s = litwinowicz(step_edge, seed=2, orientation=HORIZONTAL, length_min=8, length_max=20, spacing=2,
                    clip=False)
    assert _crossings(s) > 20


def test_clipped_strokes_end_on_the_crest_of_the_edge(step_edge):
    s = _main(litwinowicz(step_edge, seed=4, orientation=HORIZONTAL, angle_jitter=0, length_min=30,
                          length_max=30, jitter=0))
    cx, _ = seed_grid((64, 64), 3.0, 0.0, np.random.default_rng(0))  # jitter 0: the centres
    p = s.points.reshape(-1, 2, 2)
    right_end, left_end = p[:, :, 0].max(axis=1), p[:, :, 0].min(axis=1)
    towards = (cx > EDGE_X - 14) & (cx < EDGE_X - 1.5)  # left of the edge, able to reach it
    assert towards.sum() > 50
    # strokes grown towards the edge stop within a pixel of its crest at x = 31.5 ...
    assert np.all(np.abs(right_end[towards] - EDGE_X) <= 1.0)
    back = (cx > EDGE_X + 1.5) & (cx < EDGE_X + 14)
    assert np.all(np.abs(left_end[back] - EDGE_X) <= 1.0)
    # ... and run their full half length away from it
    far = cx < EDGE_X - 20
    np.testing.assert_allclose(right_end[far] - cx[far], 15.0, atol=1e-4)


def test_canvas_is_covered(photo):
    s = litwinowicz(photo, seed=3)
    alpha = rasterize(s, alpha=True, brush_texture=False).alpha
    assert alpha.min() >= 0.99
    dabs = np.sum(s.order < 0)
    assert dabs < 0.2 * len(s)  # the gap-filling dabs are a minority


def test_strokes_follow_the_edge_tangent_on_a_photo(astronaut):
    p = LitwinowiczParams(angle_jitter=0.0)
    s = _main(litwinowicz(astronaut, p, seed=1))
    d, length, mid = _directions(s)
    ev = tensor_eigen(structure_tensor(astronaut, sigma_smooth=2.0))
    ix = np.clip(np.rint(mid[:, 0]).astype(int), 0, 95)
    iy = np.clip(np.rint(mid[:, 1]).astype(int), 0, 95)
    strong = (ev.anisotropy[iy, ix] > 0.8) & (ev.lambda1[iy, ix] > np.percentile(ev.lambda1, 80)) & (length > 2)
    assert strong.sum() > 40
    t = ev.tangent[iy, ix][strong]
    u = d[strong] / length[strong, None]
    dev = np.degrees(np.arccos(np.clip(np.abs((u * t).sum(axis=1)), 0, 1)))
    assert np.median(dev) < 12.0 and dev.mean() < 20.0
    # and the angle perturbation spreads them by about its amount
    s15 = _main(litwinowicz(astronaut, seed=1))
    d15, l15, _ = _directions(s15)
    u15 = d15[strong] / np.maximum(l15[strong, None], 1e-9)
    dev15 = np.degrees(np.arccos(np.clip(np.abs((u15 * t).sum(axis=1)), 0, 1)))
    assert dev15.mean() > dev.mean()


def test_same_seed_same_strokes(coffee):
    a, b = litwinowicz(coffee, seed=9), litwinowicz(coffee, seed=9)
    assert a == b
    assert litwinowicz(coffee, seed=10) != a


def test_random_order_and_attribute_ranges(chelsea):
    p = LitwinowiczParams(clip=False, radius_min=1.5, radius_max=2.5, length_min=4, length_max=10)
    s = litwinowicz(chelsea, p, seed=5)
    main = _main(s)
    assert np.array_equal(np.sort(main.order), np.arange(len(main)))
    assert not np.array_equal(main.order, np.arange(len(main)))  # shuffled
    assert main.radius.min() >= 1.5 and main.radius.max() <= 2.5
    _, length, mid = _directions(main)
    inside = (mid[:, 0] > 6) & (mid[:, 0] < 89) & (mid[:, 1] > 6) & (mid[:, 1] < 89)
    assert length[inside].min() >= 4 - 1e-4 and length[inside].max() <= 10 + 1e-4


def test_colour_and_intensity_perturbation_bounds(rocket):
    plain = _main(litwinowicz(rocket, seed=1, jitter=0, color_jitter=0, intensity_jitter=0))
    xs, ys = seed_grid(rocket.shape[:2], 3.0, 0.0, np.random.default_rng(0))
    base = rocket[np.rint(ys).astype(int), np.rint(xs).astype(int)]
    np.testing.assert_allclose(plain.color, base, atol=1e-6)  # grid centres fall on pixels
    s = _main(litwinowicz(rocket, seed=1, jitter=0, color_jitter=0.05, intensity_jitter=0.1))
    lo = np.clip((base - 0.05) * 0.9, 0, 1) - 1e-6
    hi = np.clip((base + 0.05) * 1.1, 0, 1) + 1e-6
    assert np.all((s.color >= lo) & (s.color <= hi))
    assert np.abs(s.color - base).max() > 0.04


def test_orientation_guide_turns_the_strokes(coffee):
    vertical = np.full(coffee.shape[:2], np.pi / 2)
    s = _main(litwinowicz(coffee, seed=1, orientation=vertical, clip=False, angle_jitter=0))
    d, length, _ = _directions(s)
    assert np.all(np.abs(d[length > 1, 0]) < 1e-3 * length[length > 1])
    own = _main(litwinowicz(coffee, seed=1, clip=False, angle_jitter=0))
    d2, l2, _ = _directions(own)
    assert np.mean(np.abs(d2[:, 0]) > 0.5 * l2) > 0.2


def test_emphasis_moves_clipping_and_detail(step_edge):
    emph = np.zeros((64, 64), np.float32)
    emph[:32] = 1.0  # top half: detail
    s = _main(litwinowicz(step_edge, seed=3, orientation=HORIZONTAL, emphasis=emph, length_min=4,
                          length_max=20, spacing=2))
    _, length, mid = _directions(s)
    top, bottom = mid[:, 1] < 30, mid[:, 1] > 34
    cross = _crossings(s.select(bottom)), _crossings(s.select(top))
    assert cross[0] > 10 and cross[1] == 0  # clipped only where emphasised
    far = np.abs(mid[:, 0] - EDGE_X) > 12
    assert length[top & far].mean() < 0.5 * length[bottom & far].mean()  # shorter strokes there


def test_gray_input_and_render(step_edge):
    out = brushwork.stylize(step_edge, "litwinowicz", seed=1, brush_texture=False, color_jitter=0,
                            intensity_jitter=0)
    assert out.shape == step_edge.shape
    assert abs(out[:, :24].mean() - 0.2) < 0.02 and abs(out[:, 40:].mean() - 0.8) < 0.02


def test_parameter_errors(astronaut):
    with pytest.raises(ParameterError, match="radius_min"):
        litwinowicz(astronaut, radius_min=3, radius_max=2)
    with pytest.raises(ParameterError, match="length_min"):
        litwinowicz(astronaut, length_min=12, length_max=10)
    with pytest.raises(ParameterError, match="spacing"):
        litwinowicz(astronaut, spacing=0.5)


def test_coverage_stamp_matches_a_brute_force_capsule():
    from brushwork.strokes import _litwinowicz_kernels as K

    rng = np.random.default_rng(0)
    y, x = np.mgrid[:40, :40].astype(np.float64)
    for k in range(200):
        a = rng.uniform(-5, 45, 2)
        b = a + [(rng.normal(0, 8), rng.normal(0, 8)), (rng.normal(0, 8), 0.0), (0.0, rng.normal(0, 8)),
                 (0.0, 0.0)][k % 4]
        reach = rng.uniform(0.3, 6.0)
        mask = np.zeros((40, 40), np.uint8)
        K._stamp(mask, a[0], a[1], b[0], b[1], reach)
        d = b - a
        t = np.clip(((x - a[0]) * d[0] + (y - a[1]) * d[1]) / max(d @ d, 1e-300), 0, 1)
        dist = np.hypot(x - a[0] - t * d[0], y - a[1] - t * d[1])
        wrong = (mask.astype(bool) != (dist <= reach)) & (np.abs(dist - reach) > 1e-6)
        assert not wrong.any()
