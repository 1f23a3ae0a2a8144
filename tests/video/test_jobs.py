"""Resumable renders: a render killed part-way (SIGKILL, from a subprocess) and resumed equals
one that never stopped, frame for frame; changed inputs or parameters never reuse work.

Only lossless outputs (PNG frames) compare exactly.  FFmpeg's x264 here is not always
bit-repeatable from identical frames (2 of 24 renders of a 240 x 136 clip differed in one
chunk; once in CI a 160 x 96 one did too), so MP4 outputs compare decoded frame by frame within
the encoder's noise: frames not bit-identical lie in one chunk (a separate encode) and are at
least 40 dB PSNR from the uninterrupted render's (a wrong resumed state changes every frame
after the resume).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from brushwork.errors import InputError
from brushwork.io.images import read_image
from brushwork.io.video import VideoReader, VideoWriter
from brushwork.video.driver import render_video
from brushwork.video.jobs import Job, default_job_dir, input_fingerprint, load_state, save_state
from helpers import clip

BBB = clip("bigbuckbunny.mp4")
BIKES = clip("bikes.mp4")
BIN = Path(sys.executable).with_name("brushwork")


def finished(job: Path) -> list[dict]:
    """The job folder's records of finished chunks, in order."""
    return sorted((json.loads(p.read_text()) for p in job.glob("chunk-*.json")),
                  key=lambda r: r["index"])


def frames_of(path):
    with VideoReader(path) as r:
        return [f for f in r]


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    """A 60-frame 256 x 144 clip with audio (Big Buck Bunny) and a 40-frame 160 x 96 one with a
    cut at frame 20 (Big Buck Bunny, then bikes)."""
    d = tmp_path_factory.mktemp("clips")
    with VideoReader(BBB, stop=60) as r, VideoWriter(d / "a.mp4", fps=25, audio_from=r) as w:
        for f in r:
            w.write(cv2.resize(f, (256, 144), interpolation=cv2.INTER_AREA))
    with VideoWriter(d / "cut.mp4", fps=25) as w:
        for src in (BBB, BIKES):
            with VideoReader(src, stop=20) as r:
                for f in r:
                    w.write(cv2.resize(f, (160, 96), interpolation=cv2.INTER_AREA))
    return d / "a.mp4", d / "cut.mp4"


class Stop(Exception):
    pass


def stop_after(n):
    def progress(done, total, label):
        if done >= n and label != "finding cuts":  # frames, not the plan's pass
            raise Stop(f"stopped by the test after {n} frames")
    return progress


