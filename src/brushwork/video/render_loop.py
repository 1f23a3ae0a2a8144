"""The driver's frame loop: a plan's shots through the stylizer into chunk files.

:func:`render_shots` is what :func:`brushwork.video.driver.render_shot` and
:func:`~brushwork.video.driver.render` run: the unfinished chunks of some shots, read in runs
of contiguous frames (one reader each), decoded and moved ahead in a thread, stylized, encoded
behind in another, each chunk committed with the state after it (:mod:`.jobs`).

Two kinds of method go through it:

streaming (``reset`` / ``step``)
    One frame in, one frame out; a chunk's state is saved, so a resumed shot continues after
    its last finished chunk.
whole shot (``whole_shot = True``, ``render_shot(shot)``; :mod:`.shot`)
    The shot's frames and the motions computed ahead are recorded into a folder of the job
    folder as they are decoded (a :class:`~brushwork.video.shot.Shot`), then the method gets
    the shot and yields its frames.  There is no state between
    frames: an unfinished shot is rendered again from its start.

Both hand their frames to one :class:`_Output` (chunk writers, commits, debug views, per-shot
coherence, progress), so the bookkeeping is written once.  A segment of a split long shot
renders its lead (the overlap with the segment before) and its tail (the overlap with the
one after) into side chunks of 16-bit PNG frames, whatever the output; :func:`make_seams`
(the driver's assembly) cross-fades them into the output's chunk of each seam.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import Future
from contextlib import nullcontext
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["MEMORY_BUDGET", "buffer_depths", "FrameCounter", "render_shots", "is_whole_shot",
           "make_seams"]

MEMORY_BUDGET = 2 << 30
"""Bytes the driver's two threads may hold in frames waiting (decoded frames with their
motion ahead of the stylizer, stylized frames behind it): ``BRUSHWORK_MEMORY_BUDGET``
overrides it."""


def buffer_depths(size: tuple[int, int]) -> tuple[int, int]:
    """How many frames may wait ahead of the stylizer (3 at most) and behind it (4 at most)
    for frames of *size* ``(width, height)``, within :data:`MEMORY_BUDGET` (at least 1 each:
    a 100 MP frame then costs what the stylizer holds anyway)."""
    env = os.environ.get("BRUSHWORK_MEMORY_BUDGET", "").strip()
    try:
        budget = int(env) if env else MEMORY_BUDGET
    except ValueError:
        raise InputError(f"BRUSHWORK_MEMORY_BUDGET={env!r} is not a number of bytes") from None
    px = max(int(size[0]) * int(size[1]), 1)
    ahead_item = px * (12 + 2 * 8 + 2)  # float32 RGB, two flows, two masks
    behind_item = px * 12
    ahead = max(1, min(3, budget // 2 // ahead_item))
    behind = max(1, min(4, budget // 2 // behind_item))
    return int(ahead), int(behind)


def _eta(seconds: float) -> str:
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"
    return f"{s // 60}:{s % 60:02d}"


class FrameCounter:
    """Frames done of a total, and the rate of this call's frames (for the progress label)."""

    def __init__(self, done: int, total: int):
        self.done, self.total, self.mine, self.t0 = done, total, 0, time.perf_counter()
        self.shot_seconds: dict[int, float] = {}
        self.meter_params = None  # CoherenceParams when per-shot coherence is measured
        self.debug = None  # (folder, frames) when debug views are written
        self.shot_metrics: dict[int, dict] = {}

    def tick(self, label: str) -> None:
        from ..progress import report

        self.done, self.mine = self.done + 1, self.mine + 1
        rate = self.mine / max(time.perf_counter() - self.t0, 1e-9)
        eta = f", {_eta((self.total - self.done) / rate)} left" if self.total else ""
        report(self.done, self.total, f"{label} {rate:.1f} fps{eta}")


def is_whole_shot(method_or_stylizer) -> bool:
    """Whether a stylizer (class or object) renders whole shots (``whole_shot = True``)."""
    return bool(getattr(method_or_stylizer, "whole_shot", False))


