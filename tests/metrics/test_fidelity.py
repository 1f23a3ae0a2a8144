"""Fidelity and scene cuts in the coherence metrics: a frozen video is stale, a cut pair is
left out, and the warping error's motion-boundary exclusion is there."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import skimage.data

from brushwork.errors import InputError
from brushwork.metrics import CoherenceMeter, coherence
from brushwork.metrics.fidelity import highpass, stale_mask, texture_energy
from brushwork.video import Motion


def pan(photo: str, n: int, step: int = 2, h: int = 72, w: int = 96) -> list[np.ndarray]:
    """A real photo panned right by *step* pixels a frame."""
    img = getattr(skimage.data, photo)().astype(np.float32) / 255
    img = img if img.ndim == 3 else np.repeat(img[..., None], 3, axis=2)
    return [np.ascontiguousarray(img[40:40 + h, 150 - step * t:150 - step * t + w, :3])
            for t in range(n)]


def test_a_frozen_video_is_stale_and_a_faithful_one_is_not():
    frames = pan("chelsea", 8, step=6)
    frozen = [frames[0]] * len(frames)
    faithful = coherence(frames, frames)
    stuck = coherence(frames, frozen)
    assert faithful.stale_share == 0.0
    assert stuck.stale_share > 0.05 > faithful.stale_share
    # what the other measures see of it: marks glued to the screen
    assert stuck.shower_door == 1.0


def test_style_alone_is_not_stale_but_wrong_colours_are():
    frame = pan("astronaut", 1)[0]
    rng = np.random.default_rng(0)
    marks = np.clip(frame + rng.normal(0, 0.15, frame.shape).astype(np.float32), 0, 1)
    assert stale_mask(frame, marks).mean() < 0.01      # fine marks average out
    shifted = np.clip(frame + np.float32(0.2), 0, 1)
    assert stale_mask(frame, shifted).mean() > 0.5     # another colour is stale


def test_texture_energy_falls_when_marks_are_washed_out():
    frame = pan("coffee", 1)[0]
    blurred = cv2.GaussianBlur(frame, (0, 0), 2.0)
    assert texture_energy(highpass(blurred, 2.0)) < 0.5 * texture_energy(highpass(frame, 2.0))


def test_a_cut_pair_is_left_out_and_the_shots_measure_as_apart():
    a, b = pan("chelsea", 11), pan("coffee", 6)  # the detector's shots have 10 frames or more
    rng = np.random.default_rng(2)
    styl = [np.clip(f + rng.uniform(-0.05, 0.05, f.shape).astype(np.float32), 0, 1)
            for f in a + b]
    whole = coherence(a + b, styl)
    assert whole.cuts == (11,)  # the render's detector found the cut
    first, second = coherence(a, styl[:11]), coherence(b, styl[11:])
    assert whole.per_pair == first.per_pair + second.per_pair
    assert whole.warping_error == pytest.approx(np.mean(first.per_pair + second.per_pair))
    with_pair = coherence(a + b, styl, cuts=())  # no cut: the unrelated pair is counted
    assert with_pair.warping_error > 1.5 * whole.warping_error  # one pair of 16: ~+80 %
    assert coherence(a + b, styl, cuts=[11]).per_pair == whole.per_pair  # given, as found


def test_the_warping_error_leaves_out_motion_boundaries(monkeypatch):
    """A square moving over a still photo, stylized by a filter whose support straddles its
    edge: the edge pixels' error is excluded (Sundaram et al.'s flow-gradient test)."""
    bg = pan("rocket", 1, h=96, w=128)[0]
    square = pan("astronaut", 1, h=24, w=24)[0]
    frames = []
    for t in range(5):
        f = bg.copy()
        f[36:60, 20 + 8 * t:44 + 8 * t] = square
        frames.append(f)
    motions = [None]
    for t in range(1, 5):
        fw = np.zeros((96, 128, 2), np.float32)
        fw[36:60, 20 + 8 * (t - 1):44 + 8 * (t - 1), 0] = 8.0
        bw = np.zeros((96, 128, 2), np.float32)
        bw[36:60, 20 + 8 * t:44 + 8 * t, 0] = -8.0
        ones = np.ones((96, 128), bool)
        motions.append(Motion(fw, bw, ones, ones))
    styl = [cv2.GaussianBlur(f, (0, 0), 3.0) for f in frames]
    kept = coherence(frames, styl, motions=motions)
    import brushwork.video.motion as motion_module

    monkeypatch.setattr(motion_module, "motion_boundaries", lambda flow: np.zeros(
        flow.shape[:2], bool))
    counted = coherence(frames, styl, motions=motions)
    assert counted.warping_error > 1.15 * kept.warping_error
    assert counted.valid_fraction > kept.valid_fraction


def test_a_video_of_single_frame_shots_has_no_pair_to_measure():
    frames = [pan(p, 1)[0] for p in ("chelsea", "coffee", "rocket")]
    meter = CoherenceMeter(cuts=[1, 2])
    for f in frames:
        meter.update(f, f)
    with pytest.raises(InputError, match="needs two frames of one shot"):
        meter.result()
