"""Paint that reads as paint (issue 10, item 2): the default bristle texture keeps a stroke's
colour (no grey-striped "tar" on dark paint) and draws no light or dark ring along a stroke's
border (no tubes).  Each test compares the default textured render with the flat render of the
same strokes."""

import numpy as np
import pytest

from brushwork.image import luma
from brushwork.registry import get_technique
from brushwork.strokes import StrokeSet, rasterize, render_strokes

PAINTERS = ["hertzmann", "litwinowicz", "haeberli", "moments"]


def _scattered(color, background, n=400, size=160, max_length=40.0, seed=0) -> StrokeSet:
    """*n* curved strokes of radius 2 to 8 and length 0 to *max_length*, one colour, overlapping."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(0, size, (n, 1, 2))
    length = rng.uniform(0, max_length, (n, 1, 1))
    heading = rng.uniform(0, 2 * np.pi, (n, 1, 1)) + np.linspace(0, 0.8, 4)[None, :, None]
    steps = np.concatenate([np.cos(heading), np.sin(heading)], axis=2) * length / 3
    steps[:, 0] = 0
    pts = (start + np.cumsum(steps, axis=1)).reshape(-1, 2)
    return StrokeSet(pts, np.arange(0, 4 * n + 1, 4), rng.uniform(2, 8, n), color, 1.0,
                     shape=(size, size), background=background, curve="catmull-rom")


@pytest.mark.parametrize("max_length", [0.0, 12.0, 40.0, 120.0])
@pytest.mark.parametrize("color, background", [((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)),
                                               ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0)),
                                               ((0.05, 0.04, 0.06), (0.9, 0.9, 0.85))])
def test_textured_paint_keeps_its_flat_colour(color, background, max_length):
    # the worst case: one layer of strokes on a canvas of the opposite tone, where every bit of
    # thinned paint shows the canvas (the texture this one replaced drifted 7 to 25/255 here)
    s = _scattered(color, background, max_length=max_length)
    painted = rasterize(s, alpha=True, brush_texture=False).alpha > 0.999
    flat = render_strokes(s, brush_texture=False)[painted].mean()
    textured = render_strokes(s, seed=3)[painted].mean()
    assert abs(textured - flat) * 255 < 3.0


@pytest.mark.parametrize("name", PAINTERS)
def test_a_painter_keeps_a_black_region_black(astronaut, name):
    img = astronaut.copy()
    img[16:80, 16:80] = 5 / 255
    tech = get_technique(name)
    flat = tech.run(img, tech.params(brush_texture=False), seed=0)
    textured = tech.run(img, tech.params(), seed=0)
    inside = (slice(24, 72), slice(24, 72))
    assert abs(textured[inside].mean() - flat[inside].mean()) * 255 < 3.0


def _border_profile(color, canvas, radius=6.0, n=240, seed=1):
    """Mean luminance (textured - flat, in 1/255) at each row offset -radius-1..radius+1 from the
    centre lines of *n* horizontal strokes, one per 20-row band, each with its own id."""
    rows = 20
    s = StrokeSet.from_lists([[(8, rows // 2 + rows * i), (112, rows // 2 + rows * i)] for i in range(n)],
                             radius, color, shape=(rows * n, 120), curve="polyline",
                             background=(canvas,) * 3)
    flat = luma(render_strokes(s, brush_texture=False))
    textured = luma(render_strokes(s, seed=seed))
    offsets = np.arange(-int(radius) - 1, int(radius) + 2)
    centre = rows // 2 + rows * np.arange(n)
    diff = textured - flat
    return offsets, np.array([diff[centre + o, 24:96].mean() for o in offsets]) * 255


@pytest.mark.parametrize("color, canvas", [((0.55, 0.5, 0.45), 0.15), ((0.1, 0.1, 0.12), 1.0),
                                           ((0.9, 0.45, 0.2), 0.5)])
def test_no_ring_along_a_stroke_border(color, canvas):
    # averaged over many strokes, the texture's effect is the same at the border as inside: no
    # lighter or darker band along the edge (the old texture: a 31/255 band beside 21/255 inside)
    offsets, diff = _border_profile(color, canvas)
    border = (np.abs(offsets) >= 4) & (np.abs(offsets) <= 6)
    inside = np.abs(offsets) <= 3
    assert abs(diff[border].mean() - diff[inside].mean()) < 1.5
    assert np.abs(diff).max() < 3.0


def test_streaks_show_on_mid_tones_and_leave_black_and_white_paint_alone():
    s = StrokeSet.from_lists([[(5, 20), (75, 20)]] * 3, 12.0, [(0.5, 0.4, 0.3), (0, 0, 0), (1, 1, 1)],
                             shape=(40, 80), curve="polyline", id=[0, 1, 2])
    for i, (lo, hi) in enumerate([(0.01, 0.2), (0, 1e-6), (0, 1e-6)]):
        one = s.select([i])
        inner = render_strokes(one, canvas=0.5, seed=5)[12:29, 20:60, 0]  # away from the caps
        assert lo <= inner.std(axis=0).mean() <= hi


def test_streaks_run_on_through_the_caps_instead_of_ringing_them():
    # a stroke's streaks are lines along it; if they followed the distance to the curve they would
    # curl round its caps and close into rings parallel to the border: an outlined tube.  On an
    # arc round the end point (one side of the cap, 10 to 80 degrees), the paint must cross the
    # streaks, not follow one (the old texture: a rim 0.16 times as varied as the width).
    colors = np.random.default_rng(2).uniform(0.3, 0.7, (20, 3))
    s = StrokeSet.from_lists([[(30, 30 + 60 * i), (90, 30 + 60 * i)] for i in range(20)], 16.0, colors,
                             shape=(1200, 130), curve="polyline")
    img = luma(render_strokes(s, seed=4, bristle_fray=0.0))  # fray: not the ragged tip
    angle = np.radians(np.linspace(10, 80, 36))
    ratios = []
    for i in range(20):
        yc = 30 + 60 * i
        rows = np.round(yc + 12 * np.sin(angle)).astype(int)
        rim = img[rows, np.round(90 + 12 * np.cos(angle)).astype(int)]
        across = img[yc - 12:yc + 13, 60]
        ratios.append(rim.std() / across.std())
    assert np.median(ratios) > 0.6
