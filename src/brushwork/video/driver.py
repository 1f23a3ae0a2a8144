"""The video driver: a technique over real footage, coherent, resumable, with its audio.

It runs in three public steps, which the command line, the batch runner, a cluster executor
and the studio share::

    plan(request, input, output)     probe the input, find every scene cut (one cheap pass,
                                     or its pieces made at once elsewhere: cut_pieces,
                                     score_cuts, :mod:`.cut_pass`), cut the range into shots
                                     and the shots into chunks; the plan is stored in the job
                                     folder (:mod:`.jobs`)
    render_shot(plan, shot)          one shot's frames: motion on the original frames ->
                                     stylizer.reset / step -> chunk files (atomic, each with
                                     the state after it); any shot, in any order, in any
                                     process, gives the frames a sequential render gives
    assemble(plan)                   the cross-fades over the seams of split long shots,
                                     then the chunks into the output, with the input's audio

:func:`render` does all three in one process (what ``brushwork run`` does), reading the input
once for the cuts and once for the frames.  :func:`render_video` is the same with the request
given as keyword arguments.

The driver owns everything a stylizer must not do: reading and writing files, the optical
flow (estimated once per frame pair on the *original* frames), scene cuts (each shot starts
with a fresh stylizer's ``reset``), progress, and resume.

Shots and chunks
    The scene-cut detector (:class:`~brushwork.video.shots.SceneCutDetector`) is causal, so
    the cuts the plan's pass finds are those a streaming render would find.  A shot is
    stylized by a stylizer made for it (``first_index`` = the shot's first frame in the
    input): shots do not depend on each other.  Frames are written in chunks of
    ``chunk_frames`` frames counted from the shot's start.  Each chunk is its own H.264 file
    (or a folder of PNGs for image-sequence outputs); the state after its last frame (the
    stylizer's and the previous original frame) is saved with it unless it ends the shot, so
    a render killed at any point and run again with ``resume=True`` continues after the last
    finished chunk of each shot and produces the same frames as one that never stopped.
Long shots
    With ``max_shot_frames`` a shot longer than that is cut into segments (a last one
    shorter than half of it joins the one before), each a unit of work of its own
    (:class:`ShotPlan` with its *scene* and *part*): a batch or a cluster renders them at
    once, independent of each other.  A segment's stylizer starts ``segment_overlap`` frames
    before it (its *lead*, at most the whole segment before), so both segments render those
    frames: each keeps its copy in a side chunk of 16-bit PNGs (the lead; the *tail* of the
    one before), and :func:`assemble`, once both are done, writes the output over them as
    a cross-fade from the tail to the lead (:class:`Seam`, :mod:`.seams`: a linear ramp, the
    paintings' contrast kept band by band), encoded as a chunk of its own; 16 frames by
    default (the figures below).  A warm-up alone
    (the lead stylized, its output discarded) hid the seam for methods whose state forgets,
    not for the stroke methods, whose carried strokes it paints anew: the pair across the
    seam had 15x the median pair's warping error with a 12-frame warm-up as without one
    (litwinowicz strokes under hays-essa, Big Buck Bunny at 160 x 90).  Split frames are not those of the
    unsplit render after a seam; the report's resets stay the cuts.

    Measured (``python benchmarks/bench_seams.py``: Lai et al.'s warping error,
    :mod:`brushwork.metrics.temporal`, on a steady pan over skimage's coffee photo, 60 frames
    at 160 x 90 in segments of 20, 2 seams; *ratio* is the worst pair in and around the
    cross-fades, pairs s-L-1 .. s-1 of a seam at s, over the median pair touching no faded
    frame; *alone* the worst ratio of a pair to the same pair in the segment that rendered
    it alone, the worse of the two: what the fade adds; *unsplit* the unsplit render's own
    worst/median over the same pairs, the method's own spread; L=0 is no overlap)::

        method                      L=0   L=12: ratio alone unsplit  L=16: ratio alone unsplit
        litwinowicz hays-essa       9.5          0.93  1.05    1.11         0.93  1.03    1.07
        litwinowicz litwinowicz     7.3          1.12  1.02    1.55         1.07  1.02    1.39
        litwinowicz paint-over      11.0         1.58  1.09    1.79         1.18  1.04    1.70
        litwinowicz flow-blend      7.4          1.17  1.27    1.02         1.02  1.21    0.97
        litwinowicz keyframes       19.4         1.10  1.08    1.29         1.18  1.06    1.40
        litwinowicz rotoscope       9.0          1.52  1.05    1.63         1.22  1.04    1.45
        litwinowicz per-frame       1.2          1.10  1.00    1.10         1.05  1.00    1.05
        abstraction:toon flow-blend 1.9          1.04  1.01    1.00         0.98  1.00    0.98
        abstraction:toon keyframes  6.3          0.99  1.00    1.26         1.25  1.00    1.47
        watercolor bidirectional    25.6         1.61  1.19    1.61         1.20  1.12    1.48
        watercolor texture-adv.     21.2         1.62  1.21    4.66         1.18  1.12    4.52

    With an overlap of 16 frames every method's worst pair is within 1.25x of the median
    and no worse than the unsplit render's own ratio over the same pairs; with 12 the methods
    whose pairs spike by themselves (paint-over, rotoscope, the watercolors: 1.6-4.7x
    unsplit) reach 1.5-1.6x.  The fade adds at most 21 % to a pair at 16 frames (27 % at
    12): flow-blend over strokes, whose first faded frame is the new stylizer's cold start.
    At 4 frames the stroke methods' ratio is 1.4-1.8, at 8 frames 1.05-1.47.  On Big Buck
    Bunny (60 frames of one shot from frame 20: a slow pan, then faster motion, one repeated
    frame) the ratio is the footage's (2-8x unsplit; split at most 13 % above it for
    hays-essa, litwinowicz, paint-over and toon flow-blend), the fade adds at most 39 % to a
    pair at 12 frames and 17 % at 16 (hays-essa, on near-still pairs; the others 0-12 %),
    and a repeated frame changes by 0.02-0.10 of a median pair when a fade passes over it.
    A plain
    dissolve instead of the contrast-kept one scores alike (hays-essa 0.88 / 1.11 at 12) but
    looks washed out.  The cost of an overlap of L frames: each segment after the first
    renders L frames more (6.4 % of a 250-frame segment at 16), both sides are written as
    16-bit PNGs, and the assembly blends and encodes L frames a seam (the blend: 0.13 s CPU
    a frame at 1280 x 720).
Seeking
    ``start``/``stop`` plan only the range: the reader seeks to the keyframe before
    ``start`` (an image sequence opens no frame before it), the cut pass and the shots cover
    the range alone, and its first frame starts a shot.  With ``seek_warmup`` the first
    shot's stylizer starts up to that many frames before ``start`` (its *lead*), back to the
    cut that starts the shot when one is among them (a cut pass over those frames and the
    detector's history finds it): part of a shot then renders exactly as in the whole render
    when its shot starts within reach, and warmed up like a segment otherwise.
Output
    Only when every chunk is done is the output made: the chunks' H.264 packets are copied
    one after the other into one MP4/MOV (no re-encoding; each chunk starts with a keyframe)
    with the input's audio of the frame range interleaved (:mod:`brushwork.io.muxing`),
    written to a hidden temporary file and renamed, so the output path never holds a partial
    file.  The frame count and frame rate are the input's range.  The job folder is removed
    afterwards.
Threads
    Decoding and motion run in a thread ahead of the stylizer, encoding in one behind it
    (:mod:`._pipeline`); the frames do not depend on it.  Motion at ``flow_scale`` below 1 is
    estimated, masks included, on shrunk frames (:class:`._pipeline.CoarseMotion`).
Repeatability
    The frames a resumed render writes are bit for bit those of an uninterrupted one (the
    tests compare them as PNG frames), and so are the H.264 files: libx264 reads memory it
    has not written, so the same frames used to encode to other files in a process whose
    heap had held other things (two renders at once of litwinowicz at 160 x 128 or 161 x 121
    gave 2-5 different files in 8 tries, up to 49 levels apart); the writer now fills the
    allocations made inside the encoder with one byte (:mod:`brushwork.io._heap`), and x264
    has the same thread count on every machine.  Frames written as PNG are
    always the same.  The seed of a video request defaults to 0, so the same request paints
    the same frames.
    Another ``chunk_frames`` changes the encoding (each chunk starts with a keyframe), not the
    painted frames.

Progress goes through :func:`brushwork.progress.report`: the cut pass as "finding cuts", then
frames done / total with frames per second and time left in the label; reports of the
technique itself are muted.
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

from ..errors import InputError, ParameterError
from ..params import Params
from ..request import DriverParams, RenderRequest
from .render_loop import (MEMORY_BUDGET, FrameCounter, buffer_depths, is_whole_shot, make_seams,
                          render_shots)
from . import cut_pass
from .temporal import Stylizer

__all__ = ["MEMORY_BUDGET", "buffer_depths", "DriverParams", "Plan", "ShotPlan", "Seam",
           "RenderResult", "plan", "cut_pieces", "score_cuts", "render_shot", "assemble", "render",
           "render_video"]


log = logging.getLogger("brushwork")


@dataclass(frozen=True)
class ShotPlan:
    """One unit of work of a plan: frames *start* .. *stop* - 1 of the range, rendered into
    *chunks* (``(index, start, stop)`` each, in the order they are rendered, *index* counting
    over the whole render).

    A unit is a shot, or with ``max_shot_frames`` a segment of a long shot: *scene* is the
    shot's number, *part* the segment's (0 for the shot's first), and *lead* the frames
    before *start* its stylizer starts on.  A segment after the first renders its lead into a
    chunk of its own and the segment before it renders its last frames (its *tail*, as many)
    into another: *side* names these two kinds of chunk, kept losslessly for the seam's
    cross-fade (:class:`Seam`) and not in the output themselves.  The first shot of a render
    from ``start`` with ``seek_warmup`` has a lead whose frames are discarded (no chunk holds
    them)."""

    index: int
    start: int
    stop: int
    chunks: tuple[tuple[int, int, int], ...]
    scene: int = -1
    part: int = 0
    lead: int = 0
    side: tuple[int, ...] = ()

    @property
    def frames(self) -> int:
        return self.stop - self.start

    @property
    def rendered(self) -> int:
        """Frames the unit's chunks hold (its lead's and tail's included)."""
        return sum(c[2] - c[1] for c in self.chunks)


@dataclass(frozen=True)
class Seam:
    """Frames *start* .. *stop* - 1 where segment *before* fades into segment *after* (shot
    numbers of the plan): chunk *index* of the output is the cross-fade
    (:mod:`brushwork.video.seams`) of chunk *tail* (the frames as *before* rendered them)
    into chunk *lead* (as *after* did), made by :func:`assemble`."""

    index: int
    start: int
    stop: int
    before: int
    after: int
    tail: int
    lead: int

    @property
    def frames(self) -> int:
        return self.stop - self.start


@dataclass(frozen=True)
class Plan:
    """What :func:`plan` found; plain values, so it can be sent to another process.

    Attributes
    ----------
    request : RenderRequest
    input, output, job_dir : str
    output_kind : {"video", "frames"}
    range_start, range_stop : int
        The input's frame range (absolute; *range_stop* excluded).
    fps : fractions.Fraction
    cuts : tuple of int
        Range-relative frames that start a new shot (0 is not listed).
    shots : tuple of ShotPlan
    audio : dict
        ``path``, ``has_audio``, ``start`` (the range's first frame) and ``time_range``.
    identity : dict
        What the job folder's frames depend on.
    seams : tuple of Seam
        The cross-fades between segments of split shots.
    """

    request: RenderRequest
    input: str
    output: str
    output_kind: str
    job_dir: str
    range_start: int
    range_stop: int
    fps: Fraction
    cuts: tuple[int, ...]
    shots: tuple[ShotPlan, ...]
    audio: dict
    identity: dict
    seams: tuple[Seam, ...] = ()

    @property
    def frames(self) -> int:
        return self.range_stop - self.range_start

    @property
    def rendered(self) -> int:
        """Frames the shots' chunks hold: the output's and the segments' overlaps again."""
        return sum(s.rendered for s in self.shots)

    def output_chunks(self) -> list[int]:
        """The chunks that make the output, in order: each shot's, the seams' cross-fades in
        place of its side chunks."""
        parts = [(c[1], c[0]) for s in self.shots for c in s.chunks if c[0] not in s.side]
        parts += [(m.start, m.index) for m in self.seams]
        return [index for _, index in sorted(parts)]

    @property
    def resets(self) -> list[int]:
        """Range frames where a shot starts (0 and each cut; not the seams of segments)."""
        return [s.start for s in self.shots if s.part == 0]

    def shot_of(self, frame: int) -> ShotPlan:
        """The shot (or segment) holding range-relative *frame*."""
        for s in self.shots:
            if s.start <= frame < s.stop:
                return s
        raise IndexError(frame)


@dataclass
class RenderResult:
    """What a render did.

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
        Frames (counted from the range's start) where a shot started: 0 and each cut.
    resumed_frames : int
        Frames taken from the job folder instead of being rendered again (the overlaps of a
        split shot's segments count once for each of the two segments that render them).
    seconds : float
        Wall time of the call.
    timings : dict of str to float
        Busy seconds of each stage: cuts (the plan's pass), decode and flow (one thread,
        ahead of the stylizer), stylize (the main thread), wait (the main thread waiting for
        frames: above 0, decoding or flow is the bottleneck), encode (a thread behind), state
        (saving chunks' states), assemble.  Stages overlap, so they add up to more than
        ``seconds``.
    request : dict
        The render request's canonical dump.
    shot_seconds : dict of int to float
        Wall seconds this call spent on each shot it rendered (shots taken from the job
        folder are absent).
    shot_metrics : dict of int to dict
        With ``render(coherence=True)``: each rendered shot's coherence and fidelity
        (:meth:`~brushwork.metrics.temporal.Coherence.summary`).
    """

    output: Path
    frames: int
    fps: Fraction
    temporal: str
    resets: list[int] = field(default_factory=list)
    resumed_frames: int = 0
    seconds: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)
    request: dict = field(default_factory=dict)
    shot_seconds: dict[int, float] = field(default_factory=dict)
    shot_metrics: dict[int, dict] = field(default_factory=dict)

    @property
    def cuts(self) -> list[int]:
        """Frames (counted from the range's start) where a scene cut starts a shot."""
        return self.resets[1:]

    def shots(self) -> list[dict[str, Any]]:
        """Each shot: ``index``, ``start``, ``stop`` (range frames), ``start_time`` (seconds
        into the range), ``frames`` and ``seconds`` (this call's time on it, or None)."""
        bounds = self.resets + [self.frames]
        fps = float(self.fps)
        return [{"index": i, "start": a, "stop": b, "frames": b - a,
                 "start_time": round(a / fps, 3),
                 "seconds": None if i not in self.shot_seconds else
                 round(self.shot_seconds[i], 3),
                 **({"coherence": self.shot_metrics[i]} if i in self.shot_metrics else {})}
                for i, (a, b) in enumerate(zip(bounds, bounds[1:]))]

    def report(self) -> dict[str, Any]:
        """The render report: JSON values."""
        fps = float(self.fps)
        return {"output": str(self.output), "frames": self.frames, "fps": str(self.fps),
                "temporal": self.temporal, "resets": self.resets,
                "cuts": [{"frame": c, "time": round(c / fps, 3)} for c in self.cuts],
                "shots": self.shots(), "resumed_frames": self.resumed_frames,
                "seconds": round(self.seconds, 3),
                "timings": {k: round(v, 3) for k, v in self.timings.items()},
                "request": self.request}