def render_shots(plan, job, shots, custom, timings, counter: FrameCounter) -> None:
    """Render the unfinished chunks of *shots* (in order), one reader per run of
    contiguous work, each shot locked for this process while it is rendered.

    *custom* is a ready stylizer used instead of the request's temporal method (or None).
    """
    from ..io.video import open_reader

    method = custom if custom is not None else plan.request.temporal_method().cls
    whole = is_whole_shot(method)
    done = job.records()
    work = []  # (shot, chunks left, state to resume from or None)
    for s in shots:
        left = [c for c in s.chunks if c[0] not in done]
        if not left:
            continue
        first = s.chunks.index(left[0])
        if whole or (first and not job.has_state(s.chunks[first - 1][0])):
            first = 0  # no state to continue from: the shot starts over
        left = list(s.chunks[first:])  # finished chunks after a gap are redone, in order
        work.append((s, left, s.chunks[first - 1][0] if first else None))
    segments: list[list] = []
    for item in work:
        if (segments and segments[-1][-1][1][-1][2] == item[1][0][1] and item[2] is None
                and item[0].lead == 0):
            segments[-1].append(item)
        else:
            segments.append([item])
    v = plan.request.video
    loop = _whole_shots if whole else _streaming
    for seg in segments:
        first, left, state = seg[0]
        # a unit started afresh begins with its lead (warm-up frames or its lead chunk)
        begin = first.start - first.lead if state is None else left[0][1]
        end = seg[-1][1][-1][2]
        reader = open_reader(plan.input, start=plan.range_start + begin,
                             stop=plan.range_start + end, fps=v.fps)
        try:
            loop(plan, job, seg, reader, begin, custom, timings, counter)
        finally:
            reader.close()


class _Method:
    """The request's technique and temporal method, and how to make a stylizer of them."""

    def __init__(self, plan, custom):
        req = plan.request
        self.tech, self.params = req.technique_object(), req.technique_params()
        self.method = None if custom is not None else req.temporal_method()
        self.options = None if self.method is None else req.temporal_options()
        self.custom, self.seed = custom, req.seed
        self.uses_motion = getattr(custom if custom is not None else self.method.cls,
                                   "uses_motion", True)

    def create(self, first_index: int):
        if self.custom is not None:
            return self.custom
        return self.method.create(self.tech, self.params, self.options, seed=self.seed,
                                  first_index=first_index)

    def motion_fn(self, plan):
        from ._pipeline import CoarseMotion

        dp = plan.request.video.driver
        return CoarseMotion(dp.optical_flow, dp.flow_scale)


