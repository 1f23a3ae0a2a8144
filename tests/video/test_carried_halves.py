"""A carried painter declared ``paints_beside`` (pen and ink, Hertzmann) paints a frame's fresh
boxes in two halves at once, one on a thread beside (:func:`brushwork.video._carried._halves`): the
halves share the work, and where the second one was painted changes no bit of the video."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from brushwork.io.video import VideoReader
from brushwork.registry import get_technique
from brushwork.video import _carried, _pipeline, estimate_motion
from brushwork.video import temporal as tm
from helpers import clip as data_clip


def test_the_boxes_are_shared_out_by_area_largest_first():
    boxes = [(0, 0, 40, 40), (0, 50, 30, 80), (50, 0, 80, 30), (50, 50, 60, 60)]
    a, b = _carried._halves(boxes, (100, 100))
    assert sorted(a + b) == sorted(boxes)
    area = [sum((y1 - y0) * (x1 - x0) for y0, x0, y1, x1 in g) for g in (a, b)]
    assert a[0] == (0, 0, 40, 40) and abs(area[0] - area[1]) <= 100  # 1600 + 100, 900 + 900


def test_one_box_or_a_speck_of_work_is_painted_in_one_call():
    assert _carried._halves([(0, 0, 100, 100)], (100, 100)) is None  # never cut in two
    assert _carried._halves([(0, 0, 10, 10), (20, 20, 30, 30)], (100, 100)) is None  # 2 %


def test_the_painters_with_a_large_fresh_painting_paint_beside():
    assert get_technique("pen-and-ink").paints_beside and get_technique("hertzmann").paints_beside
    assert not get_technique("haeberli").paints_beside  # its fresh painting is too small to share


@pytest.fixture(scope="module")
def carphone():
    with VideoReader(data_clip("carphone_pristine.mp4"), stop=8) as r:
        frames = [np.ascontiguousarray(cv2.resize(f, (176, 144))) for f in r]
    return frames, [None] + [estimate_motion(a, b) for a, b in zip(frames, frames[1:])]


def _painted(painter, frames, motions):
    s = tm.make_stylizer(painter, temporal="hays-essa", seed=2)
    out = [s.reset(frames[0])] + [s.step(f, m) for f, m in zip(frames[1:], motions[1:])]
    return out, s.strokes()


@pytest.mark.parametrize("painter", ["pen-and-ink", "hertzmann"])
def test_the_second_half_gives_the_same_bits_beside_or_in_turn(painter, carphone, monkeypatch):
    frames, motions = carphone
    halves = []
    split = _carried._halves

    def counted(boxes, shape):
        got = split(boxes, shape)
        halves.append(got is not None)
        return got

    monkeypatch.setattr(_carried, "_halves", counted)
    beside, s1 = _painted(painter, frames, motions)
    assert _pipeline.overlapping() and sum(halves) >= 2, halves  # it did split, beside
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")  # the stages in turn: no thread beside
    assert not _pipeline.overlapping()
    in_turn, s2 = _painted(painter, frames, motions)
    assert all(np.array_equal(a, b) for a, b in zip(beside, in_turn))
    assert np.array_equal(s1.points, s2.points) and np.array_equal(s1.id, s2.id)