_STAGES = ("decode", "cuts", "flow", "wait", "stylize", "encode", "state", "assemble")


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


def plan(request: RenderRequest, input, output, *, job_dir=None, resume: bool = False,
         progress=None, cut_scores=None) -> Plan:
    """Probe the input, find every scene cut, and store the plan in the job folder.

    Parameters
    ----------
    request : RenderRequest
        A video request (an image request gets the video defaults).
    input : path
        A video file (any container PyAV reads, sniffed by content), a folder of frames or a
        frame pattern such as ``frames/%05d.png``.
    output : path
        ``.mp4``/``.m4v``/``.mov`` (H.264 with the input's audio), or an existing folder or a
        frame pattern (PNG frames).
    job_dir : path, optional
        The job folder (default: hidden next to the output,
        :func:`~brushwork.video.jobs.default_job_dir`).
    resume : bool
        Keep the folder's finished chunks if it holds the same render; else start over.
    progress : callable, optional
        ``progress(done, total, label)`` during the cut pass.
    cut_scores : sequence of PieceScores, optional
        The cut pass already made in pieces (:func:`cut_pieces`, :func:`score_cuts`, in
        order): the plan decides on their scores instead of reading the frames itself (the
        same cuts).  Pieces that do not make the range are ignored (the plan then reads it).

    Returns
    -------
    Plan
        Give it to :func:`render_shot` (any shot, any process) and then :func:`assemble`.

    Raises
    ------
    InputError
        Unreadable input, unwritable output or job folder (before the folder is made).
    ParameterError
        A request that is not valid.
    """
    from contextlib import nullcontext

    from ..progress import reporting

    ctx = reporting(progress) if progress is not None else nullcontext()
    with ctx:
        result, job = _plan(request, input, output, job_dir, resume, None,
                            dict.fromkeys(_STAGES, 0.0), cut_scores)
    job.close()
    return result


