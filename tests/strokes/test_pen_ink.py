"""Pen-and-ink hatching after Salisbury et al. 1997 (brushwork.strokes.pen_ink)."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from helpers import rings

import brushwork
from brushwork.errors import ParameterError
from brushwork.strokes import StrokeSet, sample_curves, svg_text
from brushwork.strokes.pen_ink import PenInkParams, layer_coverage, pen_and_ink, render_ink

TONES = (np.arange(8) + 0.5) / 8
EDGE_X = 31.5  # the step_edge fixture changes between columns 31 and 32


def _ramp() -> np.ndarray:
    """128x128 gray image of 8 vertical tone patches, 16 px wide, tones 1/16 .. 15/16."""
    return np.ascontiguousarray(np.tile(TONES[np.arange(128) // 16], (128, 1)).astype(np.float32))


def _layer(s: StrokeSet, k: int) -> StrokeSet:
    """The strokes of hatching direction k (0-based), or the outlines for k = 'outline'."""
    counts = list(s.meta["layers"].values())
    i = list(s.meta["layers"]).index(k) if isinstance(k, str) else k
    start = sum(counts[:i])
    return s.select(np.arange(start, start + counts[i]))


def _segments(s: StrokeSet):
    """Directions (unit) and midpoints of the segments between consecutive control points."""
    d, mid = [], []
    for i in range(len(s)):
        p = s.stroke_points(i).astype(np.float64)
        d.append(p[1:] - p[:-1])
        mid.append(0.5 * (p[1:] + p[:-1]))
    d, mid = np.concatenate(d), np.concatenate(mid)
    return d / np.linalg.norm(d, axis=1, keepdims=True), mid


def _deviation(d, field) -> float:
    """Mean angle in degrees between segment directions and field vectors (orientations)."""
    f = field / np.linalg.norm(field, axis=1, keepdims=True)
    return float(np.degrees(np.arccos(np.clip(np.abs((d * f).sum(axis=1)), 0, 1))).mean())


def test_ink_coverage_reproduces_the_tone_of_each_patch():
    img = _ramp()
    out = brushwork.stylize(img, "pen-and-ink", seed=1, outline=False)
    assert out.shape == img.shape
    for k, tone in enumerate(TONES):
        patch = out[8:-8, 16 * k + 3:16 * k + 13]  # away from the patch borders
        assert abs((1.0 - patch.mean()) - (1.0 - tone)) < 0.10, f"patch {k}: tone {tone}"
    # dark patches are cross-hatched, light ones hatched in one direction only
    s = pen_and_ink(img, seed=1, outline=False)
    second = _layer(s, 1)
    _, mid = _segments(second)
    assert mid[:, 0].mean() < 64 and np.mean(mid[:, 0] > 96) < 0.02


def test_single_direction_still_matches_light_and_mid_tones():
    img = _ramp()
    p = PenInkParams(directions=1, outline=False)
    s = pen_and_ink(img, p, seed=2)
    assert list(s.meta["layers"]) == ["direction-1"]
    out = render_ink(s, p, seed=2, source=img)
    for k in range(3, 8):  # darkness up to 0.56; one direction saturates at 0.85
        patch = out[8:-8, 16 * k + 3:16 * k + 13]
        assert abs(patch.mean() - TONES[k]) < 0.10


def test_layer_coverages_compose_to_the_target_darkness():
    d = np.linspace(0, 0.98, 200)  # below the 85% cap per direction.astype(np.float32)
    c = layer_coverage(d, [0.0, 0.35, 0.65])
    total = 1 - np.prod([1 - ck.astype(np.float64) for ck in c], axis=0)
    np.testing.assert_allclose(total, d, atol=1e-5)
    assert np.all(c[1][d < 0.35] == 0) and np.all(c[2][d < 0.65] == 0)
    assert all(np.all(np.diff(ck) >= -1e-7) for ck in c)  # every direction darkens with the tone


def test_hatching_follows_the_rings():
    img, _, _, _ = rings(128)
    s = _layer(pen_and_ink(img, seed=3, outline=False, angle_jitter=0), 0)
    assert len(s) > 50
    d, mid = _segments(s)
    c = (128 - 1) / 2
    tangent = np.stack([-(mid[:, 1] - c), mid[:, 0] - c], axis=1)  # along the rings
    keep = np.linalg.norm(tangent, axis=1) > 10  # away from the centre
    assert _deviation(d[keep], tangent[keep]) < 10.0


def test_orientation_guide_and_cross_hatching_angles(coffee):
    y, x = np.mgrid[:96, :96].astype(np.float64) - 47.5
    vortex = np.stack([-y, x], axis=-1)  # circles around the centre
    s = pen_and_ink(coffee, seed=4, orientation=vortex, angle_jitter=0, clip=False, outline=False)
    d, mid = _segments(_layer(s, 0))
    field = np.stack([-(mid[:, 1] - 47.5), mid[:, 0] - 47.5], axis=1)
    keep = np.linalg.norm(field, axis=1) > 8
    assert _deviation(d[keep], field[keep]) < 8.0
    # the second direction is turned by cross_angle from the guide
    d2, mid2 = _segments(_layer(s, 1))
    f2 = np.stack([-(mid2[:, 1] - 47.5), mid2[:, 0] - 47.5], axis=1)
    keep2 = np.linalg.norm(f2, axis=1) > 8
    assert abs(_deviation(d2[keep2], f2[keep2]) - 80.0) < 10.0


def test_fixed_angle_hatching(astronaut):
    s = _layer(pen_and_ink(astronaut, seed=1, field="fixed", hatch_angle=30, angle_jitter=0,
                           outline=False), 0)
    d, _ = _segments(s)
    a = np.radians(-30.0)  # counter-clockwise on screen: y points down
    assert _deviation(d, np.tile([np.cos(a), np.sin(a)], (len(d), 1))) < 6.0


def _crossings(s: StrokeSet) -> int:
    v, off = sample_curves(s)
    lo = np.minimum.reduceat(v[:, 0], off[:-1])
    hi = np.maximum.reduceat(v[:, 0], off[:-1])
    return int(np.sum((lo < EDGE_X - 1.5) & (hi > EDGE_X + 1.5)))


def test_lines_are_clipped_at_a_strong_edge(step_edge):
    across = np.zeros((64, 64))  # the guide asks for lines across the edge
    s = pen_and_ink(step_edge, seed=5, orientation=across, outline=False, length_min=12, length_max=40)
    assert len(s) > 40
    assert _crossings(s) == 0
    loose = pen_and_ink(step_edge, seed=5, orientation=across, outline=False, length_min=12,
                        length_max=40, clip=False)
    assert _crossings(loose) > 10


def test_outlines_trace_the_edge(step_edge):
    s = pen_and_ink(step_edge, seed=1)
    out = _layer(s, "outline")
    assert 1 <= len(out) <= 3
    v, _ = sample_curves(out)
    assert np.all(np.abs(v[:, 0] - EDGE_X) <= 1.0)
    assert np.ptp(v[:, 1]) > 50  # the whole edge, top to bottom


def test_same_seed_same_strokes(chelsea):
    a = pen_and_ink(chelsea, seed=7)
    assert a == pen_and_ink(chelsea, seed=7)
    assert a != pen_and_ink(chelsea, seed=8)


def test_svg_is_xml_with_one_ink_colour(chelsea):
    s = pen_and_ink(chelsea, seed=2, ink="sepia")
    root = ET.fromstring(svg_text(s))
    paths = [e for e in root.iter() if e.tag.endswith("path")]
    assert len(paths) == len(s)
    assert {e.get("stroke") for e in paths} == {"#452914"}
    plot = ET.fromstring(svg_text(s, plotter=True))
    groups = [e for e in plot.iter() if e.tag.endswith("}g")]
    assert len(groups) == 1 and groups[0].get("stroke") == "#452914"


def test_emphasis_draws_finer_shorter_lines_and_outlines_where_bright(astronaut):
    mask = np.zeros((96, 96), np.float32)
    mask[:, :48] = 1.0
    s = pen_and_ink(astronaut, seed=3, emphasis=mask, outline_threshold=0.03)
    plain = pen_and_ink(astronaut, seed=3, outline_threshold=0.03)
    hatch = s.select(np.arange(len(s) - s.meta["layers"]["outline"]))
    centre = np.array([hatch.stroke_points(i).mean(axis=0)[0] for i in range(len(hatch))])
    is_left = centre < 44
    is_right = centre > 52
    assert hatch.radius[is_left].mean() < 0.8 * hatch.radius[is_right].mean()  # finer ...
    assert is_left.sum() > 1.5 * is_right.sum()  # ... denser (the tone is kept, see below)
    lengths = np.array([np.linalg.norm(np.diff(hatch.stroke_points(i), axis=0), axis=1).sum()
                        for i in range(len(hatch))])
    assert lengths[is_left].mean() < lengths[is_right].mean()  # ... shorter
    v, _ = sample_curves(_layer(s, "outline"))
    assert len(v) and np.all(v[:, 0] < 48 + 1.0)  # outlines only where emphasised
    v_plain, _ = sample_curves(_layer(plain, "outline"))
    assert np.any(v_plain[:, 0] > 52)


def test_tone_is_kept_where_emphasised():
    img = _ramp()
    mask = np.ones((128, 128), np.float32)
    out = render_ink(pen_and_ink(img, seed=1, emphasis=mask, outline=False), PenInkParams(), seed=1,
                     source=img)
    for k in (1, 3, 5, 7):
        assert abs(out[8:-8, 16 * k + 3:16 * k + 13].mean() - TONES[k]) < 0.10


def test_gray_in_gray_out_and_white_paper(chelsea):
    gray = np.ascontiguousarray(chelsea.mean(axis=2))
    out = brushwork.stylize(gray, "pen-and-ink", seed=1)
    assert out.shape == gray.shape and out.max() == pytest.approx(1.0)
    white = brushwork.stylize(np.ones((32, 32), np.float32), "pen-and-ink", seed=1)
    assert white.min() == 1.0  # white in, blank paper out


def test_parameter_errors(step_edge):
    with pytest.raises(ParameterError, match="length_min"):
        pen_and_ink(step_edge, length_min=50, length_max=20)
    with pytest.raises(ParameterError, match="cross_start"):
        pen_and_ink(step_edge, cross_start=0.7, third_start=0.6)
    with pytest.raises(ParameterError, match="ink"):
        pen_and_ink(step_edge, ink="red")
