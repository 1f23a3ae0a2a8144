"""Tests of brushwork.io.video and brushwork.io.sequences: real clips, audio carried over,
frame ranges, rotation, image sequences, bad files, atomic writes."""

from __future__ import annotations

import hashlib
import os
from fractions import Fraction
from pathlib import Path

import av
import cv2
import numpy as np
import pytest
import skimage.data

from brushwork.errors import InputError, ParameterError
from brushwork.image import check_image
from brushwork.io.images import write_image
from brushwork.io.sequences import FrameStore, ImageSequenceReader, ImageSequenceWriter
from brushwork.io.video import (VideoReader, VideoWriter, is_video_file, open_reader,
                                open_writer, sniff_container)
from helpers import clip


BBB = clip("bigbuckbunny.mp4")  # 132 frames, 25 fps, 1280 x 720 H.264, 6-channel AAC


def small(frame, size=(320, 180)):
    return cv2.resize(frame, size, interpolation=cv2.INTER_AREA)


def probe(path, decode: bool = True) -> dict:
    """What PyAV itself finds in a file: per stream type, codec, frames decoded, duration."""
    out = {}
    with av.open(str(path)) as c:
        for s in c.streams:
            info = {"codec": s.codec_context.name, "time": float(s.duration * s.time_base)}
            if s.type == "video":
                info.update(rate=s.average_rate, size=(s.codec_context.width, s.codec_context.height))
            out[s.type] = info
    if decode:
        with av.open(str(path)) as c:
            out["video"]["decoded"] = sum(1 for _ in c.decode(video=0))
    return out


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def one_line_naming(exc: pytest.ExceptionInfo, path) -> None:
    msg = str(exc.value)
    assert "\n" not in msg and Path(path).name in msg


@pytest.fixture(scope="module")
def bbb_frames(bunny_320) -> tuple[np.ndarray, ...]:
    """Every frame of Big Buck Bunny, read by VideoReader and shrunk to 320 x 180 (conftest,
    with the same resize as `small`)."""
    return bunny_320


@pytest.fixture(scope="module")
def keyed(tmp_path_factory) -> Path:
    """An MKV of 60 textured frames, a keyframe every 10, with PCM audio (not MP4-copyable)."""
    path = tmp_path_factory.mktemp("keyed") / "keyed.mkv"
    base = skimage.data.chelsea()[:64, :96]
    with av.open(str(path), "w") as c:
        v = c.add_stream("libx264", rate=25, options={"g": "10", "crf": "12"})
        v.width, v.height, v.pix_fmt = 96, 64, "yuv420p"
        a = c.add_stream("pcm_s16le", rate=44100, layout="stereo")
        for i in range(60):
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(np.roll(base, i, axis=1)))
            frame.pts = i
            c.mux(v.encode(frame))
            tone = (8000 * np.sin(np.arange(1764) * (i + 1) / 50)).astype(np.int16)
            sound = av.AudioFrame.from_ndarray(np.repeat(tone, 2)[None], format="s16",
                                               layout="stereo")
            sound.sample_rate, sound.pts = 44100, i * 1764
            c.mux(a.encode(sound))
        c.mux(v.encode(None))
        c.mux(a.encode(None))
    return path


# --- reading -------------------------------------------------------------------------------


def test_real_clip_has_the_files_frame_count_and_rate(bbb_frames):
    with VideoReader(BBB) as r:
        assert r.fps == 25 and isinstance(r.fps, Fraction)
        assert r.frame_count == 132 and r.time_base == Fraction(1, 12800)
        assert r.size == (1280, 720) and r.shape == (720, 1280, 3)
        assert r.rotation == 0 and r.has_audio and r.duration == pytest.approx(5.28)
        first = next(iter(r))
    assert len(bbb_frames) == 132 == probe(BBB)["video"]["decoded"]
    assert first.dtype == np.float32 and first.flags.c_contiguous and first.shape == (720, 1280, 3)
    assert check_image(first) is first  # a contract image as it is
    with av.open(str(BBB)) as c:  # untagged HD: BT.709, 8 bits divided by 255
        ref = next(c.decode(video=0)).to_ndarray(format="rgb24", src_colorspace="itu709")
    assert np.array_equal(first, ref.astype(np.float32) / np.float32(255))