def _open_render(request, input, output, job_dir, custom):
    """What a plan starts from: ``(req, reader, identity, folder, out_kind, audio)``, the
    reader open on the range (the caller closes it)."""
    import av

    from .. import __version__
    from ..io.video import open_reader
    from .jobs import default_job_dir, input_fingerprint

    if not isinstance(request, RenderRequest):
        raise ParameterError(f"request must be a RenderRequest, got {type(request).__name__}")
    req = request.for_video()
    v = req.video
    out_kind = _output_kind(output, input)
    identity = req.identity()
    if custom is not None:
        identity["video"]["temporal"] = f"custom:{type(custom).__qualname__}"
    reader = open_reader(input, start=v.start, stop=v.stop, fps=v.fps)
    try:
        has_audio = bool(getattr(reader, "has_audio", False))
        audio = {"path": os.fspath(reader.path), "has_audio": has_audio, "start": reader.start,
                 "time_range": list(reader.time_range()) if has_audio else [0.0, None]}
        identity.update({"input": input_fingerprint(reader), "range": [reader.start, reader.stop],
                         "fps": str(reader.fps), "output": out_kind, "brushwork": __version__,
                         "pyav": av.__version__})
    except BaseException:
        reader.close()
        raise
    folder = (Path(os.fsdecode(job_dir)) if job_dir is not None
              else default_job_dir(Path(os.fsdecode(output))))
    return req, reader, identity, folder, out_kind, audio


