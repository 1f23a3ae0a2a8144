"""The video driver on real clips: frame count, frame rate and audio kept, one reset per cut,
image sequences in and out, no partial output, the input untouched."""

from __future__ import annotations

import hashlib

import av
import cv2
import numpy as np
import pytest

from brushwork.errors import InputError, ParameterError, UnknownTechniqueError
from brushwork.io.images import write_image
from brushwork.io.video import VideoReader, VideoWriter
from brushwork.video.driver import DriverParams, render_video
from brushwork.video.temporal import PerFrame, frame_seed
from helpers import clip

BBB = clip("bigbuckbunny.mp4")      # 132 frames, 25 fps, 1280 x 720, AAC
BIKES = clip("bikes.mp4")           # 250 frames, 25 fps, 640 x 272, cuts at 30, 76, ...


def small_copy(src, dst, size=(160, 90), start=None, stop=None, audio=True):
    """*src* resized, as H.264 with its audio (of the range)."""
    with VideoReader(src, start=start, stop=stop) as r, \
            VideoWriter(dst, fps=r.fps, audio_from=r if audio else None, crf=12) as w:
        for f in r:
            w.write(cv2.resize(f, size, interpolation=cv2.INTER_AREA))
    return dst


def streams(path) -> dict:
    out = {}
    with av.open(str(path)) as c:
        for s in c.streams:
            out[s.type] = float(s.duration * s.time_base)
        out["frames"] = sum(1 for _ in c.decode(video=0))
    return out


def frames_of(path):
    with VideoReader(path) as r:
        return [f for f in r]


@pytest.fixture(scope="module")
def bunny(tmp_path_factory):
    """The whole Big Buck Bunny clip at 160 x 90 with its audio."""
    return small_copy(BBB, tmp_path_factory.mktemp("clips") / "bunny.mp4")


@pytest.fixture(scope="module")
def joined(tmp_path_factory):
    """24 frames of Big Buck Bunny, then 24 of bikes (no cut inside either part)."""
    path = tmp_path_factory.mktemp("clips") / "joined.mp4"
    with VideoWriter(path, fps=25, crf=12) as w:
        for src in (BBB, BIKES):
            with VideoReader(src, stop=24) as r:
                for f in r:
                    w.write(cv2.resize(f, (160, 90), interpolation=cv2.INTER_AREA))
    return path


class Counting(PerFrame):
    """A per-frame stylizer that records where it was reset."""

    uses_motion = True

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.resets, self.frames = [], 0

    def reset(self, frame):
        self.resets.append(self.frames)
        self.frames += 1
        return frame

    def step(self, frame, motion):
        assert motion.shape == frame.shape[:2]
        self.frames += 1
        return frame


