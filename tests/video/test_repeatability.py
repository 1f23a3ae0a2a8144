"""The same request gives the same MP4, byte for byte: twice in a row and twice at once, for
every temporal method, at any size (the seed defaults to 0 for video; see
brushwork.video.driver's Repeatability)."""

from __future__ import annotations

import hashlib
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import cv2
import pytest

import brushwork
from brushwork.io.video import VideoReader, VideoWriter
from brushwork.request import RenderRequest
from brushwork.video.driver import render
from brushwork.video.temporal import temporal_methods
from helpers import clip

SPECS = {"image": "abstraction:toon", "strokes": "litwinowicz", "video": "video-toon"}


def _spec(method, kind: str) -> str:
    """The technique a method is tried with: the kind's usual one, or, for a method made for
    some techniques only (watercolor's texture-advection), the first of those."""
    usual = brushwork.get_technique(SPECS[kind].split(":")[0])
    if method.applies_to(usual):
        return SPECS[kind]
    return next(n for n, t in sorted(brushwork.techniques().items())
                if t.kind == kind and method.applies_to(t))


CASES = [(name, _spec(m, kind)) for name, m in sorted(temporal_methods().items())
         for kind in m.kinds
         if any(t.kind == kind and m.applies_to(t) for t in brushwork.techniques().values())]


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    path = tmp_path_factory.mktemp("clips") / "in.mp4"
    with VideoReader(clip("bigbuckbunny.mp4"), start=40, stop=48) as r, \
            VideoWriter(path, fps=r.fps, audio_from=r) as w:
        for f in r:
            w.write(cv2.resize(f, (128, 80), interpolation=cv2.INTER_AREA))
    return path


def _render(spec: str, temporal: str, src: str, out: str) -> str:
    request = RenderRequest.build(spec, video={"temporal": temporal,
                                               "driver": {"chunk_frames": 3}})
    render(request, src, out)
    with open(out, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def test_every_case_is_covered():
    assert {name for name, _ in CASES} == set(temporal_methods())


@pytest.mark.parametrize("temporal, spec", CASES)
def test_the_same_request_gives_the_same_bytes(source, tmp_path, temporal, spec):
    first = _render(spec, temporal, str(source), str(tmp_path / "a.mp4"))
    assert _render(spec, temporal, str(source), str(tmp_path / "b.mp4")) == first


def test_two_renders_at_once_give_the_same_bytes(source, tmp_path):
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        digests = list(pool.map(_render, ["litwinowicz", "litwinowicz"],
                                ["hays-essa", "hays-essa"], [str(source)] * 2,
                                [str(tmp_path / "x.mp4"), str(tmp_path / "y.mp4")]))
    assert digests[0] == digests[1]
    assert _render("litwinowicz", "hays-essa", str(source), str(tmp_path / "z.mp4")) == digests[0]



def test_every_method_gives_the_same_bytes_twice_at_once(source, tmp_path):
    """Each case rendered by two processes at the same time gives one file."""
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        futures = [[pool.submit(_render, spec, temporal, str(source), str(tmp_path / f"{k}{c}.mp4"))
                    for c in "ab"] for k, (temporal, spec) in enumerate(CASES)]
        digests = [[f.result() for f in pair] for pair in futures]
    differ = [f"{t} ({s})" for (t, s), (a, b) in zip(CASES, digests) if a != b]
    assert not differ, f"two renders at once differ: {differ}"


_RENDERS_IN_TURN = """
import hashlib, sys
from brushwork.request import RenderRequest
from brushwork.video.driver import render
request = RenderRequest.build("litwinowicz", video={"temporal": "per-frame",
                                                    "driver": {"chunk_frames": 3}})
for k in range(4):
    out = f"{sys.argv[2]}/{k}.mp4"
    render(request, sys.argv[1], out)
    print(hashlib.sha256(open(out, "rb").read()).hexdigest())
"""


def test_renders_in_turn_in_a_one_thread_process_give_the_same_bytes_at_odd_sizes(tmp_path):
    """One process, one thread (the driver's stages in turn, as a one-core batch worker runs
    them): the encoder then runs where the renders' arrays come and go, and libx264 reads
    memory it has not written; at 161 x 121 two of four files differed before the writer
    filled the encoder's allocations (brushwork.io._heap)."""
    import os
    import subprocess
    import sys

    src = tmp_path / "in.mp4"
    with VideoReader(clip("bigbuckbunny.mp4"), start=40, stop=46) as r, \
            VideoWriter(src, fps=r.fps) as w:
        for f in r:
            w.write(cv2.resize(f, (161, 121), interpolation=cv2.INTER_AREA))
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _RENDERS_IN_TURN, str(src), str(tmp_path)],
                          capture_output=True, text=True, env=env, check=True)
    digests = done.stdout.split()
    assert len(digests) == 4 and len(set(digests)) == 1, digests
