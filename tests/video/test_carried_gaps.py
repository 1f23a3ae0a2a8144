"""A carried painting covers its canvas as a fresh one does: the gaps its strokes open as
they drift apart and thin out are filled with the frame's colour under every stroke
(:meth:`brushwork.video._carried.CarriedPopulation._gap_dabs`), so no bare canvas shows --
not the first frame's mean colour in flat specks, not Hertzmann's white canvas on a dark
clip."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from brushwork.io.video import VideoReader
from brushwork.strokes.render import rasterize
from brushwork.video import estimate_motion
from brushwork.video import temporal as tm
from helpers import clip as data_clip

N = 14


def bunny(scale: float = 1.0, noise: float = 0.0) -> list[np.ndarray]:
    """Big Buck Bunny's frames 40-53 at 256 x 144 (camera motion), scaled in brightness,
    with Gaussian noise."""
    rng = np.random.default_rng(0)
    with VideoReader(data_clip("bigbuckbunny.mp4"), start=40, stop=40 + N) as r:
        frames = [cv2.resize(f, (256, 144), interpolation=cv2.INTER_AREA) for f in r]
    return [np.clip(f * scale + rng.normal(0, noise, f.shape), 0, 1).astype(np.float32)
            for f in frames]


def painted(technique, method, frames, **params):
    motions = [None] + [estimate_motion(a, b) for a, b in zip(frames, frames[1:])]
    s = tm.make_stylizer(technique, params=params or None, temporal=method, seed=1)
    out, bare = [s.reset(frames[0])], []
    for f, m in zip(frames[1:], motions[1:]):
        out.append(s.step(f, m))
        shown = s.shown if method == "paint-over" else s.strokes()
        cover = rasterize(shown, brush_texture=False, alpha=True).alpha
        bare.append(float((cover < 0.5).mean()))
    return out, bare


@pytest.mark.parametrize("method", ["hays-essa", "litwinowicz", "paint-over"])
@pytest.mark.parametrize("technique", ["haeberli", "moments"])
def test_a_carried_painting_leaves_no_canvas_bare(technique, method):
    # before the gap dabs: 1-4 % of the canvas bare from the second frame on (paint-over:
    # 0.2-0.7 %)
    _, bare = painted(technique, method, bunny())
    assert max(bare) < 0.002, bare


@pytest.mark.parametrize("method", ["hays-essa", "litwinowicz"])
def test_no_white_canvas_shows_through_a_dark_carried_hertzmann(method):
    frames = bunny(scale=0.15, noise=0.03)
    assert max(float(f.max()) for f in frames) < 0.45
    out, _ = painted("hertzmann", method, frames, canvas="white")
    white = np.array([(o.max(axis=2) > 0.5).mean() for o in out])
    # before the gap dabs: white specks on every frame, up to 0.7 % of it under hays-essa;
    # now a pixel or two on a few frames (the half-size coverage map cannot see every
    # gap a pixel wide), none on most
    assert white.max() < 5e-4 and np.median(white) == 0, white


@pytest.mark.parametrize("curve", ["polyline", "bspline"])
def test_the_blocks_marked_under_strokes_hold_all_their_paint(curve):
    """mark_stroke_blocks (the dabs under fading strokes): every pixel a chosen stroke
    paints lies in a marked block (blocks of 4 x 4 pixels, pixel x in block (x + 1) // 4),
    and a stroke not chosen marks nothing."""
    from brushwork.strokes.model import StrokeSet
    from brushwork.video._stroke_video_kernels import mark_stroke_blocks

    rng = np.random.default_rng(3)
    h, w = 90, 130
    paths = [np.cumsum(rng.normal(0, 6, (int(rng.integers(1, 9)), 2)), axis=0) + (65, 45)
             for _ in range(40)]
    s = StrokeSet.from_lists(paths, radius=rng.uniform(0.5, 9, 40), color=(0.5, 0.5, 0.5),
                             shape=(h, w), curve=curve)
    chosen = rng.random(40) < 0.5
    blocks = np.zeros((-(-(h + 1) // 4), -(-(w + 1) // 4)), bool)
    mark_stroke_blocks(s.points, s.offsets, s.radius, chosen, 4.0, blocks)
    paint = rasterize(s.select(chosen), brush_texture=False, alpha=True).alpha > 0
    ys, xs = np.nonzero(paint)
    assert blocks[(ys + 1) // 4, (xs + 1) // 4].all()
    assert blocks.mean() < 0.9  # not everything
    none = np.zeros_like(blocks)
    mark_stroke_blocks(s.points, s.offsets, s.radius, np.zeros(40, bool), 4.0, none)
    assert not none.any()
