"""The video driver: a technique over real footage, coherent, resumable, with its audio.

::

    reader -> scene cuts -> motion on the original frames -> stylizer.reset / step
           -> chunks in a job folder (atomic, with the state after each) -> output + audio

:func:`render_video` owns everything a stylizer must not do: reading and writing files, the
optical flow (estimated once per frame pair on the *original* frames), scene cuts (the
stylizer is reset at each), progress, and resume (:mod:`.jobs`).

Chunks
    Frames are written in chunks of ``chunk_frames`` frames, and a scene cut always starts a
    new chunk (a shot is the natural unit of work).  Each chunk is its own H.264 file (or a
    folder of PNGs for image-sequence outputs); the state after its last frame (the
    stylizer's, the previous original frame and the scene-cut detector's) is saved with it, so
    a render killed at any point and run again with ``resume=True`` continues after the last
    finished chunk and produces the same frames as one that never stopped.
Output
    Only when every frame is done is the output made: the chunks' H.264 packets are copied
    one after the other into one MP4/MOV (no re-encoding; each chunk starts with a keyframe)
    with the input's audio of the frame range interleaved (copied where MP4 carries its codec,
    else AAC), written to a hidden temporary file and renamed, so the output path never holds
    a partial file.  The frame count and frame rate are the input's range.  The job folder is
    removed afterwards.

Threads
    Decoding, scene cuts and motion run in a thread ahead of the stylizer, encoding in one
    behind it (:mod:`._pipeline`); the frames do not depend on it.  Motion at ``flow_scale``
    below 1 is estimated, masks included, on shrunk frames (:class:`._pipeline.CoarseMotion`).
Repeatability
    The frames a resumed render writes are bit for bit those of an uninterrupted one (the
    tests compare them as PNG frames).  After H.264 encoding they are equal exactly when the
    encoder is repeatable: FFmpeg's x264 here was for frame sizes that are multiples of 16
    (24 of 24 renders of a 256 x 144 clip gave one file) but not always otherwise (2 of 24
    renders of a 240 x 136 clip differed in one chunk from identical frames, as if x264 read
    uninitialized padding; also with one encoder thread).

Progress goes through :func:`brushwork.progress.report` (frames done / total, frames per
second and time left in the label); reports of the technique itself are muted.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..io.encoding import DEFAULT_CRF, DEFAULT_PRESET, X264_PRESETS
from ..params import Params, param
from .motion import FlowMethod
from .shots import SceneCutDetector, SceneCutParams
from .temporal import Stylizer, default_temporal, frame_seed, get_temporal

__all__ = ["DriverParams", "RenderResult", "render_video"]


log = logging.getLogger("brushwork")


class DriverParams(Params):
    """How the driver estimates motion and cuts work into chunks."""

    optical_flow: FlowMethod = param(
        "dis", "Optical flow on the original frames: DIS (medium preset), dis-fast (DIS's fast "
        "preset: about 3x faster, less coherent) or Farneback.")
    flow_scale: float = param(0.5, "Estimate the flow on frames resized by this factor (0.5 is "
                              "about 3x faster than 1).", gt=0.0, le=1.0)
    chunk_frames: int = param(100, "Frames per chunk of the job folder: a killed render "
                              "resumes after the last finished chunk.", ge=1, le=100_000,
                              unit="frames")


@dataclass
class RenderResult:
    """What :func:`render_video` did.

    Attributes
    ----------
    output : pathlib.Path
    frames : int
        Frames in the output (those of the input's range).
    fps : fractions.Fraction
        Frame rate of the output (the input's).
    temporal : str
        The temporal method used.
    resets : list of int
        Frames (counted from the range's start) where the stylizer was reset: 0 and each cut.
    resumed_frames : int
        Frames taken from the job folder instead of being rendered again.
    seconds : float
        Wall time of the call.
    timings : dict of str to float
        Busy seconds of each stage: decode, cuts and flow (one thread, ahead of the stylizer),
        stylize (the main thread), wait (the main thread waiting for frames: above 0, decoding
        or flow is the bottleneck), encode (a thread behind), state (saving chunks' states),
        assemble.  Stages overlap, so they add up to more than ``seconds``.
    """

    output: Path
    frames: int
    fps: Fraction
    temporal: str
    resets: list[int] = field(default_factory=list)
    resumed_frames: int = 0
    seconds: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)


def _technique(spec):
    from .. import registry

    if isinstance(spec, str):
        return registry.resolve(spec)
    if isinstance(spec, registry.Technique):
        return spec, None
    raise ParameterError(f"technique must be a name such as 'abstraction:toon' or a Technique, "
                         f"got {type(spec).__name__}")


def _output_kind(output, source) -> str:
    from ..io import images
    from ..io.sequences import is_sequence_pattern
    from ..io.video import check_video_output_path

    path = Path(os.fsdecode(output))
    if path.is_dir() or is_sequence_pattern(path):
        target = path / "00000.png" if path.is_dir() else path
        images.check_output_path(target, source=source)
        return "frames"
    check_video_output_path(path, source=source)
    return "video"


def _snapshot(det: SceneCutDetector) -> dict[str, Any]:
    """The detector's state before its next update, in constant time (lists only grow)."""
    return {"n_scores": len(det.scores), "n_cuts": len(det.cuts), "prev": det._prev,
            "shot_start": det._shot_start, "count": det._count, "det": det}


def _detector_state(snap: dict[str, Any]) -> dict[str, Any]:
    det = snap["det"]
    prev = snap["prev"]
    return {"scores": np.asarray(det.scores[:snap["n_scores"]], np.float64),
            "cuts": list(det.cuts[:snap["n_cuts"]]), "shot_start": snap["shot_start"],
            "count": snap["count"], "prev": None if prev is None else list(prev)}


def _restore_detector(det: SceneCutDetector, state: dict[str, Any]) -> None:
    det.scores = [float(x) for x in state["scores"]]
    det.cuts = [int(c) for c in state["cuts"]]
    det._shot_start, det._count = int(state["shot_start"]), int(state["count"])
    det._prev = None if state["prev"] is None else tuple(state["prev"])


def _eta(seconds: float) -> str:
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"
    return f"{s // 60}:{s % 60:02d}"


def render_video(technique, input, output, *, params=None, temporal=None, temporal_params=None,
                 seed: int | None = None, start: int | None = None, stop: int | None = None,
                 crf: int = DEFAULT_CRF, preset: str = DEFAULT_PRESET, fps=None, job_dir=None,
                 resume: bool = False, progress=None, driver=None, cuts=None) -> RenderResult:
    """Stylize a video (or image sequence) with a technique and a temporal method.

    Parameters
    ----------
    technique : str or Technique
        ``"name[:preset]"`` or a registered :class:`~brushwork.registry.Technique`.
    input : path
        A video file (any container PyAV reads, sniffed by content), a folder of frames or a
        frame pattern such as ``frames/%05d.png``.
    output : path
        ``.mp4``/``.m4v``/``.mov`` (H.264 with the input's audio), or an existing folder or a
        frame pattern (PNG frames).
    params : Params, mapping or None
        The technique's parameters (a mapping is layered over the preset).
    temporal : str or Stylizer, optional
        Temporal method name (default: the best coherent one for the technique's kind, see
        :func:`~brushwork.video.temporal.default_temporal`) or a ready stylizer object.
    temporal_params : Params, mapping or None
        The temporal method's parameters.
    seed : int, optional
        Base seed; frame *i* of the input uses ``frame_seed(seed, i)``.  None means 0.
    start, stop : int, optional
        Frame range of the input (0-based, *stop* excluded).
    crf, preset
        x264 constant rate factor (0-51) and speed preset of the output.
    fps : number, optional
        Frame rate of an image-sequence input (default 25).
    job_dir : path, optional
        The job folder (default: hidden next to the output, see
        :func:`~brushwork.video.jobs.default_job_dir`).
    resume : bool
        Continue a killed render of the same job (same input, parameters and settings).
    progress : callable, optional
        ``progress(done, total, label)``; also any callback installed with
        :func:`brushwork.progress.reporting` gets the driver's reports.
    driver : DriverParams or mapping, optional
        Flow method and scale, chunk length.
    cuts : SceneCutParams or mapping, optional
        Scene-cut detector settings.

    Returns
    -------
    RenderResult

    Raises
    ------
    InputError
        Unreadable input, unwritable output or job folder, a technique that gives no image.
    ParameterError
        Unknown technique, temporal method or bad parameter (all before any work).
    """
    from contextlib import nullcontext

    from .. import __version__
    from ..io.video import open_reader
    from ..progress import reporting
    from .jobs import Job, default_job_dir, input_fingerprint

    t_call = time.perf_counter()
    tech, preset_name = _technique(technique)
    p = params if isinstance(params, tech.params) else tech.resolve(preset_name, params)
    seed = 0 if seed is None else seed
    frame_seed(seed, 0)  # validates
    if isinstance(crf, bool) or not isinstance(crf, (int, np.integer)) or not 0 <= crf <= 51:
        raise ParameterError(f"crf must be an integer in 0..51, got {crf!r}")
    if preset not in X264_PRESETS:
        raise ParameterError(f"preset must be one of {', '.join(X264_PRESETS)}; got {preset!r}")
    dp = DriverParams.from_call(driver, {})
    cp = SceneCutParams.from_call(cuts, {})
    if isinstance(temporal, Stylizer) and not isinstance(temporal, str):
        method, opts, custom = None, None, temporal
        method_name = f"custom:{type(temporal).__qualname__}"
    else:
        method = get_temporal(temporal or default_temporal(tech.kind))
        if tech.kind not in method.kinds:
            raise ParameterError(f"temporal method '{method.name}' applies to "
                                 f"{'/'.join(method.kinds)} techniques; '{tech.name}' is a "
                                 f"{tech.kind} technique")
        opts = method.params.from_call(temporal_params, {})
        custom, method_name = None, method.name
    out_kind = _output_kind(output, input)
    out_path = Path(os.fsdecode(output))
    import av

    timings = dict.fromkeys(("decode", "cuts", "flow", "wait", "stylize", "encode", "state",
                             "assemble"), 0.0)
    reader = open_reader(input, start=start, stop=stop, fps=fps)
    try:
        range_start, video_fps, total = reader.start, reader.fps, reader.frame_count
        audio = _AudioSource(reader)
        identity = {
            "input": input_fingerprint(reader), "range": [reader.start, reader.stop],
            "fps": str(video_fps), "technique": tech.name, "params": p.model_dump(mode="json"),
            "temporal": method_name, "temporal_params": None if opts is None else
            opts.model_dump(mode="json"), "seed": seed, "driver": dp.model_dump(mode="json"),
            "cuts": cp.model_dump(mode="json"), "output": out_kind, "crf": int(crf),
            "preset": preset, "brushwork": __version__, "pyav": av.__version__}
        job = Job(job_dir if job_dir is not None else default_job_dir(out_path), identity,
                  resume=resume, video=out_kind == "video")
    except BaseException:
        reader.close()
        raise
    result = RenderResult(out_path, 0, video_fps, method_name, timings=timings)
    try:
        done = result.resumed_frames = job.frames_done
        if done:
            log.info("resuming after frame %d (%d frames done)", range_start + done - 1, done)
        state = job.state()
        if job.complete:
            reader.close()
        elif done:
            reader.close()
            reader = open_reader(input, start=range_start + done, stop=reader.stop, fps=fps)
        stylizer = custom if custom is not None else method.create(
            tech, p, opts, seed=seed, first_index=range_start + done)
        detector, prev = SceneCutDetector(cp), None
        if state is not None:
            stylizer.set_state(state["stylizer"])
            _restore_detector(detector, state["detector"])
            prev = state["prev_frame"]
        ctx = reporting(progress) if progress is not None else nullcontext()
        with ctx:
            if not job.complete:
                _frames(reader, job, stylizer, detector, prev, done, total, dp, tech, crf,
                        preset, timings)
            t = time.perf_counter()
            _assemble(job, out_path, out_kind, video_fps, audio, crf, preset)
            timings["assemble"] += time.perf_counter() - t
        result.frames = job.frames_done
        result.resets = [r for c in job.chunks for r in c["resets"]]
    except BaseException:
        job.close()
        if job.chunks:
            log.info("the finished frames are kept in %s: run the same command with --resume "
                     "to continue", job.folder)
        raise
    finally:
        reader.close()
    job.remove()
    result.seconds = time.perf_counter() - t_call
    return result


def _frames(reader, job, stylizer, detector, prev, done, total, dp, tech, crf, preset,
            timings) -> None:
    """The frame loop: cuts and motion (a thread ahead), stylizer, chunks (encoded behind)."""
    from ..progress import report, reporting
    from ._pipeline import BackgroundWriter, CoarseMotion, Prefetch

    motion_fn = CoarseMotion(dp.optical_flow, dp.flow_scale) \
        if getattr(stylizer, "uses_motion", True) else None
    source = Prefetch(reader, detector, prev, motion_fn, _snapshot, timings)
    writer, chunk_start, chunk_resets = None, done, []
    t0, t_frames, label = time.perf_counter(), 0, tech.name
    t = done
    try:
        for frame, snap, cut, motion in source:
            if writer is not None and (cut or t - chunk_start >= dp.chunk_frames):
                w, writer = writer, None
                _commit(job, w, chunk_start, t, stylizer, prev, snap, chunk_resets, timings)
                chunk_start, chunk_resets = t, []
            if writer is None:
                writer = BackgroundWriter(_chunk_writer(job, reader.fps, crf, preset), timings)
            tick = time.perf_counter()
            with reporting(None):  # the technique's own progress would hide the frames'
                if prev is None or cut:
                    chunk_resets.append(t)
                    out = stylizer.reset(frame)
                else:
                    out = stylizer.step(frame, motion)
            timings["stylize"] += time.perf_counter() - tick
            writer.write(out)
            prev, t, t_frames = frame, t + 1, t_frames + 1
            rate = t_frames / max(time.perf_counter() - t0, 1e-9)
            eta = f", {_eta((total - t) / rate)} left" if total else ""
            report(t, total or 0, f"{label} {rate:.1f} fps{eta}")
        if writer is not None:
            w, writer = writer, None
            _commit(job, w, chunk_start, t, stylizer, prev, _snapshot(detector), chunk_resets,
                    timings)
        job.mark_complete()
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    finally:
        source.close()


def _chunk_writer(job, fps, crf, preset):
    """A writer for the job's next chunk: an H.264 file, or a folder of PNG frames."""
    from ..io.video import open_writer

    return open_writer(job.chunk_target(len(job.chunks)), fps=fps, crf=crf, preset=preset)


def _commit(job, writer, start, stop, stylizer, prev, snap, resets, timings) -> None:
    try:
        writer.close()
    except BaseException:
        writer.abort()
        raise
    tick = time.perf_counter()
    job.commit(len(job.chunks), start, stop, {"stylizer": stylizer.get_state(),
                                              "prev_frame": prev,
                                              "detector": _detector_state(snap)}, resets)
    timings["state"] += time.perf_counter() - tick


class _AudioSource:
    """Where the output's audio comes from: the input file and the range's time span."""

    def __init__(self, reader):
        self.path = reader.path
        self.has_audio = bool(getattr(reader, "has_audio", False))
        self.start = reader.start
        self._range = reader.time_range() if self.has_audio else (0.0, None)

    def time_range(self):
        return self._range


def _assemble(job, out_path: Path, kind: str, fps, audio: _AudioSource, crf, preset) -> None:
    from ..io.muxing import concat_frames, concat_video

    if kind == "frames":
        concat_frames(job.files(), out_path)
    else:
        concat_video(job.files(), out_path, fps=fps, audio=audio, crf=crf, preset=preset)