def test_stylized_copy_keeps_frames_rate_and_audio(bbb_frames, tmp_path):
    out = tmp_path / "inverted.mp4"
    with VideoReader(BBB) as r, VideoWriter(out, fps=r.fps, audio_from=r, source=r) as w:
        for frame in bbb_frames:  # what iterating r gives, already shrunk
            w.write(1.0 - frame)
        assert not out.exists()  # nothing at the final path until close
        assert w.has_audio
    got, src = probe(out), probe(BBB, decode=False)
    assert got["video"]["decoded"] == 132 and got["video"]["rate"] == 25
    assert got["video"]["codec"] == "h264" and got["video"]["size"] == (320, 180)
    assert got["audio"]["codec"] == "aac"
    assert abs(got["audio"]["time"] - src["audio"]["time"]) < 1 / 25
    assert abs(got["video"]["time"] - src["video"]["time"]) < 1 / 25
    with VideoReader(out, start=60, stop=61) as r:  # colours survive the round trip
        assert np.abs(next(iter(r)) - (1.0 - bbb_frames[60])).mean() < 0.02
    assert list(tmp_path.iterdir()) == [out]  # no temporary file left


def test_frame_range(bbb_frames, tmp_path):
    with VideoReader(BBB, start=40, stop=50) as r:
        assert r.frame_count == 10 and r.time_range() == (1.6, 2.0)
        part = [small(f) for f in r]
        out = tmp_path / "part.mp4"
        with VideoWriter(out, fps=r.fps, audio_from=r) as w:
            for f in part:
                w.write(f)
    assert len(part) == 10 and all(np.array_equal(a, b) for a, b in zip(part, bbb_frames[40:50]))
    assert abs(probe(out)["audio"]["time"] - 0.4) < 1 / 25
    with VideoReader(BBB, start=130) as r:
        assert r.frame_count == 2 and len(list(r)) == 2
    with pytest.raises(InputError, match="past the end"):
        VideoReader(BBB, start=132)
    with pytest.raises(ParameterError, match="empty frame range"):
        VideoReader(BBB, start=5, stop=5)
    with pytest.raises(ParameterError, match="start"):
        VideoReader(BBB, start=-1)


def test_frame_range_by_seeking_to_keyframes(keyed):
    with VideoReader(keyed) as r:
        assert r.frame_count is None and r.fps == 25  # Matroska does not count frames
        frames = list(r)
    assert len(frames) == 60
    for start in (7, 23, 40, 59):
        with VideoReader(keyed, start=start, stop=start + 5) as r:
            got = list(r)
        assert len(got) == min(5, 60 - start)
        assert all(np.array_equal(a, b) for a, b in zip(got, frames[start:start + 5]))


def test_audio_that_mp4_cannot_carry_is_reencoded_to_aac(keyed, tmp_path):
    out = tmp_path / "out.mp4"
    with VideoReader(keyed) as r, VideoWriter(out, fps=r.fps, audio_from=keyed) as w:
        for f in r:
            w.write(f)
    got = probe(out)
    assert got["audio"]["codec"] == "aac" and got["video"]["decoded"] == 60
    assert abs(got["audio"]["time"] - 60 / 25) < 1 / 25


def test_audio_from_a_sound_file_or_from_a_silent_video(tmp_path):
    wav = tmp_path / "voice.wav"
    with av.open(str(wav), "w") as c:
        a = c.add_stream("pcm_s16le", rate=22050, layout="mono")
        sound = av.AudioFrame.from_ndarray(np.zeros((1, 22050), np.int16), format="s16",
                                           layout="mono")
        sound.sample_rate, sound.pts = 22050, 0
        c.mux(a.encode(sound))
        c.mux(a.encode(None))
    frame = np.zeros((16, 16, 3), np.float32)
    with VideoWriter(tmp_path / "talk.mp4", fps=25, audio_from=wav) as w:
        for _ in range(25):
            w.write(frame)
    assert abs(probe(tmp_path / "talk.mp4")["audio"]["time"] - 1.0) < 1 / 25
    with VideoWriter(tmp_path / "mute.mp4", fps=25) as w2:
        w2.write(frame)
    with VideoWriter(tmp_path / "silent.mp4", fps=25, audio_from=tmp_path / "mute.mp4") as w3:
        w3.write(frame)
    assert w.has_audio and not w3.has_audio and "audio" not in probe(tmp_path / "silent.mp4")


