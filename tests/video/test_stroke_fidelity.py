"""Coherent AND faithful: after an occluder has passed, the carried painting shows the frame
again (stale share within the bar of per-frame painting's); stroke colours follow a lighting
change; carrying stays coherent (warping error well below per-frame's)."""

from __future__ import annotations

import numpy as np
import pytest
import skimage.data

from brushwork.metrics import coherence
from brushwork.metrics.fidelity import stale_mask
from brushwork.video import Motion, estimate_motion
from brushwork.video import temporal as tm

H, W, N = 96, 128, 22
GONE = 15  # first frame the occluder has left


def background(t: int) -> np.ndarray:
    """A real photo panned one pixel a frame (the astronaut's face and suit)."""
    img = skimage.data.astronaut()
    return np.ascontiguousarray(img[40:40 + H, 150 - t:150 - t + W], np.float32) / 255


def occluded_clip():
    """The background with a 40 x 40 crop of another photo (coffee) sliding across it from
    the left, in front, leaving on the right by frame GONE."""
    occ = np.ascontiguousarray(skimage.data.coffee()[100:140, 200:240], np.float32) / 255
    frames = []
    for t in range(N):
        f = background(t).copy()
        x = -40 + 12 * t
        a, b = max(x, 0), min(x + 40, W)
        if a < b:
            f[28:68, a:b] = occ[:, a - x:b - x]
        frames.append(f)
    assert np.array_equal(frames[GONE], background(GONE))  # really gone
    return frames


@pytest.fixture(scope="module")
def clip():
    frames = occluded_clip()
    return frames, [None] + [estimate_motion(a, b) for a, b in zip(frames, frames[1:])]


def run(stylizer, frames, motions):
    out = [stylizer.reset(frames[0])]
    return out + [stylizer.step(f, m) for f, m in zip(frames[1:], motions[1:])]


def stale_after(frames, out) -> float:
    return float(np.mean([stale_mask(o, s).mean() for o, s in zip(frames[GONE:], out[GONE:])]))


CASES = [(m, t) for m in ("hays-essa", "litwinowicz") for t in ("hertzmann", "litwinowicz",
                                                              "haeberli")]
CASES += [("paint-over", t) for t in ("litwinowicz", "haeberli", "hertzmann", "moments")]


@pytest.mark.parametrize("method, technique", CASES)
def test_after_an_occlusion_the_painting_shows_the_frame_again(clip, technique, method):
    frames, motions = clip
    per = run(tm.make_stylizer(technique, temporal="per-frame", seed=2), frames, motions)
    ours = run(tm.make_stylizer(technique, temporal=method, seed=2), frames, motions)
    s_per, s = stale_after(frames, per), stale_after(frames, ours)
    assert s <= max(1.5 * s_per, s_per + 0.02), (s, s_per)  # the bar
    e_per = coherence(frames, per, motions=motions).warping_error
    e = coherence(frames, ours, motions=motions).warping_error
    assert e < 0.6 * e_per, (e, e_per)  # and still coherent


def test_carried_hatching_keeps_its_tone_on_real_footage():
    """Pen and ink under hays-essa on carphone: the carried hatching shows the frame's tone
    within the bar of per-frame hatching (its lines judged on the half-size grid as wide as
    half a pixel there came out twice as dark, and the carried painting faded: 0.46 against
    0.22 per-frame)."""
    from brushwork.io.video import VideoReader
    from helpers import clip as data_clip

    with VideoReader(data_clip("carphone_pristine.mp4"), start=0, stop=16) as r:
        frames = [np.ascontiguousarray(f) for f in r]
    motions = [None] + [estimate_motion(a, b) for a, b in zip(frames, frames[1:])]
    share = {}
    for method in ("per-frame", "hays-essa"):
        out = run(tm.make_stylizer("pen-and-ink", temporal=method, seed=2), frames, motions)
        share[method] = float(np.mean([stale_mask(o, f).mean()
                                       for o, f in zip(out[8:], frames[8:])]))
    s_per = share["per-frame"]
    assert share["hays-essa"] <= max(1.5 * s_per, s_per + 0.02), share


def test_stroke_colours_follow_a_slow_lighting_change():
    """The scene darkens by 40 % over 16 frames: the painting darkens with it."""
    base = background(0)
    frames = [np.clip(base * np.float32(1.0 - 0.025 * t), 0, 1) for t in range(17)]
    motions = [None] + [estimate_motion(a, b) for a, b in zip(frames, frames[1:])]
    for technique in ("hertzmann", "litwinowicz"):
        out = run(tm.make_stylizer(technique, temporal="hays-essa", seed=2), frames, motions)
        for f, o in zip(frames[-3:], out[-3:]):
            assert abs(float(o.mean()) - float(f.mean())) < 0.04, technique
        assert float(out[-1].mean()) < float(out[0].mean()) - 0.1