class _Output:
    """Where stylized frames go: chunk writers (encoding behind), commits with the state
    after each chunk, debug views, per-shot coherence and progress."""

    def __init__(self, plan, job, items, timings, counter: FrameCounter, depth: int):
        self.plan, self.job, self.timings, self.counter = plan, job, timings, counter
        self.chunks = [(s, c) for s, left, _ in items for c in left]
        self.n, self.writer, self.meter, self.resets = 0, None, None, []
        self.depth, self.shot_t0 = depth, {}
        self.label = plan.request.technique

    def current(self):
        """``(shot, (index, start, stop))`` of the chunk the next frame belongs to."""
        if self.n >= len(self.chunks):
            raise InputError(f"cannot read {self.plan.input!r}: it has more frames than its "
                             f"plan ({self.plan.range_stop}; was it changed while rendering?)")
        return self.chunks[self.n]

    def lock(self, shot) -> None:
        """Take *shot* for this process and clear its chunks from the current one on."""
        if shot.index in self.shot_t0:
            return
        self.shot_t0[shot.index] = time.perf_counter()
        self.job.lock_shot(shot.index)
        index = self.current()[1]
        self.job.clear_chunks([c[0] for c in shot.chunks[shot.chunks.index(index):]])

    def emit(self, t: int, frame, out, motion, stylizer, prev, *, reset: bool,
             stateful: bool = True) -> None:
        """Frame *t* of the range (not a warm-up frame) stylized as *out* (or a future of
        it: a render beside, :func:`~._pipeline.render_beside`)."""
        from ._pipeline import BackgroundWriter

        shot, (index, c_start, c_stop) = self.current()
        counter = self.counter
        side = index in shot.side
        if self.writer is None:
            self.writer = BackgroundWriter(_chunk_writer(self.job, index, self.plan.fps,
                                                         self.plan.request.video.encoder, side),
                                           self.timings, depth=self.depth)
            self.resets = []
        if reset:
            self.resets.append(t)
        if counter.meter_params is not None and isinstance(out, Future):
            out = out.result()
        self.writer.write(out)
        if counter.debug and t in counter.debug[1] and t >= shot.start:
            _driver_views(counter.debug[0], t, frame, out, motion)
        if counter.meter_params is not None:
            if t == shot.start or self.meter is None:
                from ..metrics.temporal import CoherenceMeter

                self.meter = CoherenceMeter(counter.meter_params, cuts=())
            tick = time.perf_counter()
            self.meter.update(frame, out, None if t == shot.start else motion)
            self.timings["coherence"] = self.timings.get("coherence", 0.0) + \
                time.perf_counter() - tick
        counter.tick(self.label)
        if t + 1 == c_stop:
            w, self.writer = self.writer, None
            _commit(self.job, w, shot, index, c_start, c_stop,
                    stylizer if stateful else None, prev, self.resets, self.timings, side)
            if c_stop == shot.stop:
                self.job.unlock_shot(shot.index)
                scene = shot.index if shot.scene < 0 else shot.scene
                counter.shot_seconds[scene] = (counter.shot_seconds.get(scene, 0.0)
                                               + time.perf_counter() - self.shot_t0[shot.index])
                if self.meter is not None and self.meter.frames >= 2 and shot.part == 0:
                    counter.shot_metrics[scene] = self.meter.result().summary()
            self.n += 1

    def finish(self, t: int) -> None:
        """Check that every chunk was written (the input did not end early)."""
        if self.n != len(self.chunks):
            raise InputError(f"cannot read {self.plan.input!r}: it ended after frame "
                             f"{self.plan.range_start + t - 1}, its plan has "
                             f"{self.plan.range_stop} frames (was it changed while rendering?)")

    def abort(self) -> None:
        if self.writer is not None:
            self.writer.abort()


def _streaming(plan, job, items, reader, begin, custom, timings, counter) -> None:
    """The frame loop of a reset/step stylizer over contiguous shots: motion (a thread
    ahead), stylizer, chunks (encoded behind), each committed with the state after it."""
    from ..progress import reporting
    from ._pipeline import Prefetch

    m = _Method(plan, custom)
    starts = {s.start - s.lead - begin for s, left, _ in items if left[0] == s.chunks[0]}
    stylizer = prev = None
    first_shot, first_left, resume_from = items[0]
    if resume_from is not None:
        state = job.state(resume_from)
        stylizer = m.create(plan.range_start + first_left[0][1])
        stylizer.set_state(state["stylizer"])
        prev = state["prev_frame"]
    ahead, behind = buffer_depths(reader.size)
    source = Prefetch(reader, prev, m.motion_fn(plan) if m.uses_motion else None, starts,
                      timings, depth=ahead)
    output, t = _Output(plan, job, items, timings, counter, behind), begin
    try:
        for frame, motion in source:
            shot = output.current()[0]
            output.lock(shot)
            warm = t < shot.chunks[0][1]  # a warm-up frame: stylized, not written
            tick = time.perf_counter()
            views = _debug_views(counter.debug, t) if counter.debug and t >= shot.start \
                else nullcontext()
            with reporting(None), views:  # the technique's own progress would hide the frames'
                reset = t == shot.start - shot.lead
                if reset:
                    stylizer = m.create(plan.range_start + t)
                    if hasattr(stylizer, "defer_render"):  # its render beside the next frame
                        stylizer.defer_render = not counter.debug  # (whose views it would miss)
                    out = stylizer.reset(frame)
                else:
                    out = stylizer.step(frame, motion)
            timings["stylize"] += time.perf_counter() - tick
            if warm and isinstance(out, Future):
                out.result()  # (what it raised)
            if not warm:
                output.emit(t, frame, out, motion, stylizer, frame, reset=reset)
            prev, t = frame, t + 1
        output.finish(t)
    except BaseException:
        output.abort()
        raise
    finally:
        source.close()


