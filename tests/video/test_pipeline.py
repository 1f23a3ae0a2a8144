"""The driver's stage threads: a process given one thread runs the stages in turn, with the
same frames, and starts no thread of its own."""

from __future__ import annotations

import threading

import cv2
import numpy as np
import pytest

from brushwork.io.video import VideoReader, VideoWriter
from brushwork.video._pipeline import BackgroundWriter, Prefetch, overlapping
from brushwork.video.driver import render_video
from helpers import clip


def _stage_threads() -> set[str]:
    return {t.name for t in threading.enumerate() if t.name.startswith("brushwork-")}


@pytest.fixture
def frames():
    with VideoReader(clip("bigbuckbunny.mp4"), start=40, stop=48) as r:
        return [cv2.resize(f, (96, 54), interpolation=cv2.INTER_AREA) for f in r]


def _difference(a, b):
    return np.float32(np.abs(a - b).mean())


@pytest.mark.parametrize("threads, overlap", [("1", False), ("2", True), ("", True)])
def test_one_thread_means_no_overlap(monkeypatch, threads, overlap):
    monkeypatch.setenv("NUMBA_NUM_THREADS", threads)
    assert overlapping() is overlap


def test_prefetch_gives_the_same_frames_and_motions_with_and_without_its_thread(monkeypatch,
                                                                                frames):
    runs = {}
    for threads in ("1", "2"):
        monkeypatch.setenv("NUMBA_NUM_THREADS", threads)
        timings = {"decode": 0.0, "flow": 0.0}
        source = Prefetch(iter(frames), None, _difference, starts={5}, timings=timings)
        threaded = "brushwork-frames" in _stage_threads()
        try:
            runs[threads] = (threaded, list(source))
        finally:
            source.close()
    (one, items1), (two, items2) = runs["1"], runs["2"]
    assert not one and two
    assert len(items1) == len(items2) == len(frames)
    for (f1, m1), (f2, m2), f in zip(items1, items2, frames):
        assert f1 is f and f2 is f
        assert m1 == m2
    # no motion into a shot's first frame (0, and 5 here)
    assert [m is None for _, m in items1] == [i in (0, 5) for i in range(len(frames))]


class _ListWriter:
    def __init__(self):
        self.frames, self.closed, self.thread = [], False, None

    def write(self, frame):  # an encoder: it has used the frame when it returns
        self.thread = threading.current_thread().name
        self.frames.append(frame.copy())

    def close(self):
        self.closed = True


def test_the_writer_encodes_on_the_calling_thread_when_the_process_has_one(monkeypatch,
                                                                           frames):
    for threads, inline in (("1", True), ("2", False)):
        monkeypatch.setenv("NUMBA_NUM_THREADS", threads)
        sink = _ListWriter()
        w = BackgroundWriter(sink, {"encode": 0.0})
        buffer = np.zeros_like(frames[0])
        for f in frames:
            buffer[...] = f  # the caller reuses its array
            w.write(buffer)
        w.close()
        assert sink.closed
        assert (sink.thread == threading.current_thread().name) is inline
        assert all(np.array_equal(a, b) for a, b in zip(sink.frames, frames))


def _one_and_two_threads(monkeypatch, frames, tmp_path, spec, **options):
    """The bytes of the PNG frames of *spec* rendered with one thread and with two."""
    src = tmp_path / "in.mp4"
    with VideoWriter(src, fps=25, crf=8) as w:
        for f in frames:
            w.write(f)
    outs = {}
    for threads in ("1", "2"):
        monkeypatch.setenv("NUMBA_NUM_THREADS", threads)
        out = tmp_path / f"out{threads}"
        out.mkdir()
        render_video(spec, src, out / "%03d.png", **options)
        outs[threads] = [p.read_bytes() for p in sorted(out.glob("*.png"))]
    return outs["1"], outs["2"]


def test_a_one_thread_render_gives_the_frames_of_a_threaded_one(monkeypatch, frames, tmp_path):
    one, two = _one_and_two_threads(monkeypatch, frames, tmp_path, "abstraction:toon", seed=0)
    assert len(one) == len(frames) and one == two


def _job():
    """What a render job sees: its thread and whether the kernels run serially there."""
    from brushwork import jit

    return threading.current_thread().name, getattr(jit._THREAD, "serial", False)


@pytest.mark.parametrize("threads, defer, beside", [("2", True, True), ("2", False, False),
                                                    ("1", True, False)])
