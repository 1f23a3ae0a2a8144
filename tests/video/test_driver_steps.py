"""The driver in public steps: plan -> render_shot -> assemble.  Shots rendered alone, out of
order, and two at once in two processes give the frames of the sequential render."""

from __future__ import annotations

import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import cv2
import numpy as np
import pytest

from brushwork.errors import InputError, ParameterError
from brushwork.io.images import read_image
from brushwork.io.video import VideoReader, VideoWriter
from brushwork.request import RenderRequest
from brushwork.video.driver import assemble, plan, render, render_shot
from brushwork.video.jobs import Job
from helpers import clip


@pytest.fixture(scope="module")
def three_shots(tmp_path_factory):
    """27 frames at 96 x 54: Big Buck Bunny, bikes, Big Buck Bunny again (9 frames each)."""
    path = tmp_path_factory.mktemp("clips") / "three.mp4"
    with VideoWriter(path, fps=25, crf=10) as w:
        for name, start in (("bigbuckbunny.mp4", 40), ("bikes.mp4", 0), ("bigbuckbunny.mp4", 100)):
            with VideoReader(clip(name), start=start, stop=start + 9) as r:
                for f in r:
                    w.write(cv2.resize(f, (96, 54), interpolation=cv2.INTER_AREA))
    return path


REQUEST = dict(video={"temporal": "flow-blend", "driver": {"chunk_frames": 4},
                      "cuts": {"min_shot_length": 4}})


def frames(folder):
    return [read_image(p) for p in sorted(folder.iterdir())]


def target(tmp_path, name):
    (tmp_path / name).mkdir()
    return tmp_path / name / "%03d.png"


@pytest.fixture(scope="module")
def sequential(three_shots, tmp_path_factory):
    out = tmp_path_factory.mktemp("seq")
    res = render(RenderRequest.build("abstraction:toon", **REQUEST), three_shots,
                 out / "%03d.png")
    assert res.resets == [0, 9, 18] and res.frames == 27
    return frames(out)


def test_the_plan_finds_every_cut_and_cuts_shots_into_chunks(three_shots, tmp_path):
    p = plan(RenderRequest.build("abstraction:toon", **REQUEST), three_shots,
             target(tmp_path, "o"), job_dir=tmp_path / "job")
    assert p.cuts == (9, 18) and p.frames == 27 and p.fps == 25
    assert [(s.start, s.stop) for s in p.shots] == [(0, 9), (9, 18), (18, 27)]
    assert [c[1:] for c in p.shots[1].chunks] == [(9, 13), (13, 17), (17, 18)]
    assert [c[0] for s in p.shots for c in s.chunks] == list(range(9))
    assert pickle.loads(pickle.dumps(p)) == p  # it can be sent to another process
    with pytest.raises(InputError, match=r"shots 0, 1, 2 of 3 not rendered yet"):
        assemble(p)
    with pytest.raises(ParameterError, match=r"shot must be in 0\.\.2"):
        render_shot(p, 3)


def test_shots_rendered_out_of_order_equal_the_sequential_render(three_shots, sequential,
                                                                 tmp_path):
    out = target(tmp_path, "o")
    p = plan(RenderRequest.build("abstraction:toon", **REQUEST), three_shots, out,
             job_dir=tmp_path / "job")
    for shot in (2, 0):
        files = render_shot(p, shot)
        assert len(files) == len(p.shots[shot].chunks)
    with pytest.raises(InputError, match=r"shot 1 of 3 not rendered yet"):
        assemble(p)
    render_shot(p, 1)
    assert render_shot(p, 1)  # a finished shot is not rendered again
    res = assemble(p)
    assert res.frames == 27 and res.resets == [0, 9, 18]
    got = frames(out.parent)
    assert len(got) == 27 and all(np.array_equal(a, b) for a, b in zip(got, sequential))
    assert not (tmp_path / "job").exists()


def _render_one(p, shot):
    return [str(f) for f in render_shot(p, shot)]