def _whole_shots(plan, job, items, reader, begin, custom, timings, counter) -> None:
    """The loop of a whole-shot method over contiguous shots.

    A recording thread takes the frames (and their motion, from the thread ahead) into one
    :class:`~brushwork.video.shot.Shot` per shot in the job folder, while this thread renders
    the shots in order: a method that reads its shot in order (bidirectional advection, the
    keyframes) starts at once and waits only for frames not decoded yet; one that analyses the
    whole shot first simply waits for all of it.
    """
    import queue
    import threading

    from ._pipeline import Prefetch
    from .shot import Shot

    m = _Method(plan, custom)
    starts = {s.start - s.lead - begin for s, left, _ in items}
    ahead, behind = buffer_depths(reader.size)
    source = Prefetch(reader, None, m.motion_fn(plan) if m.uses_motion else None, starts,
                      timings, depth=ahead)
    output = _Output(plan, job, items, timings, counter, behind)
    shots: queue.Queue = queue.Queue()
    stop = threading.Event()
    made: list = []  # every Shot the recorder made, closed at the end

    def record() -> None:
        t, current, n = begin, None, 0
        try:
            for frame, motion in source:
                if stop.is_set():
                    break
                if current is None:
                    unit = items[n][0]
                    first = unit.start - unit.lead
                    current = Shot(unit.index, plan.range_start + first, dir=job.folder,
                                   motion_fn=m.motion_fn(plan), guides=plan.request.guides)
                    current.expect(unit.stop - first)
                    made.append(current)
                    shots.put((unit, current))
                current.append(frame, motion)
                t += 1
                if t == unit.stop:
                    current, n = None, n + 1
            if current is not None or (n < len(items) and not stop.is_set()):
                raise InputError(f"cannot read {plan.input!r}: it ended after frame "
                                 f"{plan.range_start + t - 1}, its plan has "
                                 f"{plan.range_stop} frames (was it changed while rendering?)")
        except BaseException as exc:  # raised again where the frames are waited for
            if current is not None:
                current.fail(exc)
            shots.put(exc)
        shots.put(None)

    recorder = threading.Thread(target=record, name="brushwork-shot-recorder", daemon=True)
    recorder.start()
    try:
        for _ in items:
            got = shots.get()
            if isinstance(got, BaseException):
                raise got
            if got is None:
                break
            unit, recorded = got
            output.lock(unit)
            try:
                _render_whole(plan, m, output, recorded, unit, timings, counter)
            finally:
                recorded.close()
        output.finish(plan.range_stop - plan.range_start)
    except BaseException:
        output.abort()
        raise
    finally:
        stop.set()
        source.close()  # the recorder's source ends: it stops
        recorder.join()
        for recorded in made:
            recorded.close()


def _render_whole(plan, m: _Method, output: _Output, shot_frames, shot, timings, counter):
    """One recorded shot through the whole-shot stylizer into the output."""
    from ..progress import reporting

    first = shot.start - shot.lead
    tick = time.perf_counter()
    stylizer = m.create(shot_frames.first_index)
    frames = iter(stylizer.render_shot(shot_frames))
    timings["stylize"] += time.perf_counter() - tick
    name = m.method.name if m.method is not None else type(stylizer).__name__
    for k in range(len(shot_frames)):
        t = first + k
        tick = time.perf_counter()
        views = _debug_views(counter.debug, t) if counter.debug and t >= shot.start \
            else nullcontext()
        with reporting(None), views:
            out = next(frames, None)
        timings["stylize"] += time.perf_counter() - tick
        if out is None:
            raise InputError(f"temporal method '{name}' gave {k} frames for a shot of "
                             f"{len(shot_frames)} (frames {plan.range_start + first}.."
                             f"{plan.range_start + shot.stop - 1})")
        if t >= shot.chunks[0][1]:
            frame = shot_frames[k]
            output.emit(t, frame, _frame_out(out, name, t), shot_frames.motions[k]
                        if counter.meter_params is not None or counter.debug else None,
                        None, frame, reset=k == 0, stateful=False)
    if next(frames, None) is not None:
        raise InputError(f"temporal method '{name}' gave more frames than the shot's "
                         f"{len(shot_frames)}")