def test_a_render_beside_runs_on_the_worker_with_serial_kernels(monkeypatch, threads, defer,
                                                                beside):
    from concurrent.futures import Future

    from brushwork.video._pipeline import render_beside

    monkeypatch.setenv("NUMBA_NUM_THREADS", threads)
    out = render_beside(_job, defer=defer)
    assert isinstance(out, Future) is beside
    name, serial = out.result() if beside else out
    assert (name == "brushwork-render_0") is beside
    assert serial  # serial kernels wherever it ran: the same bits either way
    from brushwork import jit

    assert not getattr(jit._THREAD, "serial", False)  # the caller's kernels are its own


def test_the_writer_waits_for_a_frame_rendered_beside(monkeypatch, frames):
    from brushwork.video._pipeline import beside

    monkeypatch.setenv("NUMBA_NUM_THREADS", "2")
    sink = _ListWriter()
    w = BackgroundWriter(sink, {"encode": 0.0}, depth=2)
    for f in frames:
        w.write(beside(f.copy))
    w.close()
    assert len(sink.frames) == len(frames)
    assert all(np.array_equal(a, b) for a, b in zip(sink.frames, frames))


STROKE_CASES = [("haeberli", "hays-essa"), ("litwinowicz", "hays-essa"),
                ("pen-and-ink", "litwinowicz"), ("hertzmann", "paint-over"),
                ("moments", "paint-over")]


@pytest.mark.parametrize("spec, temporal", STROKE_CASES)
def test_a_stroke_render_beside_gives_the_frames_of_one_in_turn(monkeypatch, frames, tmp_path,
                                                                spec, temporal):
    """The stroke methods render each frame beside the next frame's work (with two threads)
    or after it (with one): the same frames (carried Haeberli strokes; Litwinowicz's own
    population with its fades' base coat; ink; paint-over's layers and its generic path)."""
    one, two = _one_and_two_threads(monkeypatch, frames[:6], tmp_path, spec,
                                    temporal=temporal, seed=3)
    assert len(one) == 6 and one == two


BUSY_POOL = """
import threading, numpy as np
import brushwork
from brushwork import jit
from brushwork.jit import parallel_kernel, prange
from brushwork.video._stroke_video import render_technique
from brushwork.video.litwinowicz_video import _paint_frame
from skimage import data

@parallel_kernel
def busy(a, out):
    for i in prange(a.shape[0]):
        s = 0.0
        for j in range(a.shape[1]):
            s += np.sin(a[i, j])
        out[i] = s

img = brushwork.as_float32(data.astronaut()[100:164, 150:246])
jobs = []
for name in sorted(brushwork.techniques()):
    t = brushwork.get_technique(name)
    if t.kind != "strokes":
        continue
    for extra in ({}, {"paint_texture": True}):
        p = t.params.from_call(None, extra)
        s = t.paint(img, p, seed=1)
        jobs.append((name, lambda t=t, p=p, s=s: render_technique(t, p, s, img, 1)))
lit = brushwork.get_technique("litwinowicz")
p = lit.params.from_call(None, {"curved": True})
s = lit.paint(img, p, seed=1)
jobs.append(("litwinowicz-video", lambda: _paint_frame(s, s.select(np.arange(0, len(s), 2)),
                                                        img, 2.0, None, p, 1)))
for _, job in jobs:  # every kernel compiled before the pool gets busy
    with jit.serial_kernels():
        job()
a, out = np.ones((64, 20000)), np.zeros(64)
busy(a, out)
stop = threading.Event()

def keep_busy():
    while not stop.is_set():
        busy(a, out)

hammer = threading.Thread(target=keep_busy)
hammer.start()
try:
    for name, job in jobs:
        for _ in range(3):
            with jit.serial_kernels():
                job()
finally:
    stop.set()
    hammer.join()
print("rendered", len(jobs))
"""


def test_every_stroke_render_runs_beside_a_busy_pool_without_a_parallel_kernel(tmp_path):
    """A render beside runs no parallel kernel, so that the stylizer's may run meanwhile
    (numba's workqueue pool aborts the process when two threads enter it): every built-in
    stroke technique's renderer, with paint texture too, and the Litwinowicz population's
    frames (curved strokes, the base coat), rendered with serial kernels while another
    thread keeps the pool busy.  A parallel kernel left in a render path aborts the
    process."""
    import subprocess
    import sys

    script = tmp_path / "busy.py"
    script.write_text(BUSY_POOL)
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "rendered" in r.stdout


def test_only_the_projects_own_renderers_render_beside():
    import brushwork
    from brushwork.video._stroke_video import beside_safe

    strokes = [t for t in brushwork.techniques().values() if t.kind == "strokes"]
    assert len(strokes) >= 8 and all(beside_safe(t) for t in strokes)

    class Plugin:  # a technique registered elsewhere: its renderer may launch parallel kernels
        render = staticmethod(lambda strokes, params, *, seed, source: None)

    Plugin.render.__module__ = "someones_plugin"
    assert not beside_safe(Plugin())