def test_two_processes_render_shots_at_once(three_shots, sequential, tmp_path):
    out = target(tmp_path, "o")
    p = plan(RenderRequest.build("abstraction:toon", **REQUEST), three_shots, out,
             job_dir=tmp_path / "job")
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        done = list(pool.map(_render_one, [p] * 3, [1, 2, 0]))
    assert [len(d) for d in done] == [3, 3, 3]
    assemble(p)
    got = frames(out.parent)
    assert all(np.array_equal(a, b) for a, b in zip(got, sequential)) and len(got) == 27


def test_one_shot_one_renderer_and_a_planned_job_is_not_replanned_under_it(three_shots,
                                                                          tmp_path):
    p = plan(RenderRequest.build("abstraction:toon", **REQUEST), three_shots,
             target(tmp_path, "o"), job_dir=tmp_path / "job")
    other = Job.attach(p.job_dir, p.identity, video=False)
    try:
        other.lock_shot(1)
        with pytest.raises(InputError, match="shot 1 .* another process is rendering it"):
            render_shot(p, 1)
        with pytest.raises(InputError, match="another render is using it"):
            plan(RenderRequest.build("abstraction:toon", **REQUEST), three_shots,
                 tmp_path / "o" / "%03d.png", job_dir=tmp_path / "job")
    finally:
        other.close()
    changed = RenderRequest.build("abstraction:toon", {"bins": 3}, **REQUEST)
    wrong = plan(changed, three_shots, tmp_path / "x.mp4", job_dir=tmp_path / "job2")
    with pytest.raises(InputError, match="holds no plan of this render"):
        render_shot(type(wrong)(**{**wrong.__dict__, "job_dir": p.job_dir}), 0)


@pytest.mark.parametrize("spec, temporal", [("litwinowicz", "hays-essa"),
                                            ("litwinowicz", "litwinowicz"),
                                            ("hertzmann", "paint-over"), ("dog", "per-frame")])
def test_every_temporal_method_renders_a_shot_alone_as_in_sequence(three_shots, tmp_path, spec,
                                                                   temporal):
    """A shot's stylizer is made for the shot: nothing of the shots before it leaks in."""
    request = RenderRequest.build(spec, seed=5, video={
        "temporal": temporal, "driver": {"chunk_frames": 4}, "cuts": {"min_shot_length": 4}})
    render(request, three_shots, target(tmp_path, "seq"))
    whole = frames(tmp_path / "seq")
    p = plan(request, three_shots, target(tmp_path, "o"), job_dir=tmp_path / "job")
    chunks = render_shot(p, 1)  # alone, before shot 0
    alone = [read_image(f) for c in chunks for f in sorted(c.iterdir())]
    assert len(alone) == 9
    assert all(np.array_equal(a, b) for a, b in zip(alone, whole[9:18]))


def test_per_shot_coherence_goes_into_the_report(three_shots, tmp_path):
    request = RenderRequest.build("abstraction:toon", **REQUEST)
    res = render(request, three_shots, target(tmp_path, "o"), coherence=True)
    shots = res.report()["shots"]
    assert [s["index"] for s in shots] == [0, 1, 2]
    for s in shots:
        c = s["coherence"]
        assert c["frames"] == 9 and c["cuts"] == [] and c["warping_error"] >= 0
        assert 0 <= c["stale_share"] <= 1 and "per_pair" not in c
    assert res.timings["coherence"] > 0
    assert "coherence" not in render(request, three_shots, target(tmp_path, "p")).shots()[0]


def test_debug_views_of_chosen_frames(three_shots, tmp_path):
    request = RenderRequest.build("litwinowicz", video={"temporal": "hays-essa"})
    render(request, three_shots, target(tmp_path, "o"), debug_dir=tmp_path / "dbg",
           debug_frames=[0, 5])
    names = sorted(p.name for p in (tmp_path / "dbg").iterdir())
    for t in (0, 5):
        assert f"{t:05d}-driver-stale.png" in names and f"{t:05d}-driver-frame.png" in names
    assert "00005-driver-motion.png" in names and "00005-driver-not-valid.png" in names
    assert "00000-driver-motion.png" not in names  # a shot's first frame has no motion
    assert any(n.startswith("00005-") and "driver" not in n for n in names)  # the painter's
    assert not any(n.startswith("00003-") for n in names)
    motion = read_image(tmp_path / "dbg" / "00005-driver-motion.png")
    assert motion.shape == (54, 96, 3) and motion.max() > 0.5
