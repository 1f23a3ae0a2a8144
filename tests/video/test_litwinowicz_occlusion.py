"""The ``litwinowicz`` temporal method through occlusions, with painters carried generically
(hertzmann, pen and ink): a stroke whose centre the flow marks occluded for a frame or two is
carried and drawn on (the flow's forward-backward check fails far more often on fast motion
than content is really hidden), one occluded for longer is retired, and after an occluder has
passed the painting shows the frame again and stays coherent."""

from __future__ import annotations

import numpy as np
import pytest
import skimage.data

from brushwork.metrics import coherence
from brushwork.metrics.fidelity import stale_mask
from brushwork.video import Motion, estimate_motion
from brushwork.video import temporal as tm
from brushwork.video._stroke_video import anchors

H, W = 96, 128
BOX = (slice(30, 66), slice(40, 84))  # rows, columns where the flow's check fails
N, GONE = 20, 14  # frames of the occlusion clip; the first one without the occluder


def photo() -> np.ndarray:
    img = skimage.data.astronaut()[40:40 + H, 150:150 + W]
    return np.ascontiguousarray(img, np.float32) / 255


def failing() -> Motion:
    """No motion, but the forward-backward check failed in BOX (both ways)."""
    z = Motion.zero(H, W)
    ok = np.ones((H, W), bool)
    ok[BOX] = False
    return Motion(z.forward, z.backward, ok, ok.copy())


def still_with_failures(technique, fail_at, options=None, frames=6):
    """A still photo painted through *frames* frames whose motion fails in BOX at the frames
    *fail_at*: the share of the first frame's strokes anchored in BOX still there at the end,
    and the mean change of the picture from the first frame to the last."""
    img = photo()
    st = tm.make_stylizer(technique, temporal="litwinowicz", options=options, seed=2)
    first = st.reset(img)
    s = st.strokes()
    a = anchors(s)
    y, x = BOX
    inside = (a[:, 0] >= x.start) & (a[:, 0] < x.stop) & (a[:, 1] >= y.start) & (a[:, 1] < y.stop)
    ids = set(s.id[inside].tolist())
    assert len(ids) > 10
    last = first
    for t in range(1, frames):
        last = st.step(img, failing() if t in fail_at else Motion.zero(H, W))
    kept = len(ids & set(st.strokes().id.tolist())) / len(ids)
    return kept, float(np.abs(last - first).mean())


def test_a_brief_flow_failure_keeps_the_strokes_and_the_picture():
    kept, change = still_with_failures("hertzmann", (2, 3))
    kept_now, change_now = still_with_failures("hertzmann", (2, 3), {"occlusion_frames": 0})
    assert kept >= 0.5, kept              # retired at once, about 2 % stay
    assert kept_now <= 0.1, kept_now
    assert change < 0.7 * change_now, (change, change_now)


def test_a_stroke_occluded_for_longer_is_retired():
    kept, _ = still_with_failures("hertzmann", (1, 2, 3, 4, 5))  # 5 frames > occlusion_frames
    brief, _ = still_with_failures("hertzmann", (2, 3))
    assert kept <= 0.25 and kept < 0.5 * brief, (kept, brief)


def test_pen_and_ink_lines_survive_a_brief_flow_failure():
    kept, _ = still_with_failures("pen-and-ink", (2, 3))
    kept_now, _ = still_with_failures("pen-and-ink", (2, 3), {"occlusion_frames": 0})
    assert kept > 4 * kept_now, (kept, kept_now)


def occlusion_clip():
    """The still photo with a 40 x 40 crop of another photo (coffee) sliding across it in
    front from the left, 12 px a frame, gone from frame GONE; the frames and their motions."""
    occ = np.ascontiguousarray(skimage.data.coffee()[100:140, 200:240], np.float32) / 255
    rows, cols = np.mgrid[0:H, 0:W]
    frames = [photo() for _ in range(N)]
    for t, f in enumerate(frames):
        left = 12 * t - 40
        on = (rows >= 28) & (rows < 68) & (cols >= left) & (cols < left + 40)
        f[on] = occ[rows[on] - 28, cols[on] - left]
    assert np.array_equal(frames[GONE], photo()) and not np.array_equal(frames[GONE - 1], photo())
    return frames, [None] + [estimate_motion(a, b) for a, b in zip(frames, frames[1:])]


def painted(technique, method, frames, motions):
    st = tm.make_stylizer(technique, temporal=method, seed=2)
    return [st.reset(frames[0])] + [st.step(f, m) for f, m in zip(frames[1:], motions[1:])]


@pytest.fixture(scope="module")
def clip():
    return occlusion_clip()


@pytest.mark.parametrize("technique", ["hertzmann", "pen-and-ink"])
def test_after_the_occluder_has_passed_the_painting_shows_the_frame(clip, technique):
    frames, motions = clip
    per = painted(technique, "per-frame", frames, motions)
    ours = painted(technique, "litwinowicz", frames, motions)

    def stale(out):
        return float(np.mean([stale_mask(o, s).mean()
                              for o, s in zip(frames[GONE:], out[GONE:])]))

    s_per, s = stale(per), stale(ours)
    assert s <= max(1.5 * s_per, s_per + 0.02), (s, s_per)  # the bar
    e_per = coherence(frames, per, motions=motions).warping_error
    e = coherence(frames, ours, motions=motions).warping_error
    assert e <= e_per / 3, (e, e_per)
