"""Stroke temporal methods: litwinowicz (Litwinowicz 1997) and hays-essa (Hays & Essa 2004), on
synthetic motion (no codec) and on a short piece of real footage."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import skimage.data
from scipy.spatial import cKDTree

from brushwork import registry
from brushwork.io.images import read_image
from brushwork.io.video import VideoWriter
from brushwork.metrics import coherence
from brushwork.video import Motion, estimate_motion
from brushwork.video import temporal as tm
from brushwork.video._stroke_video import fill_in, thin_out
from brushwork.video.driver import render_video
from brushwork.video.jobs import load_state, save_state

METHODS = ["litwinowicz", "hays-essa"]
H, W = 72, 96


def textured(h=H, w=W, shift=0, dy=0) -> np.ndarray:
    """A crop of a real photo, content moved *shift* pixels right and *dy* down."""
    img = skimage.data.astronaut()[80 - dy:80 - dy + h, 200 - shift:200 - shift + w]
    return np.ascontiguousarray(img, dtype=np.float32) / 255


def run(stylizer, frames, motions):
    out = [stylizer.reset(frames[0])]
    out += [stylizer.step(f, m) for f, m in zip(frames[1:], motions[1:])]
    return out


def make(method, technique="litwinowicz", first_index=0, **options):
    return tm.make_stylizer(technique, temporal=method, options=options or None, seed=3,
                            first_index=first_index)


# ---------------------------------------------------------------- registry

def test_hays_essa_is_the_default_for_stroke_techniques():
    assert tm.default_temporal("strokes") == "hays-essa"
    assert tm.default_temporal("image") == "flow-blend"
    methods = tm.temporal_methods()
    assert methods["hays-essa"].rank > methods["litwinowicz"].rank > methods["flow-blend"].rank
    assert methods["litwinowicz"].kinds == ("strokes",)


# ---------------------------------------------------------------- synthetic motion

@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("estimated", [False, True])
def test_stroke_centres_follow_the_content(method, estimated):
    frames = [textured(shift=2 * t) for t in range(7)]
    exact = Motion.translation(H, W, 2.0, 0.0)
    motions = [None] + [estimate_motion(a, b) if estimated else exact
                        for a, b in zip(frames, frames[1:])]
    s = make(method)
    s.reset(frames[0])
    ids0, c0 = s.centres()
    for f, m in zip(frames[1:], motions[1:]):
        s.step(f, m)
    ids, c = s.centres()
    common, i0, i1 = np.intersect1d(ids0, ids, return_indices=True)
    assert len(common) > 0.6 * len(ids0)  # most strokes survive a slow pan
    inner = (c0[i0, 0] > 4) & (c0[i0, 0] < W - 20) & (c0[i0, 1] > 4) & (c0[i0, 1] < H - 4)
    err = np.hypot(*(c[i1] - c0[i0] - [12.0, 0.0]).T)[inner]
    assert err.mean() < (0.5 if estimated else 1e-3), err.mean()


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("technique", ["litwinowicz", "hertzmann"])
def test_a_static_clip_gives_no_change(method, technique):
    frame = textured()
    out = run(make(method, technique), [frame] * 4, [Motion.zero(H, W)] * 4)
    for a, b in zip(out, out[1:]):
        assert np.array_equal(a, b)


def _covered(s, region) -> float:
    from brushwork.strokes.render import rasterize

    return float((rasterize(s, brush_texture=False, alpha=True).alpha[region] > 0.5).mean())


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("technique", ["litwinowicz", "hertzmann"])
def test_births_fill_content_coming_in_from_a_border(method, technique):
    frames = [textured(shift=2 * t) for t in range(13)]
    s = make(method, technique)
    move = Motion.translation(H, W, 2.0, 0.0)
    s.reset(frames[0])
    strip, interior = (slice(None), slice(0, 18)), (slice(None), slice(30, W))
    before = _covered(s.strokes(), interior)
    for f in frames[1:]:
        s.step(f, move)
    opaque = s.strokes().replace(opacity=1.0)  # hays-essa: the youngest still fade in
    assert _covered(opaque, strip) >= min(0.95, before - 0.05)  # 24 px of new content
    if technique == "litwinowicz":  # centres as dense there as elsewhere
        _, c = s.centres()
        if method == "hays-essa":  # the coarse layer (the finer ones follow edges)
            c = c[s.population.cols["layer"][s.population.cols["fade"] < 0] == 0]
        dens = [np.count_nonzero((c[:, 0] >= a) & (c[:, 0] < b)) / (b - a) for a, b in
                ((0, 18), (30, W))]
        assert 0.8 < dens[0] / dens[1] < 1.25


def _zoom(scale: float) -> Motion:
    """Content shrinking towards the centre by *scale* per frame."""
    y, x = np.mgrid[:H, :W].astype(np.float32)
    c = np.array([(W - 1) / 2, (H - 1) / 2], np.float32)
    p = np.stack([x, y], axis=-1) - c
    return Motion.from_flows((scale - 1) * p, (1 / scale - 1) * p)


@pytest.mark.parametrize("method", METHODS)
def test_deaths_keep_the_density_bounded(method):
    s = make(method)
    frame = textured()
    s.reset(frame)
    ids0 = s.centres()[0]
    zoom = _zoom(0.95)
    for _ in range(20):
        s.step(frame, zoom)
    ids, c = s.centres()
    spacing = s.params.spacing
    if method == "hays-essa":  # layer 0 (the painter's spacing) everywhere
        c = c[s.population.cols["layer"][s.population.cols["fade"] < 0] == 0]
    d = cKDTree(c).query(c, k=2)[0][:, 1]
    assert d.min() >= 0.5 * spacing - 1e-3  # min_distance
    # The first frame's content shrank to 0.13 of its area: without deaths as many strokes
    # there; with them at most the densest packing at min_distance (4.6 per spacing^2).
    old = np.isin(ids, ids0)
    assert old.sum() < 0.6 * len(ids0)
    assert len(ids) < 1.5 * len(ids0)  # new content came in at the borders, as dense as usual


def test_thin_out_and_fill_in_keep_their_distances():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 60, (400, 2))
    keep = thin_out(xy, 3.0, rng)
    kept = xy[keep]
    assert cKDTree(kept).query(kept, k=2)[0][:, 1].min() >= 3.0
    lonely = cKDTree(xy).query(xy, k=2)[0][:, 1] >= 3.0
    assert keep[lonely].all() and keep.sum() > 100  # only strokes too close to another die
    new = fill_in(kept, (61, 61), 4.5, 3.0, rng, passes=50)
    both = np.concatenate([kept, new])
    assert len(new) and cKDTree(both).query(both, k=2)[0][:, 1].min() >= 3.0 - 1e-4
    from brushwork.video._stroke_video import big_triangles

    more = big_triangles(both, (61, 61), 4.5)  # what is left is refused for the distance
    if len(more):
        cent = more.mean(axis=1)
        assert (cKDTree(both).query(cent)[0] < 3.0).all()


def test_hays_essa_fades_strokes_in_and_out():
    s = make("hays-essa")
    frame = textured()
    s.reset(frame)
    assert np.all(s.strokes().opacity == 1)  # the first frame is fully painted
    ids0 = set(s.centres()[0].tolist())
    zoom, fades = _zoom(0.95), s.options.fade_frames
    s.step(frame, zoom)
    st = s.strokes()
    alive = set(s.centres()[0].tolist())
    dying = np.array([i in ids0 and i not in alive for i in st.id.tolist()])
    assert dying.any()  # killed by density, still painted...
    assert np.allclose(st.opacity[dying], (fades - 1) / fades)  # ...fading out
    s2 = make("hays-essa")
    s2.reset(textured())
    move = Motion.translation(H, W, 2.0, 0.0)
    s2.step(textured(shift=2), move)
    st = s2.strokes()
    new = st.id >= s2.population.next_id - 1000
    new &= ~np.isin(st.id, list(ids0))
    assert new.any() and np.allclose(st.opacity[new], 1 / fades)  # born: fading in


def test_hays_essa_smooths_orientation_over_time():
    yy, xx = np.mgrid[:H, :W]
    vertical = np.repeat((0.5 + 0.4 * np.sin(xx / 3.0))[..., None], 3, axis=2).astype(np.float32)
    horizontal = np.ascontiguousarray(np.repeat((0.5 + 0.4 * np.sin(yy / 3.0))[..., None], 3,
                                                axis=2).astype(np.float32))
    s = make("hays-essa", layers=1)
    s.reset(vertical)
    ids, _ = s.centres()
    theta0 = s.population.cols["theta"].copy()
    s.step(horizontal, Motion.zero(H, W))
    theta1 = s.population.cols["theta"][np.isin(s.population.cols["id"], ids)]
    change = np.abs(np.mod(theta1 - theta0[:len(theta1)] + np.pi / 2, np.pi) - np.pi / 2)
    # the target turned by 90 degrees; a frame moves 1 - 0.6 of the way
    assert np.median(change) == pytest.approx(0.4 * np.pi / 2, abs=0.1)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("technique", ["litwinowicz", "hertzmann"])
def test_state_round_trip_continues_exactly(method, technique, tmp_path):
    frames = [textured(shift=2 * t) for t in range(6)]
    move = Motion.translation(H, W, 2.0, 0.0)
    whole = run(make(method, technique), frames, [move] * 6)
    first = make(method, technique)
    run(first, frames[:3], [move] * 3)
    save_state(tmp_path / "s.npz", {"stylizer": first.get_state()})
    again = make(method, technique, first_index=40)
    again.set_state(load_state(tmp_path / "s.npz")["stylizer"])
    for f, ref in zip(frames[3:], whole[3:]):
        assert np.array_equal(again.step(f, move), ref)


@pytest.mark.parametrize("method", METHODS)
def test_a_scene_cut_starts_the_painting_anew(method):
    frames = [textured(shift=2 * t) for t in range(4)]
    move = Motion.translation(H, W, 2.0, 0.0)
    s = make(method)
    run(s, frames, [move] * 4)
    other = np.ascontiguousarray(skimage.data.coffee()[100:100 + H, 200:200 + W], np.float32) / 255
    after_cut = s.reset(other)
    fresh = make(method, first_index=4).reset(other)
    assert np.array_equal(after_cut, fresh)  # nothing of the first shot is left


# ---------------------------------------------------------------- real footage

class Stop(Exception):
    pass


@pytest.fixture(scope="module")
def bbb(bunny_256_motion):
    """12 frames of Big Buck Bunny at 256 x 144 and the motion between them (conftest)."""
    return bunny_256_motion


@pytest.mark.parametrize("method", METHODS)
def test_warping_error_is_a_third_of_per_frame_painting(bbb, method):
    frames, motions = bbb
    tech = registry.get_technique("litwinowicz")
    per = run(tm.PerFrame(tech, tech.params(), seed=3), frames, motions)
    ours = run(make(method), frames, motions)
    e_per = coherence(frames, per, motions=motions)
    e = coherence(frames, ours, motions=motions)
    assert e.warping_error <= e_per.warping_error / 3, (e, e_per)
    assert e.shower_door < 0.35


@pytest.mark.parametrize("method", METHODS)
def test_a_killed_render_resumes_to_the_same_frames(bbb, tmp_path, method):
    src = tmp_path / "in.mp4"
    with VideoWriter(src, fps=25) as w:
        for f in bbb[0][:10]:
            w.write(np.ascontiguousarray(cv2.resize(f, (96, 56), interpolation=cv2.INTER_AREA)))
    kw = dict(temporal=method, driver={"chunk_frames": 4})
    for name in ("whole", "out"):
        (tmp_path / name).mkdir()
    render_video("litwinowicz", src, tmp_path / "whole" / "%03d.png", **kw)

    def stop(done, total, label):
        if done >= 6 and label != "finding cuts":  # frames, not the plan's cut pass
            raise Stop(f"stopped after frame {done}")

    out = tmp_path / "out" / "%03d.png"
    with pytest.raises(Stop, match=r"stopped after frame \d+"):
        render_video("litwinowicz", src, out, progress=stop, job_dir=tmp_path / "job", **kw)
    res = render_video("litwinowicz", src, out, resume=True, job_dir=tmp_path / "job", **kw)
    assert res.resumed_frames == 4 and res.frames == 10
    a = sorted((tmp_path / "whole").iterdir())
    b = sorted((tmp_path / "out").iterdir())
    assert len(a) == len(b) == 10
    for x, y in zip(a, b):
        assert np.array_equal(read_image(x), read_image(y))


@pytest.mark.parametrize("method", ["hays-essa", "litwinowicz", "paint-over"])
def test_a_blank_frame_without_strokes_is_carried_through(method):
    """Pen and ink draws no line on white paper: a set of no strokes goes through the flow
    (OpenCV's remap, which samples the flow at the control points, refuses an empty map)."""
    white = np.ones((H, W, 3), np.float32)
    assert not len(registry.get_technique("pen-and-ink").paint(white, seed=3))
    out = run(make(method, "pen-and-ink"), [white] * 3,
              [Motion.translation(H, W, 1.0, 0.0)] * 3)
    assert all(np.allclose(o, 1.0) for o in out)


@pytest.mark.parametrize("method", METHODS)
def test_fields_made_beside_the_births_paint_the_same_frames(monkeypatch, method):
    """The litwinowicz painter's methods make the new frame's fields in a worker thread
    while the births and deaths run (:func:`~brushwork.video.litwinowicz_video._beside`); in
    a process given one core they make them in turn.  The frames are the same."""
    from brushwork.video import _pipeline

    frames = [textured(shift=2 * t) for t in range(5)]
    motions = [None] + [Motion.translation(H, W, 2.0, 0.0)] * 4
    beside = run(make(method), frames, motions)
    monkeypatch.setattr(_pipeline, "overlapping", lambda: False)
    in_turn = run(make(method), frames, motions)
    assert all(np.array_equal(a, b) for a, b in zip(beside, in_turn))


def test_a_tiny_video_renders_under_a_carried_method(tmp_path):
    """16 x 16 frames: the driver's flow at half size would be 8 x 8, under what OpenCV's
    DIS takes (the render stopped with an internal error)."""
    src = tmp_path / "tiny.mp4"
    with VideoWriter(src, fps=24) as w:
        for t in range(5):
            w.write(textured(16, 16, shift=t))
    out = tmp_path / "out.mp4"
    res = render_video("litwinowicz", src, out, temporal="hays-essa", seed=1)
    assert res.frames == 5
    import av

    with av.open(str(out)) as c:
        assert (c.streams.video[0].width, c.streams.video[0].height) == (16, 16)