def test_rotation_is_applied_like_exif(tmp_path):
    path = tmp_path / "phone.mp4"
    img = np.zeros((32, 64, 3), np.uint8)
    img[:8, :8] = 255  # a white mark at the top left of the stored picture
    with av.open(str(path), "w") as c:
        s = c.add_stream("libx264", rate=25)
        s.width, s.height, s.pix_fmt = 64, 32, "yuv420p"
        s.set_display_rotation(90)  # counter-clockwise, FFmpeg's display matrix
        for i in range(3):
            frame = av.VideoFrame.from_ndarray(img)
            frame.pts = i
            c.mux(s.encode(frame))
        c.mux(s.encode(None))
    with VideoReader(path) as r:
        assert r.rotation == 270 and r.size == (32, 64) and r.shape == (64, 32, 3)
        frame = next(iter(r))
    assert frame.shape == (64, 32, 3)
    assert frame[60:, :4].min() > 0.9 and frame[:8, :].max() < 0.1  # mark now at bottom left


@pytest.mark.parametrize("size", [(33, 21), (321, 241), (320, 241), (321, 240)])
def test_odd_sizes_decode_at_their_exact_size(tmp_path, size):
    """PyAV and OpenCV's own decoder both see the input's size (4:4:4 for odd sizes)."""
    w, h = size
    img = np.ascontiguousarray(skimage.data.astronaut()[:h, :w].astype(np.float32) / 255)
    out = tmp_path / "odd.mp4"
    with VideoWriter(out, fps=Fraction(30000, 1001), crf=0) as w_:
        for _ in range(3):
            w_.write(img)
        w_.write(img[..., 0])  # gray frames become RGB
    with VideoReader(out) as r:
        assert r.size == (w, h) and r.fps == Fraction(30000, 1001) and r.frame_count == 4
        frames = list(r)
    assert np.abs(frames[0] - img).mean() < 0.02
    cap = cv2.VideoCapture(str(out))
    ok, bgr = cap.read()
    cap.release()
    assert ok and bgr.shape == (h, w, 3)
    assert np.abs(bgr[..., ::-1] / 255.0 - img).mean() < 0.03


_ENCODE_ON = """
import hashlib, os, sys
import numpy as np
os.sched_setaffinity(0, {int(c) for c in sys.argv[1].split(",")})
from brushwork.io.video import VideoReader, VideoWriter
with VideoReader(sys.argv[2], stop=12) as r, VideoWriter(sys.argv[3], fps=25) as w:
    for f in r:
        w.write(f)
print(hashlib.sha256(open(sys.argv[3], "rb").read()).hexdigest())
"""


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs two cores to compare")
def test_the_same_frames_make_the_same_file_on_one_core_or_two(tmp_path):
    """x264 left to itself takes as many threads as the process has cores, and its output
    depends on the count: a cluster node would encode other frames than this machine."""
    import subprocess
    import sys

    src = tmp_path / "src.mp4"
    with VideoReader(BBB, start=40, stop=52) as r, VideoWriter(src, fps=25, crf=10) as w:
        for f in r:
            w.write(small(f, (256, 144)))
    cores = sorted(os.sched_getaffinity(0))
    digests = [subprocess.run([sys.executable, "-c", _ENCODE_ON, which, str(src),
                               str(tmp_path / f"out{i}.mp4")], capture_output=True, text=True,
                              check=True).stdout for i, which in
               enumerate([str(cores[0]), f"{cores[0]},{cores[1]}"])]
    assert digests[0] == digests[1]


def test_is_video_file_sniffs_content(tmp_path, keyed):
    fake = tmp_path / "fake.mp4"
    fake.write_text("not a video\n" * 50)
    photo = write_image(tmp_path / "clip.mp4.png", np.zeros((4, 4), np.float32))
    assert is_video_file(BBB) and is_video_file(keyed) and sniff_container(BBB) == "mov"
    assert sniff_container(keyed) == "matroska"
    for path in (fake, photo, tmp_path, tmp_path / "missing.mp4"):
        assert not is_video_file(path)


# --- bad inputs ----------------------------------------------------------------------------


