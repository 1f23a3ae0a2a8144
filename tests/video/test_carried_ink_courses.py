"""Carried hatching keeps its cross-hatching: ink lines crowd only lines of about their own
course (:func:`brushwork.video._carried._courses`), so the density rule of Litwinowicz's
bookkeeping (a stroke near another of its layer dies) does not thin out the crossing lines
that make pen and ink's dark tones."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from brushwork.io.video import VideoReader
from brushwork.metrics.fidelity import stale_mask
from brushwork.strokes.model import StrokeSet
from brushwork.video import _carried, estimate_motion
from brushwork.video import temporal as tm
from helpers import clip as data_clip


def _lines(chords, shape=(64, 64)):
    pts = np.array(chords, np.float32).reshape(-1, 2)
    return StrokeSet(pts, np.arange(0, len(pts) + 1, 2), 0.6, (0.0, 0.0, 0.0), 1.0, shape=shape)


def test_a_line_s_course_is_the_quarter_of_the_half_turn_its_chord_lies_in():
    s = _lines([[(10, 10), (30, 10)],      # 0 degrees
                [(30, 10), (10, 10)],      # the same line drawn the other way
                [(10, 10), (20, 30)],      # 63 degrees
                [(10, 10), (10, 30)],      # 90
                [(20, 10), (10, 20)]])     # 135
    assert _carried._courses(s).tolist() == [0, 0, 1, 2, 3]


def test_crossing_lines_are_kept_and_parallel_ones_crowd():
    sel = np.arange(4)
    course = np.array([0, 2, 0, 0])
    parts = _carried._by_course(sel, course)
    assert sorted(map(list, parts)) == [[0, 2, 3], [1]]
    assert [list(p) for p in _carried._by_course(sel, None)] == [[0, 1, 2, 3]]


@pytest.fixture(scope="module")
def carphone():
    with VideoReader(data_clip("carphone_pristine.mp4"), stop=6) as r:
        return [np.ascontiguousarray(cv2.resize(f, (176, 144))) for f in r]


def test_the_first_frame_of_carried_hatching_is_as_dark_and_faithful_as_a_fresh_one(carphone):
    """Before: the carried painting thinned the crossing lines out of its very first frame
    (dark tones lighter; here mean 0.418-0.429 against 0.394-0.402 and stale share
    0.37-0.44 against 0.22-0.27, seeds 1-4; now within 0.002 and 0.016)."""
    frame = carphone[0]
    fresh = tm.make_stylizer("pen-and-ink", temporal="per-frame", seed=3).reset(frame)
    for method in ("hays-essa", "litwinowicz"):
        carried = tm.make_stylizer("pen-and-ink", temporal=method, seed=3).reset(frame)
        assert abs(float(carried.mean()) - float(fresh.mean())) < 0.006, method
        assert stale_mask(frame, carried).mean() <= stale_mask(frame, fresh).mean() + 0.03


def test_carried_hatching_keeps_its_tone_while_the_video_moves(carphone):
    """The ink's share of the paper, against a fresh painting of each frame: 0.950-0.957
    before (the crossing lines thinned out, then refused at birth), 0.99-1.00 now."""
    motions = [None] + [estimate_motion(a, b) for a, b in zip(carphone, carphone[1:])]
    s = tm.make_stylizer("pen-and-ink", temporal="hays-essa", seed=3)
    out = [s.reset(carphone[0])] + [s.step(f, m) for f, m in zip(carphone[1:], motions[1:])]
    fresh = [tm.make_stylizer("pen-and-ink", temporal="per-frame", seed=3).reset(f)
             for f in carphone]
    ink = [1.0 - float(o.mean()) for o in out]
    ink_fresh = [1.0 - float(f.mean()) for f in fresh]
    assert min(i / j for i, j in zip(ink, ink_fresh)) > 0.975, (ink, ink_fresh)
