"""The fresh paintings' mosaic (:mod:`brushwork.video._mosaic`): several boxes of a frame
packed side by side, painted in one call, the strokes sent back to their boxes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brushwork import registry
from brushwork.strokes.model import StrokeSet
from brushwork.video._mosaic import (MOSAIC_PAD, boxes_picture, mosaic, pack,
                                     unpack_strokes_to_boxes)
from brushwork.video._stroke_video import anchors


@st.composite
def frame_and_boxes(draw):
    h, w = draw(st.integers(8, 60)), draw(st.integers(8, 60))
    boxes = []
    for _ in range(draw(st.integers(1, 6))):
        y0, x0 = draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1))
        boxes.append((y0, x0, draw(st.integers(y0 + 1, h)), draw(st.integers(x0 + 1, w))))
    return (h, w), boxes, draw(st.integers(0, 6))


@settings(max_examples=60, deadline=None)
@given(frame_and_boxes())
def test_every_crop_lies_whole_in_the_mosaic_apart_from_the_others(case):
    (h, w), boxes, pad = case
    frame = np.random.default_rng(0).random((h, w, 3)).astype(np.float32)
    shape, places = pack(boxes, w, pad)
    img = mosaic(frame, boxes, places, shape, pad)
    cells = np.zeros(shape, np.int64)
    for (y0, x0, y1, x1), (r, c) in zip(boxes, places):
        assert r >= pad and c >= pad and r + y1 - y0 + pad <= shape[0]
        assert c + x1 - x0 + pad <= shape[1]
        assert np.array_equal(img[r:r + y1 - y0, c:c + x1 - x0], frame[y0:y1, x0:x1])
        cells[r - pad:r + y1 - y0 + pad, c - pad:c + x1 - x0 + pad] += 1
    assert cells.max() == 1  # each crop with its border, none overlapping
    # no black gap (an edge beside every crop): every pixel is a colour of the frame
    assert np.isin(img.reshape(-1, 3).view([("", img.dtype)] * 3),
                   frame.reshape(-1, 3).view([("", frame.dtype)] * 3)).all()


def test_one_box_is_its_crop():
    frame = np.random.default_rng(1).random((20, 30, 3)).astype(np.float32)
    img, places = boxes_picture(frame, [(2, 3, 12, 20)], MOSAIC_PAD)
    assert places == [(0, 0)] and np.array_equal(img, frame[2:12, 3:20])


def test_strokes_go_back_to_the_box_they_are_anchored_in():
    boxes = [(0, 0, 20, 20), (30, 40, 50, 70)]
    shape, places = pack(boxes, 80, 4)
    # one dab in the middle of each crop, one in the padding of the first
    centres = [(places[0][1] + 10, places[0][0] + 10), (places[1][1] + 15, places[1][0] + 10),
               (places[0][1] - 2, places[0][0] + 5)]
    s = StrokeSet(np.array(centres, np.float32), np.arange(4), 2.0, (0.5, 0.5, 0.5),
                  shape=shape)
    out = unpack_strokes_to_boxes(s, boxes, places, (60, 80))
    assert out.shape == (60, 80) and len(out) == 2  # the padding's dab is dropped
    np.testing.assert_allclose(anchors(out), [[10, 10], [55, 40]])


@pytest.mark.parametrize("name", ["haeberli", "pen-and-ink"])
def test_a_painting_of_the_mosaic_puts_strokes_in_every_box_and_only_there(name):
    from skimage import data

    frame = np.ascontiguousarray(data.astronaut()[::4, ::4], np.float32) / 255
    boxes = [(4, 4, 40, 50), (60, 70, 110, 120)]
    img, places = boxes_picture(frame, boxes, MOSAIC_PAD)
    s = registry.get_technique(name).paint(img, seed=1)
    out = unpack_strokes_to_boxes(s, boxes, places, frame.shape[:2])
    xy = anchors(out)
    inside = [(xy[:, 0] >= x0 - 0.5) & (xy[:, 0] < x1 - 0.5) & (xy[:, 1] >= y0 - 0.5) &
              (xy[:, 1] < y1 - 0.5) for y0, x0, y1, x1 in boxes]
    assert all(m.any() for m in inside) and (inside[0] | inside[1]).all()