def _plan(request, input, output, job_dir, resume, custom, timings, cut_scores=None):
    """:func:`plan`, keeping the job folder locked exclusively: ``(Plan, Job)``."""
    from .jobs import Job

    req, reader, identity, folder, out_kind, audio = _open_render(request, input, output,
                                                                  job_dir, custom)
    v = req.video
    try:
        job = Job.open(folder, identity, resume=resume, video=out_kind == "video")
        if out_kind == "video":
            _sweep_temporaries(Path(os.fsdecode(output)))
        try:
            if job.plan is None:
                tick = time.perf_counter()
                found, frames, offset, look = _cut_pass(input, reader, v, cut_scores)
                cuts, frames, lead = cut_pass.range_cuts(found, frames, offset, look)
                timings["cuts"] += time.perf_counter() - tick
                job.set_plan({"frames": frames, "cuts": cuts, "lead": lead})
            frames, cuts = int(job.plan["frames"]), tuple(int(c) for c in job.plan["cuts"])
            lead = int(job.plan.get("lead", 0))
        except BaseException:
            job.close()
            raise
        fps, start = reader.fps, reader.start
    finally:
        reader.close()
    shots, seams = _shots(cuts, frames, v.driver.chunk_frames, v.driver.max_shot_frames,
                          v.driver.segment_overlap, lead)
    result = Plan(req, os.fsdecode(input), os.fsdecode(output), out_kind, os.fspath(folder),
                  start, start + frames, Fraction(fps), cuts, shots, audio, job.identity,
                  seams)
    return result, job