def assert_same_video(a, b, chunk_frames=7):
    """Frames of *a* and *b* equal: exactly for PNG frames, within x264's noise for MP4."""
    if a.is_file():
        fa, fb = frames_of(a), frames_of(b)
        assert len(fa) == len(fb)
        differ = [i for i, (x, y) in enumerate(zip(fa, fb)) if not np.array_equal(x, y)]
        assert len({i // chunk_frames for i in differ}) <= 1, f"frames {differ} differ"
        for i in differ:
            mse = float(np.mean((fa[i].astype(np.float64) - fb[i]) ** 2))
            assert mse <= 1e-4, f"frame {i}: {10 * np.log10(1 / mse):.1f} dB PSNR"
        return
    fa, fb = [read_image(p) for p in sorted(a.iterdir())], [read_image(p) for p in sorted(b.iterdir())]
    assert len(fa) == len(fb)
    for x, y in zip(fa, fb):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("temporal, output", [("flow-blend", "mp4"), ("per-frame", "mp4"),
                                              ("flow-blend", "frames")])
def test_interrupted_then_resumed_equals_uninterrupted(clips, tmp_path, temporal, output, caplog):
    _, cut = clips  # the cut at frame 20 falls inside a chunk's range: the detector's state
    if output == "frames":  # lossless output, any size: a 160 x 90 copy
        small = tmp_path / "small.mp4"
        with VideoReader(cut) as r, VideoWriter(small, fps=25) as w:
            for f in r:
                w.write(np.ascontiguousarray(f[3:93]))
        cut = small

    def target(name):
        if output == "mp4":
            return tmp_path / f"{name}.mp4"
        (tmp_path / name).mkdir()
        return tmp_path / name / "%03d.png"

    whole = target("whole")
    ref = render_video("abstraction", cut, whole, temporal=temporal, driver={"chunk_frames": 7})
    assert ref.resets == [0, 20]
    out, job = target("out"), tmp_path / "job"
    kw = dict(temporal=temporal, driver={"chunk_frames": 7}, job_dir=job)
    with pytest.raises(Stop, match="stopped by the test"):
        render_video("abstraction", cut, out, progress=stop_after(25), **kw)
    assert not (out.exists() if output == "mp4" else any(out.parent.iterdir()))
    chunks = finished(job)
    assert [(c["start"], c["stop"]) for c in chunks] == [(0, 7), (7, 14), (14, 20)]
    caplog.set_level("INFO", logger="brushwork")
    res = render_video("abstraction", cut, out, resume=True, **kw)
    assert res.resumed_frames == 20 and res.resets == [0, 20] and res.frames == 40
    assert "resuming after frame 19" in caplog.text
    assert_same_video(whole if output == "mp4" else whole.parent,
                      out if output == "mp4" else out.parent)
    assert not job.exists()


def test_a_changed_parameter_or_input_starts_over(clips, tmp_path, caplog):
    src, other = clips
    caplog.set_level("INFO", logger="brushwork")
    job = tmp_path / "job"
    kw = dict(driver={"chunk_frames": 5}, job_dir=job, stop=20)
    with pytest.raises(Stop, match="stopped by the test"):
        render_video("abstraction", src, tmp_path / "o.mp4", progress=stop_after(12), **kw)
    res = render_video("abstraction", src, tmp_path / "o.mp4", params={"bins": 4}, resume=True,
                       **kw)
    assert res.resumed_frames == 0 and "params changed" in caplog.text
    render_video("abstraction", src, tmp_path / "ref.mp4", params={"bins": 4}, stop=20,
                 driver={"chunk_frames": 5})
    assert_same_video(tmp_path / "o.mp4", tmp_path / "ref.mp4", 5)

    copy = tmp_path / "copy.mp4"
    copy.write_bytes(src.read_bytes())
    with pytest.raises(Stop, match="stopped by the test"):
        render_video("abstraction", copy, tmp_path / "o.mp4", progress=stop_after(12), **kw)
    copy.write_bytes(other.read_bytes())  # another video at the same path
    caplog.clear()
    res = render_video("abstraction", copy, tmp_path / "o.mp4", resume=True, **kw)
    assert res.resumed_frames == 0 and "input changed" in caplog.text
    render_video("abstraction", other, tmp_path / "ref2.mp4", stop=20, driver={"chunk_frames": 5})
    assert_same_video(tmp_path / "o.mp4", tmp_path / "ref2.mp4", 5)


def test_without_resume_a_job_starts_over_and_says_so(clips, tmp_path, caplog):
    src, _ = clips
    caplog.set_level("INFO", logger="brushwork")
    kw = dict(driver={"chunk_frames": 5}, stop=15)
    with pytest.raises(Stop, match="stopped by the test"):
        render_video("dog", src, tmp_path / "o.mp4", progress=stop_after(11), **kw)
    assert default_job_dir(tmp_path / "o.mp4").exists()
    res = render_video("dog", src, tmp_path / "o.mp4", **kw)
    assert res.resumed_frames == 0 and "--resume was not given" in caplog.text
    assert not default_job_dir(tmp_path / "o.mp4").exists()


def test_kill_and_resume_from_the_command_line(clips, tmp_path):
    src, _ = clips
    exe = [str(BIN)] if BIN.exists() else [sys.executable, "-m", "brushwork.cli"]
    out, job = tmp_path / "out.mp4", tmp_path / "job"
    args = [*exe, "-q", "run", "abstraction", str(src), str(out), "--job-dir", str(job),
            "--chunk-frames", "6", "--flow-scale", "1"]
    proc = subprocess.Popen(args, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                if len(finished(job)) >= 2:
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.01)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the render finished before it could be killed"
    assert not out.exists()
    done = finished(job)
    assert 2 <= len(done) < 10
    r = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    whole = tmp_path / "whole.mp4"
    r = subprocess.run([*exe, "-q", "run", "abstraction", str(src), str(whole),
                        "--flow-scale", "1", "--chunk-frames", "6"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert_same_video(out, whole, 6)
    assert out.read_bytes() == whole.read_bytes()  # even byte for byte
    assert not job.exists()


def test_state_files_keep_arrays_and_values(tmp_path):
    rng = np.random.default_rng(0)
    state = {"a": rng.random((4, 5, 3), dtype=np.float32), "n": 3, "none": None,
             "nested": {"b": np.arange(6, dtype=np.uint8), "list": [1.5, np.int64(2), "x"]},
             "rng": rng.bit_generator.state}
    save_state(tmp_path / "s.npz", state)
    back = load_state(tmp_path / "s.npz")
    assert np.array_equal(back["a"], state["a"]) and back["a"].dtype == np.float32
    assert np.array_equal(back["nested"]["b"], state["nested"]["b"])
    assert back["nested"]["list"] == [1.5, 2, "x"] and back["n"] == 3 and back["none"] is None
    again = np.random.default_rng()
    again.bit_generator.state = back["rng"]
    assert again.random() == rng.random()
    with pytest.raises(TypeError, match="cannot be saved"):
        save_state(tmp_path / "t.npz", {"f": object()})


def test_job_folder_safety(tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "thesis.txt").write_text("precious")
    with pytest.raises(InputError, match="not a brushwork job"):
        Job.open(foreign, {"x": 1}, resume=True)
    assert (foreign / "thesis.txt").read_text() == "precious"
    with Job.open(tmp_path / "j", {"x": 1}, resume=False):
        with pytest.raises(InputError, match="another render is using it"):
            Job.open(tmp_path / "j", {"x": 1}, resume=True)
        with pytest.raises(InputError, match="another render is using it"):
            Job.attach(tmp_path / "j", {"x": 1})
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="it is a file"):
        Job.open(tmp_path / "file", {}, resume=False)


def test_input_fingerprint_sees_content_changes(tmp_path):
    class R:
        def __init__(self, path):
            self.path = path

    p = tmp_path / "big.bin"
    data = bytearray(os.urandom(6 << 20))
    p.write_bytes(data)
    a = input_fingerprint(R(p))
    st = p.stat()
    data[-10] ^= 1  # the last MiB is hashed
    p.write_bytes(data)
    os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert input_fingerprint(R(p)) != a


def test_a_failed_render_with_nothing_to_resume_leaves_no_job_folder(clips, tmp_path, caplog):
    src, _ = clips
    out = tmp_path / "o.mp4"
    with pytest.raises(Stop, match="stopped by the test"):
        render_video("dog", src, out, progress=stop_after(2), driver={"chunk_frames": 50},
                     stop=20)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no chunk done: nothing kept
    caplog.set_level("INFO", logger="brushwork")
    with pytest.raises(Stop, match="stopped by the test"):
        render_video("dog", src, out, progress=stop_after(7), driver={"chunk_frames": 5},
                     stop=20)
    assert default_job_dir(out).exists() and "--resume to continue" in caplog.text


def test_a_resume_removes_what_a_killed_assembly_left(clips, tmp_path):
    src, _ = clips
    out = tmp_path / "o.mp4"
    left = tmp_path / ".o.mp4.0123456789abcdef.tmp"
    left.write_bytes(b"half an mp4")
    keep = tmp_path / ".other.mp4.0123456789abcdef.tmp"  # another output's: not ours
    keep.write_bytes(b"x")
    render_video("dog", src, out, stop=6, resume=True)
    assert out.exists() and not left.exists() and keep.exists()