def test_fresh_paintings_are_made_only_around_what_needs_them():
    from brushwork.video._stroke_video import paint_boxes as _boxes

    mask = np.zeros((100, 200), bool)
    assert _boxes(mask, 8) == []
    mask[10:20, 0:6] = True          # a strip coming in at the left border
    mask[50:60, 100:110] = True      # a hole in the middle
    mask[54:58, 112:114] = True      # close to it: merged once grown
    boxes = sorted(_boxes(mask, 8))
    assert boxes == [(2, 0, 28, 14), (42, 92, 68, 122)]
    assert all(mask[y0:y1, x0:x1].any() for y0, x0, y1, x1 in boxes)
    mask[:, :150] = True             # most of the frame: painted whole
    assert _boxes(mask, 8) == [(0, 0, 100, 200)]


def _merged_as_written(boxes, cost):
    """paint_boxes' merge rule, box by box in Python (what its kernel must give)."""
    boxes = [list(b) for b in boxes]

    def size(b):
        return (b[2] - b[0]) * (b[3] - b[1])

    merged = True
    while merged:
        merged = False
        out = []
        for b in boxes:
            for o in out:
                u = [min(o[0], b[0]), min(o[1], b[1]), max(o[2], b[2]), max(o[3], b[3])]
                if b[0] < o[2] and o[0] < b[2] and b[1] < o[3] and o[1] < b[3] and \
                        size(u) <= size(o) + size(b) + cost:
                    o[:] = u
                    merged = True
                    break
            else:
                out.append(b)
        boxes = out
    return boxes


@pytest.mark.parametrize("seed", range(6))
def test_the_boxes_merge_as_the_rule_says(seed):
    """paint_boxes' merging (a kernel: a frame's hundreds of specks) against the rule in
    Python: every box joins the first kept one it overlaps whose union costs no more than
    both plus the cost, in passes until none does."""
    from brushwork.video import _stroke_video_kernels as K

    rng = np.random.default_rng(seed)
    n = [0, 1, 40, 300, 300, 800][seed]
    y0, x0 = rng.integers(0, 140, n), rng.integers(0, 300, n)
    boxes = np.stack([y0, x0, y0 + rng.integers(1, 30, n), x0 + rng.integers(1, 30, n)],
                     axis=1).astype(np.int64)
    for cost in (0, 64, 1024):
        want = _merged_as_written(boxes.tolist(), cost)
        got = boxes.copy()
        assert got[:K.merge_boxes(got, cost)].tolist() == want
        if n >= 300:
            assert len(want) < n  # (some merged)


def test_fresh_paintings_keep_to_the_repaint_budget_most_needed_first():
    from brushwork.video._stroke_video import paint_boxes

    mask = np.zeros((200, 400), bool)
    mask[20:42, 20:42] = True         # a small blob
    mask[100:160, 200:300] = True     # a large one
    assert paint_boxes(mask, 4, budget=1.0) == [(16, 16, 46, 46), (96, 196, 164, 304)]
    boxes = paint_boxes(mask, 4, budget=0.05)
    area = sum((y1 - y0) * (x1 - x0) for y0, x0, y1, x1 in boxes)
    assert area <= 0.05 * mask.size   # within the budget: a tile of the large blob first
    assert boxes == [(96, 196, 159, 259)]
    urgent = np.zeros_like(mask)
    urgent[20:42, 20:42] = True       # a hole outranks stale paint
    boxes = paint_boxes(mask, 4, budget=0.05, urgent=urgent)
    assert boxes[0] == (16, 16, 46, 46) and (96, 196, 159, 259) not in boxes  # waits
    assert sum((y1 - y0) * (x1 - x0) for y0, x0, y1, x1 in boxes) <= 0.05 * mask.size


def test_stale_paint_a_fresh_painting_shows_no_better_rests_before_it_is_judged_again():
    """Where a fresh painting of the frame shows a stale place no better than the carried
    paint, the place calls for no fresh painting for the next ``_REST`` frames (then it is
    judged again); where the fresh painting was better, the carried strokes are replaced and
    nothing rests."""
    from brushwork.video import _carried

    frame = background(0)
    st = tm.make_stylizer("hertzmann", temporal="hays-essa", seed=2)
    st.reset(frame)
    pop = st.population
    asked, real = [], pop._fresh

    def fresh(frame, seed, where, urgent):  # the fresh painting never better than the paint
        out = real(frame, seed, where, urgent)
        asked.append(where.copy())
        return out[0], np.full_like(out[1], 1.0), out[2]

    pop._fresh = fresh
    still = Motion.zero(H, W)
    for _ in range(_carried._REST + 2):
        pop.err_ref = np.zeros_like(pop.err_ref)  # every place far from the frame is stale
        st.step(frame, still)
    first = asked[0]
    assert first.mean() > 0.01  # the stale places asked for a fresh painting ...
    rested = asked[1:_carried._REST + 1]  # ... which showed them no better: they rest
    assert len(rested) >= 2 and not any((later & first).any() for later in rested)
    assert (asked[_carried._REST + 1] & first).mean() > 0.5 * first.mean()  # judged again