def _cut_pass(input, reader, v, cut_scores) -> tuple[list[int], int, int, int]:
    """The pass's cuts and frame count, its offset before the range and the warm-up to look
    in (:mod:`.cut_pass`): from the pieces' *cut_scores* when they make the pass, else
    one pass here (over *reader* itself when the pass reads the range alone)."""
    from ..io.video import open_reader

    scan_from, look = cut_pass.scan_start(reader, v)
    joined = cut_pass.join(cut_scores, scan_from, reader.stop) if cut_scores else None
    if cut_scores and joined is None:
        log.info("the cut pass's pieces do not make the range: scanning it again")
    if joined is None:
        if scan_from == reader.start:
            joined = cut_pass.scan(reader)
        else:
            scan = open_reader(input, start=scan_from, stop=v.stop, fps=v.fps)
            try:
                joined = cut_pass.scan(scan)
            finally:
                scan.close()
    scores, frames = joined
    return cut_pass.find_cuts(scores, v.cuts), frames, reader.start - scan_from, look


def cut_pieces(request: RenderRequest, input, output, *, pieces: int, job_dir=None,
               resume: bool = False) -> list[cut_pass.CutPiece]:
    """The plan's cut pass in up to *pieces* pieces, to score anywhere at once
    (:func:`score_cuts`) and give to :func:`plan` as ``cut_scores``; ``[]`` when the pass
    is not worth splitting (too few frames, an unknown count) or not needed (*resume* and
    the job folder holds this render's plan already): :func:`plan` then needs none.
    """
    from .jobs import Job

    if pieces < 2:
        return []
    req, reader, identity, folder, _, _ = _open_render(request, input, output, job_dir, None)
    try:
        v = req.video
        if resume and Job.stored_plan(folder, identity) is not None:
            return []
        scan_from, _ = cut_pass.scan_start(reader, v)
        count = (None if reader.frame_count is None
                 else reader.frame_count + reader.start - scan_from)
        return cut_pass.split(input, scan_from, reader.stop, count, pieces, fps=v.fps)
    finally:
        reader.close()