def audio_only(path: Path) -> Path:
    with av.open(str(path), "w") as c:
        a = c.add_stream("aac", rate=48000, layout="mono")
        for i in range(5):
            sound = av.AudioFrame.from_ndarray(np.zeros((1, 1024), np.float32), format="fltp",
                                               layout="mono")
            sound.sample_rate, sound.pts = 48000, i * 1024
            c.mux(a.encode(sound))
        c.mux(a.encode(None))
    return path


@pytest.mark.parametrize("kind, match", [
    ("truncated", "truncated MP4"), ("no-index", "corrupt or unreadable"), ("empty", "empty file"),
    ("text", "not a video file"), ("audio", "no video stream \\(audio only\\)"),
    ("missing", "no such file"), ("folder", "is a folder"),
    ("no-frames", "the video stream has no frames")])
def test_bad_inputs_fail_with_one_line(tmp_path, kind, match):
    path = tmp_path / "in.mp4"
    if kind == "truncated":  # cut inside the frame data
        path.write_bytes(BBB.read_bytes()[:400_000])
    elif kind == "no-index":  # cut cleanly between boxes, before the index
        data = BBB.read_bytes()
        path.write_bytes(data[:data.index(b"moov") - 4])
    elif kind == "empty":
        path.touch()
    elif kind == "text":
        path.write_text("hello\n" * 100)
    elif kind == "audio":
        audio_only(tmp_path / "in.m4a").rename(path)
    elif kind == "folder":
        path.mkdir()
    elif kind == "no-frames":  # a Y4M header and nothing after it
        path.write_bytes(b"YUV4MPEG2 W64 H48 F25:1 Ip A1:1 C420jpeg\n")
    before = digest(path) if path.is_file() else None
    with pytest.raises(InputError, match=match) as exc:
        VideoReader(path)
    one_line_naming(exc, path)
    assert before is None or digest(path) == before


def test_truncated_or_corrupt_data_is_found(tmp_path):
    good = tmp_path / "good.mp4"  # our files have the index first, so they open when cut
    with VideoReader(BBB, stop=40) as r, VideoWriter(good, fps=25, preset="ultrafast") as w:
        for f in r:
            w.write(small(f, (160, 90)))
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(InputError, match="truncated MP4/QuickTime file .*'mdat'") as exc:
        VideoReader(cut)
    one_line_naming(exc, cut)
    broken = tmp_path / "broken.mp4"  # the index is whole, but the frames are garbage
    data = bytearray(good.read_bytes())
    mdat = data.index(b"mdat")
    data[mdat + 2000:] = bytes(len(data) - mdat - 2000)
    broken.write_bytes(data)
    with pytest.raises(InputError, match="corrupt or truncated video data at frame") as exc:
        with VideoReader(broken) as r:
            for _ in r:
                pass
    one_line_naming(exc, broken)


def test_writer_refuses_to_overwrite_its_input(tmp_path):
    src = tmp_path / "in.mp4"
    src.write_bytes(BBB.read_bytes())
    before = digest(src)
    for kwargs in ({"source": src}, {"audio_from": src}, {"source": VideoReader(src)}):
        with pytest.raises(InputError, match="output path is the input") as exc:
            VideoWriter(src, fps=25, **kwargs)
        one_line_naming(exc, src)
    assert digest(src) == before and sorted(p.name for p in tmp_path.iterdir()) == ["in.mp4"]