def digest(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_frame_count_fps_and_audio_of_the_range(bunny, tmp_path):
    out = tmp_path / "out.mp4"
    before = digest(bunny)
    seen = []

    def progress(done, total, label):
        assert not out.exists()  # nothing at the output path until the render is complete
        seen.append((done, total, label))

    res = render_video("abstraction", bunny, out, start=20, stop=60, progress=progress,
                       driver={"chunk_frames": 16})
    got, src = streams(out), streams(bunny)
    assert res.frames == got["frames"] == 40 and res.fps == 25
    assert abs(got["video"] - 40 / 25) < 1e-6
    assert abs(got["audio"] - 40 / 25) <= 1 / 25       # the range's audio, within one frame
    assert src["frames"] == 132 and digest(bunny) == before  # the input is untouched
    assert seen[-1][:2] == (40, 40) and "fps" in seen[-1][2] and "left" in seen[-1][2]
    frames = [d for d, _, label in seen if label != "finding cuts"]
    assert frames == list(range(1, 41))
    assert [d for d, _, label in seen if label == "finding cuts"] == list(range(1, 41))
    assert seen.index((40, 40, "finding cuts")) < len(seen) - 40  # the plan's pass comes first
    assert res.resets == [0] and res.temporal == "flow-blend"
    assert not any(p.name.endswith("brushwork-job") for p in tmp_path.iterdir())
    assert set(res.timings) >= {"decode", "flow", "stylize", "encode", "assemble"}


def test_whole_clip_keeps_its_audio_duration(bunny, tmp_path):
    out = tmp_path / "whole.mp4"
    res = render_video("dog", bunny, out, temporal="per-frame")
    got, src = streams(out), streams(bunny)
    assert res.frames == got["frames"] == src["frames"] == 132
    assert abs(got["video"] - src["video"]) < 1e-6
    assert abs(got["audio"] - src["audio"]) <= 1 / 25


def test_two_clips_joined_reset_exactly_once_at_the_joint(joined, tmp_path):
    stylizer = Counting(None, None)
    res = render_video("abstraction", joined, tmp_path / "o.mp4", temporal=stylizer,
                       driver={"chunk_frames": 10})
    assert stylizer.resets == [0, 24] and stylizer.frames == 48
    assert res.resets == [0, 24]
    assert len(frames_of(tmp_path / "o.mp4")) == 48


def test_output_equals_the_stylizer_frames_up_to_the_codec(bunny, tmp_path):
    out = tmp_path / "o.mp4"
    render_video("abstraction", bunny, out, temporal="per-frame", stop=12, crf=0)
    src = frames_of(bunny)[:12]
    from brushwork import stylize

    for got, frame in zip(frames_of(out), src):
        want = stylize(frame, "abstraction")
        assert np.abs(got - want).mean() < 0.01  # yuv420p chroma subsampling aside


def test_image_sequences_in_and_out(bunny, tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for i, f in enumerate(frames_of(bunny)[:10]):
        write_image(folder / f"f{i}.png", f)
    res = render_video("dog", folder, tmp_path / "o.mp4", temporal="per-frame", fps=10)
    assert res.frames == 10 and res.fps == 10
    assert streams(tmp_path / "o.mp4") == {"video": 1.0, "frames": 10}
    out = tmp_path / "seq"
    out.mkdir()
    res = render_video("dog", bunny, out / "%03d.png", stop=7, temporal="per-frame")
    assert sorted(p.name for p in out.iterdir()) == [f"{i:03d}.png" for i in range(7)]


def test_stochastic_seeds_follow_the_input_frame_index(bunny, tmp_path):
    seeds = []

    class Recorder(PerFrame):
        def _run(self, frame):
            seeds.append(frame_seed(self.seed, self.index))
            self.index += 1
            return frame

    render_video("dog", bunny, tmp_path / "o.mp4", start=5, stop=9, seed=11,
                 temporal=Recorder(None, None, seed=11, first_index=5))
    assert seeds == [frame_seed(11, i) for i in range(5, 9)]


def test_bad_inputs_fail_before_any_work(bunny, tmp_path):
    out = tmp_path / "o.mp4"
    text = tmp_path / "text.mp4"
    text.write_text("not a video\n")
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(bunny.read_bytes()[: bunny.stat().st_size // 2])
    cases = [
        (dict(input=text), InputError, "not a video file"),
        (dict(input=cut), InputError, "truncated"),
        (dict(input=tmp_path / "nope.mp4"), InputError, "no such file"),
        (dict(output=tmp_path / "o.gif"), InputError, "unknown video extension"),
        (dict(output=bunny), InputError, "output path is the input"),
        (dict(start=500), InputError, "past the end"),
        (dict(technique="abstractoin"), UnknownTechniqueError, "did you mean"),
        (dict(temporal="flow-blnd"), ParameterError, "did you mean"),
        (dict(params={"bins": 100}), ParameterError, "bins"),
        (dict(temporal_params={"alpha": 2}), ParameterError, "alpha"),
        (dict(crf=60), ParameterError, "crf"),
        (dict(preset="quick"), ParameterError, "preset"),
        (dict(driver={"flow_scale": 0}), ParameterError, "flow_scale"),
    ]
    for change, error, match in cases:
        kw = dict(technique="abstraction", input=bunny, output=out) | change
        with pytest.raises(error, match=match):
            render_video(kw.pop("technique"), kw.pop("input"), kw.pop("output"), **kw)
        assert not out.exists()
        assert not any(p.name.endswith("brushwork-job") for p in tmp_path.iterdir()), change


def test_no_flow_is_estimated_for_a_stylizer_that_does_not_use_it(bunny, tmp_path):
    seen = []

    class NoMotion(Counting):
        uses_motion = False

        def step(self, frame, motion):
            seen.append(motion)
            return frame

    res = render_video("dog", bunny, tmp_path / "o.mp4", stop=8, temporal=NoMotion(None, None))
    assert seen == [None] * 7 and res.timings["flow"] == 0.0
    res = render_video("dog", bunny, tmp_path / "o.mp4", stop=8, temporal="per-frame")
    assert res.timings["flow"] == 0.0
    res = render_video("dog", bunny, tmp_path / "o.mp4", stop=8, temporal="flow-blend")
    assert res.timings["flow"] > 0.0


def test_driver_params_are_declared_once():
    for info in DriverParams.describe():
        assert info.description.endswith(".") and info.bounded


def test_an_odd_sized_video_comes_out_at_its_size_and_measures(bunny, tmp_path):
    """321 x 241 in, 321 x 241 out (PyAV and OpenCV), and `coherence` takes the pair."""
    odd = tmp_path / "odd.mp4"
    with VideoReader(bunny, stop=8) as r, VideoWriter(odd, fps=r.fps, crf=12) as w:
        for f in r:
            w.write(cv2.resize(f, (321, 241), interpolation=cv2.INTER_AREA))
    out = tmp_path / "o.mp4"
    render_video("abstraction", odd, out, driver={"chunk_frames": 3})
    with VideoReader(out) as r:
        assert r.size == (321, 241) and r.frame_count == 8
    cap = cv2.VideoCapture(str(out))
    ok, bgr = cap.read()
    cap.release()
    assert ok and bgr.shape == (241, 321, 3)
    from brushwork.cli.main import main

    assert main(["-q", "coherence", str(odd), str(out), "--json"]) == 0


def test_the_picture_limit_applies_to_video_frames_before_decoding(bunny, tmp_path,
                                                                    monkeypatch):
    from helpers import run_cli

    monkeypatch.setenv("BRUSHWORK_MAX_PIXELS", str(160 * 90 - 1))
    with pytest.raises(InputError, match=r"frames of 160 x 90 = 0.0 MP are over the limit"):
        VideoReader(bunny)
    r = run_cli("run", "dog", bunny, tmp_path / "o.mp4")
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and "over the limit" in r.err
    assert not any(tmp_path.iterdir())  # no output, no job folder
    monkeypatch.setenv("BRUSHWORK_MAX_PIXELS", str(160 * 90))
    with VideoReader(bunny) as v:
        assert v.size == (160, 90)


def test_the_driver_buffers_fewer_frames_when_they_are_big(monkeypatch):
    from brushwork.video.driver import buffer_depths

    assert buffer_depths((640, 360)) == (3, 4)
    assert buffer_depths((10_000, 10_000)) == (1, 1)  # 100 MP: one frame each way
    monkeypatch.setenv("BRUSHWORK_MEMORY_BUDGET", str(4 * 640 * 360 * 30))
    ahead, behind = buffer_depths((640, 360))
    assert (ahead, behind) == (2, 4)
    monkeypatch.setenv("BRUSHWORK_MEMORY_BUDGET", "lots")
    with pytest.raises(InputError, match="BRUSHWORK_MEMORY_BUDGET='lots' is not a number"):
        buffer_depths((640, 360))