def score_cuts(piece: cut_pass.CutPiece) -> cut_pass.PieceScores:
    """One piece of the plan's cut pass (:func:`cut_pieces`): its frames' change scores."""
    return cut_pass.score_piece(piece)


def _sweep_temporaries(out_path: Path) -> None:
    """Remove what a killed assembly of this output left: its hidden temporary files
    (:func:`brushwork.io.atomic.temporary_path` names) beside the output."""
    import re

    name = re.escape(out_path.name[:100])
    pattern = re.compile(rf"^\.{name}\.[0-9a-f]{{16}}\.tmp$")
    try:
        for p in out_path.parent.iterdir():
            if pattern.match(p.name) and p.is_file():
                p.unlink()
                log.info("removed %s, left by an earlier render that was killed", p)
    except OSError as exc:  # a folder we cannot list: writing the output will say so
        log.debug("could not look for old temporaries beside %s: %s", out_path, exc)


def _shots(cuts, frames: int, chunk_frames: int, max_shot_frames: int | None = None,
           overlap: int = 0, first_lead: int = 0) -> tuple[tuple[ShotPlan, ...],
                                                          tuple[Seam, ...]]:
    """The plan's units and seams: each shot, or its segments of at most *max_shot_frames*
    frames (a last one shorter than half that joins the one before), each segment after the
    first starting on *overlap* frames of the one before (at most all of them) that fade from
    the one to the other; the first shot starts on *first_lead* frames before the range
    (discarded)."""
    from .shots import shot_ranges

    units = []  # (scene, part, start, stop, lead, overlap with the unit before)
    for n, (a, b) in enumerate(shot_ranges(cuts, frames)):
        bounds = [a, b]
        if max_shot_frames is not None and b - a > max_shot_frames:
            bounds = list(range(a, b, max_shot_frames)) + [b]
            if len(bounds) > 2 and bounds[-1] - bounds[-2] < max_shot_frames // 2:
                del bounds[-2]
        for part, (s, e) in enumerate(zip(bounds, bounds[1:])):
            if part == 0:
                units.append((n, 0, s, e, first_lead if n == 0 else 0, 0))
            else:
                fade = min(overlap, s - bounds[part - 1])
                units.append((n, part, s, e, fade, fade))
    shots, seams, index = [], [], 0
    for k, (n, part, s, e, lead, fade) in enumerate(units):
        tail = units[k + 1][5] if k + 1 < len(units) and units[k + 1][0] == n else 0
        chunks, side = [], []
        if fade:
            chunks.append((index, s - fade, s))
            side.append(index)
            index += 1
        for c in range(s, e - tail, chunk_frames):
            chunks.append((index, c, min(c + chunk_frames, e - tail)))
            index += 1
        if tail:
            chunks.append((index, e - tail, e))
            side.append(index)
            index += 1
        shots.append(ShotPlan(k, s, e, tuple(chunks), n, part, lead, tuple(side)))
        if fade:
            before = shots[k - 1]
            seams.append(Seam(index, s - fade, s, k - 1, k, before.chunks[-1][0],
                              chunks[0][0]))
            index += 1
    return tuple(shots), tuple(seams)