def test_writer_refuses_bad_paths_and_parameters(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        VideoWriter(tmp_path / "no" / "out.mp4", fps=25)
    with pytest.raises(InputError, match="unknown video extension"):
        VideoWriter(tmp_path / "out.avi", fps=25)
    with pytest.raises(ParameterError, match="crf"):
        VideoWriter(tmp_path / "out.mp4", fps=25, crf=60)
    with pytest.raises(ParameterError, match="fps"):
        VideoWriter(tmp_path / "out.mp4", fps=0)
    with pytest.raises(InputError, match="cannot copy the audio of .*no such file"):
        VideoWriter(tmp_path / "out.mp4", fps=25, audio_from=tmp_path / "gone.mp4")
    assert list(tmp_path.iterdir()) == []


def test_failed_write_leaves_no_file_and_keeps_the_old_one(tmp_path):
    out = tmp_path / "out.mp4"
    out.write_bytes(b"old")
    img = np.zeros((16, 16, 3), np.float32)
    with pytest.raises(InputError, match="is 8 x 8, the video is 16 x 16"):
        with VideoWriter(out, fps=25) as w:
            w.write(img)
            w.write(img[:8, :8])
    with pytest.raises(RuntimeError, match="stylizer failed"):
        with VideoWriter(out, fps=25) as w:
            w.write(img)
            raise RuntimeError("stylizer failed")
    with pytest.raises(InputError, match="no frames"):
        VideoWriter(out, fps=25).close()
    with pytest.raises(InputError, match="dtype uint8"):
        VideoWriter(out, fps=25).write(np.zeros((4, 4, 3), np.uint8))
    w = VideoWriter(out, fps=25)
    w.write(img)
    w.abort()
    assert out.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["out.mp4"]


# --- image sequences -----------------------------------------------------------------------


def test_image_sequence_round_trip(bbb_frames, tmp_path):
    frames = [small(f, (64, 36)) for f in bbb_frames[:12]]
    (tmp_path / "seq").mkdir()
    with open_writer(tmp_path / "seq" / "f%03d.png", fps=25) as w:
        assert isinstance(w, ImageSequenceWriter)
        for f in frames:
            w.write(f)
    names = sorted(p.name for p in (tmp_path / "seq").iterdir())
    assert names == [f"f{i:03d}.png" for i in range(12)]
    for source in (tmp_path / "seq", tmp_path / "seq" / "f%03d.png"):
        with open_reader(source, start=2, fps=12) as r:
            assert isinstance(r, ImageSequenceReader)
            assert r.frame_count == 10 and r.fps == 12 and r.size == (64, 36) and not r.has_audio
            got = list(r)
        q = [np.rint(f * 255) / 255 for f in frames[2:]]  # PNG holds 8 bits
        assert len(got) == 10 and all(np.array_equal(a, b) for a, b in zip(got, q))
    with pytest.raises(InputError, match="output path is the input"):
        with open_writer(tmp_path / "seq" / "f%03d.png", fps=25,
                         source=tmp_path / "seq") as w:
            w.write(frames[0])
    assert len(list((tmp_path / "seq").iterdir())) == 12


def test_folder_sequence_is_in_natural_order_and_checked(tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in (1, 2, 10):  # f10 after f2
        write_image(folder / f"f{i}.png", np.full((8, 8), i / 10, np.float32))
    (folder / "notes.txt").write_text("ignored")
    with ImageSequenceReader(folder) as r:
        got = [f[0, 0, 0] for f in r]
    assert got == pytest.approx([0.1, 0.2, 1.0], abs=1 / 255)
    write_image(folder / "f11.png", np.zeros((9, 8), np.float32))
    with pytest.raises(InputError, match="8 x 9 pixels in a sequence of 8 x 8") as exc:
        list(ImageSequenceReader(folder))
    one_line_naming(exc, "f11.png")
    with pytest.raises(InputError, match="frame 3 is missing"):
        ImageSequenceReader(folder / "f%d.png")
    with pytest.raises(InputError, match="not a folder or a frame pattern"):
        ImageSequenceReader(tmp_path / "empty")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no image files"):
        ImageSequenceReader(tmp_path / "empty")


def test_frame_store_gives_frames_back_exactly(tmp_path):
    store = FrameStore(dir=tmp_path)
    eight = np.rint(np.random.default_rng(0).random((6, 7, 3)) * 255).astype(np.float32) / 255
    fine = np.random.default_rng(1).random((6, 7, 3)).astype(np.float32)
    store.append(eight)
    store.append(fine, extra=np.ones((6, 7), bool))
    assert np.array_equal(store.frame(0), eight) and np.array_equal(store.frame(-1), fine)
    sizes = [(store.folder / f"00000{i}.frame.npy").stat().st_size - 128 for i in (0, 1)]
    assert sizes == [6 * 7 * 3, 4 * 6 * 7 * 3]  # uint8 when exact, else float32
    assert store.array(1, "extra").all() and store.array(0, "extra") is None
    with pytest.raises(IndexError, match="frame 2 out of range for 2 frames"):
        store.frame(2)
    store.close()
    assert not store.folder.exists() and store.closed