def _frame_out(out, name: str, t: int) -> np.ndarray:
    """A whole-shot method's frame checked as a contract image (RGB)."""
    from ..image import check_image, to_rgb

    return to_rgb(check_image(np.asarray(out), name=f"frame {t} of temporal method '{name}'"))


def _chunk_writer(job, index: int, fps, enc, side: bool = False):
    """A writer for chunk *index*: an H.264 file or a folder of PNG frames (the output's
    kind), or for a side chunk (a segment's lead or tail) a folder of 16-bit PNG frames."""
    from ..io.sequences import ImageSequenceWriter
    from ..io.video import open_writer

    if side:
        return ImageSequenceWriter(job.chunk_target(index, lossless=True), bit_depth=16)
    return open_writer(job.chunk_target(index), fps=fps, crf=enc.crf, preset=enc.preset)


def make_seams(plan, job) -> None:
    """Make each seam's cross-fade chunk of *plan* not made yet (its two side chunks must be
    finished): the tail's and the lead's frames blended (:func:`.seams.crossfade`) and
    written as an output chunk, committed like a shot's."""
    from ..io.images import read_image
    from ..io.sequences import list_frames
    from .seams import crossfade, fade_weights

    done = job.records()
    enc = plan.request.video.encoder
    for seam in plan.seams:
        if seam.index in done:
            continue
        job.clear_chunks([seam.index])
        paths = [list_frames(job.files([side])[0][0]) for side in (seam.tail, seam.lead)]
        if not len(paths[0]) == len(paths[1]) == seam.frames:
            raise InputError(f"cannot assemble {plan.output!r}: the job folder's overlap of "
                             f"frames {plan.range_start + seam.start}.."
                             f"{plan.range_start + seam.stop - 1} is incomplete")
        writer = _chunk_writer(job, seam.index, plan.fps, enc)
        try:
            for w, a, b in zip(fade_weights(seam.frames), *paths):
                writer.write(crossfade(read_image(a), read_image(b), float(w)))
            writer.close()
        except BaseException:
            writer.abort()
            raise
        job.commit(seam.index, -1, seam.start, seam.stop, None, [])


def _commit(job, writer, shot, index, start, stop, stylizer, prev, resets, timings,
            side: bool = False) -> None:
    try:
        writer.close()
    except BaseException:
        writer.abort()
        raise
    tick = time.perf_counter()
    last = stop == shot.stop
    position = [c[0] for c in shot.chunks].index(index)
    state = None if last or stylizer is None else {"stylizer": stylizer.get_state(),
                                                   "prev_frame": prev}
    job.commit(index, shot.index, start, stop, state, resets,
               drop=shot.chunks[position - 1][0] if position else None, lossless=side)
    timings["state"] += time.perf_counter() - tick


def _debug_views(debug, t: int):
    """Collect the technique's views of range frame *t* into the debug folder (or nothing)."""
    from contextlib import nullcontext

    from .. import debug as views
    from ..io.images import write_image

    folder, frames = debug
    if t not in frames:
        return nullcontext()
    return views.collecting(lambda name, pic: write_image(folder / f"{t:05d}-{name}.png", pic))


def _driver_views(folder: Path, t: int, frame, out, motion) -> None:
    """The driver's own views of range frame *t*: its motion, validity and staleness."""
    from .. import debug
    from ..io.images import write_image
    from ..metrics.fidelity import stale_mask

    pics = {"frame": frame, "stylized": out,
            "stale": stale_mask(frame, out).astype(np.float32)}
    if motion is not None:
        pics["motion"] = debug.render(motion.backward, "motion")
        pics["not-valid"] = (~motion.valid).astype(np.float32)
    for name, pic in pics.items():
        write_image(folder / f"{t:05d}-driver-{name}.png", pic)