def render_shot(plan: Plan, shot: int, *, progress=None, stylizer: Stylizer | None = None,
                timings: dict | None = None) -> list[Path]:
    """Render shot number *shot* of *plan* into its chunk files (those not finished yet).

    Any shot may be rendered alone, in any order and in another process (the job folder's
    locks keep two renderers off one shot); its frames are those a sequential render makes.
    *stylizer* is a ready object to use instead of the request's temporal method.

    Returns
    -------
    list of pathlib.Path
        The shot's chunk files, in order.
    """
    from contextlib import nullcontext

    from ..progress import reporting
    from .jobs import Job

    if not 0 <= shot < len(plan.shots):
        raise ParameterError(f"shot must be in 0..{len(plan.shots) - 1}, got {shot!r}")
    timings = dict.fromkeys(_STAGES, 0.0) if timings is None else timings
    job = Job.attach(plan.job_dir, plan.identity, video=plan.output_kind == "video")
    try:
        ctx = reporting(progress) if progress is not None else nullcontext()
        with ctx:
            render_shots(plan, job, [plan.shots[shot]], stylizer, timings,
                         FrameCounter(0, plan.shots[shot].rendered))
        return [p for p, _ in job.files([c[0] for c in plan.shots[shot].chunks])]
    finally:
        job.close()


def assemble(plan: Plan, *, keep_job: bool = False) -> RenderResult:
    """Make the cross-fade of each seam of split long shots not made yet (a chunk of the job
    folder, so a killed assembly keeps it), join the finished chunks of every shot into the
    output, with the input's audio, then remove the job folder (unless *keep_job*).

    Raises
    ------
    InputError
        A shot is not rendered yet (its number is named), or the output cannot be written.
    """
    from .jobs import Job

    t_call = time.perf_counter()
    job = Job.attach(plan.job_dir, plan.identity, video=plan.output_kind == "video",
                     exclusive=True)
    try:
        done = job.records()
        missing = [s.index for s in plan.shots if any(c[0] not in done for c in s.chunks)]
        if missing:
            raise InputError(f"cannot assemble {plan.output!r}: shot"
                             f"{'s' if len(missing) > 1 else ''} "
                             f"{', '.join(map(str, missing[:10]))}{'...' if len(missing) > 10 else ''}"
                             f" of {len(plan.shots)} not rendered yet")
        make_seams(plan, job)
        _assemble(job.files(plan.output_chunks()), plan)
    except BaseException:
        job.close()
        raise
    if keep_job:
        job.close()
    else:
        job.remove()
    timings = dict.fromkeys(_STAGES, 0.0)
    timings["assemble"] = time.perf_counter() - t_call
    temporal = plan.identity["video"]["temporal"]
    return RenderResult(Path(plan.output), plan.frames, plan.fps, temporal,
                        plan.resets, 0, time.perf_counter() - t_call, timings,
                        plan.request.dump())


def render(request: RenderRequest, input, output, *, job_dir=None, resume: bool = False,
           progress=None, stylizer: Stylizer | None = None, coherence: bool = False,
           debug_dir=None, debug_frames=None) -> RenderResult:
    """Plan, render every shot and assemble, in this process (what ``brushwork run`` does).

    Parameters are those of :func:`plan`; *progress* also gets the frames
    (``progress(done, total, label)``, also any callback installed with
    :func:`brushwork.progress.reporting`); *stylizer* is a ready object to use instead of
    the request's temporal method; *coherence* also measures each shot it renders
    (:class:`~brushwork.metrics.temporal.CoherenceMeter` with the driver's motion, so the
    warping error is judged with the render's own flow) into ``shot_metrics``.
    *debug_dir*: debug views of *debug_frames* (range frames; default each shot's first two
    and every 25th) as ``DIR/<frame>-<view>.png``: the technique's own views, the motion the
    stylizer got, where it is not valid (occlusion, disocclusion), the stale mask of the
    stylized frame (:mod:`brushwork.metrics.fidelity`) and the frame itself.

    Returns
    -------
    RenderResult

    Raises
    ------
    InputError
        Unreadable input, unwritable output or job folder, a technique that gives no image.
    ParameterError
        Bad request (before any work).
    """
    from contextlib import nullcontext

    from ..progress import reporting

    t_call = time.perf_counter()
    timings = dict.fromkeys(_STAGES, 0.0)
    ctx = reporting(progress) if progress is not None else nullcontext()
    with ctx:
        p, job = _plan(request, input, output, job_dir, resume, stylizer, timings)
        try:
            done = job.records()
            resumed = sum(c[2] - c[1] for s in p.shots for c in s.chunks if c[0] in done)
            if resumed:
                prefix = 0
                for s in p.shots:
                    for index, _, stop in s.chunks:
                        if index not in done:
                            break
                        prefix = stop
                    else:
                        continue
                    break
                log.info("resuming after frame %d (%d frames done)", p.range_start + prefix - 1,
                         resumed)
            job.share()
            counter = FrameCounter(resumed, p.rendered)
            if coherence:
                from ..metrics.temporal import CoherenceParams

                counter.meter_params = CoherenceParams()
            if debug_dir is not None:
                counter.debug = _debug_setup(debug_dir, debug_frames, p)
            render_shots(p, job, p.shots, stylizer, timings, counter)
        except BaseException:
            if job.records():
                job.close()
                log.info("the finished frames are kept in %s: run the same command with "
                         "--resume to continue", job.folder)
            else:  # nothing to resume from: leave nothing behind
                job.remove()
            raise
        job.close()
        result = assemble(p)
    timings["assemble"] = result.timings["assemble"]
    result.timings, result.resumed_frames = timings, resumed
    result.shot_seconds, result.shot_metrics = counter.shot_seconds, counter.shot_metrics
    result.seconds = time.perf_counter() - t_call
    return result


def render_video(technique, input, output, *, params=None, temporal=None, temporal_params=None,
                 seed: int | None = None, start: int | None = None, stop: int | None = None,
                 crf: int | None = None, preset: str | None = None, fps=None, job_dir=None,
                 resume: bool = False, progress=None, driver=None, cuts=None,
                 guides=None) -> RenderResult:
    """Stylize a video (or image sequence): :func:`render` with the request as keywords.

    Parameters
    ----------
    technique : str or Technique
        ``"name[:preset]"`` or a registered :class:`~brushwork.registry.Technique`.
    input, output, job_dir, resume, progress
        As for :func:`plan` and :func:`render`.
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
    driver : DriverParams or mapping, optional
        Flow method and scale, chunk length.
    cuts : SceneCutParams or mapping, optional
        Scene-cut detector settings.
    guides : mapping, optional
        Guide files of a video technique by name (``{"mask": "first-frame-mask.png"}``).

    Returns
    -------
    RenderResult
    """
    from .. import registry

    custom = temporal if temporal is not None and not isinstance(temporal, str) else None
    if custom is not None and not (isinstance(custom, Stylizer) or is_whole_shot(custom)):
        raise ParameterError(f"temporal must be a method name or a stylizer, got "
                             f"{type(temporal).__name__}")
    if isinstance(technique, registry.Technique):
        technique = technique.name
    elif not isinstance(technique, str):
        raise ParameterError(f"technique must be a name such as 'abstraction:toon' or a "
                             f"Technique, got {type(technique).__name__}")
    encoder = {k: v for k, v in (("crf", crf), ("preset", preset)) if v is not None}
    video = {"temporal": None if custom is not None else temporal, "start": start, "stop": stop,
             "fps": None if fps is None else float(fps), "encoder": encoder,
             "driver": driver or {}, "cuts": cuts or {}}
    if temporal_params is not None:
        video["temporal_params"] = temporal_params.model_dump() \
            if isinstance(temporal_params, Params) else temporal_params
    request = RenderRequest.build(technique, params, seed=seed, video=video, guides=guides)
    return render(request, input, output, job_dir=job_dir, resume=resume, progress=progress,
                  stylizer=custom)


class _AudioSource:
    """Where the output's audio comes from: the input file and the range's time span."""

    def __init__(self, audio: dict):
        self.path = Path(audio["path"])
        self.has_audio = bool(audio["has_audio"])
        self.start = int(audio["start"])
        self._range = tuple(audio["time_range"])

    def time_range(self):
        return self._range


def _assemble(files, plan: Plan) -> None:
    from ..io.muxing import concat_frames, concat_video

    out_path = Path(plan.output)
    if plan.output_kind == "frames":
        concat_frames(files, out_path)
    else:
        enc = plan.request.video.encoder
        concat_video(files, out_path, fps=plan.fps, audio=_AudioSource(plan.audio), crf=enc.crf,
                     preset=enc.preset)


def _debug_setup(folder, frames, plan: Plan) -> tuple[Path, frozenset[int]]:
    folder = Path(os.fsdecode(folder))
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create folder '{folder}': {exc.strerror or exc}") from None
    if frames is None:  # a shot's first frame has no motion: its second shows the flow
        frames = {s.start for s in plan.shots} | {s.start + 1 for s in plan.shots} | set(
            range(0, plan.frames, 25))
    return folder, frozenset(int(f) for f in frames)
