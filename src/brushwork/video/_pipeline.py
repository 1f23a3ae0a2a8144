"""The driver's two helper threads: frames and motion ahead of the stylizer; encoding behind
it; a worker for the stylizer's own work beside it (:func:`beside`).  And the driver's motion
at a reduced scale.

Decoding (PyAV), optical flow (OpenCV) and encoding (x264) release the GIL, so they overlap
with the stylizer on the main thread.  Everything stays in order and deterministic: the
scene cuts are known from the plan, motion is a pure function of two frames, and the writer
writes frames in the order they were given.  Errors in either
thread are raised on the main thread.

A process given one core's share (``NUMBA_NUM_THREADS=1``, as every worker of a batch or
cluster whose share of the cores is one: :mod:`brushwork.batch.executors`) runs the stages in
turn on its one thread instead (:func:`overlapping`): with every core already busy rendering
another shot, overlapping them only makes the workers contend for the cores.  The frames are
the same either way.
"""

from __future__ import annotations

import os
import queue
import threading
import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

__all__ = ["Prefetch", "BackgroundWriter", "CoarseMotion", "overlapping", "beside",
           "render_beside", "serially_beside"]

_END = object()


def overlapping() -> bool:
    """Whether decoding, motion and encoding run in threads of their own beside the stylizer
    (not in a process given one thread: ``NUMBA_NUM_THREADS=1``)."""
    return os.environ.get("NUMBA_NUM_THREADS", "").strip() != "1"


_WORKERS: dict = {}  # the worker threads of :func:`beside`, by name, made on first use
_WORKERS_LOCK = threading.Lock()


def beside(fn, *args, worker: str = "beside"):
    """``fn(*args)`` started on a worker thread beside the stylizer (one thread per *worker*
    name, its calls in turn), in the caller's context (debug views): a future, or None where
    the stages of a render run in turn (a process given one core, :func:`overlapping`; the
    caller then does the work itself).  For work that releases the GIL (compiled kernels,
    OpenCV) and that the caller needs later in the same frame.  The caller runs no parallel
    kernel until it has the result when *fn* may run one (numba's workqueue layer takes
    one caller at a time)."""
    import contextvars

    if not overlapping():
        return None
    with _WORKERS_LOCK:
        if worker not in _WORKERS:
            _WORKERS[worker] = ThreadPoolExecutor(1, thread_name_prefix=f"brushwork-{worker}")
    return _WORKERS[worker].submit(contextvars.copy_context().run, fn, *args)


def _serially(job):
    from ..jit import serial_kernels

    with serial_kernels():
        return job()


def render_beside(job, *, defer: bool = True):
    """A frame's render ``job()`` -- a call that reads nothing the stylizer's next step
    changes -- run with serial kernels (:func:`brushwork.jit.serial_kernels`): with *defer*,
    where the stages overlap, on the worker beside the stylizer, which meanwhile goes on
    with the next frame (a future of the frame, which the driver hands to the encoder); else
    now (the frame).  Serial kernels either way, so where a frame was rendered cannot change
    a bit of it (a twin under fast-math may round otherwise than its parallel kernel), and
    a render beside runs no parallel kernel, so the stylizer's may meanwhile.  Its own
    worker thread: the stylizer's work beside (:func:`beside`) does not wait for the last
    frame's render (the Litwinowicz painter's fields waited 24 ms a frame).  The render
    of a frame of 640 x 272 is a fifth to a third of a carried method's frame; beside, a
    carried Haeberli painting ran 11-25 % faster end to end."""
    if defer:
        future = beside(_serially, job, worker="render")
        if future is not None:
            return future
    return _serially(job)


def serially_beside(job, worker: str = "paint") -> Future:
    """A future of ``job()`` run with serial kernels (:func:`brushwork.jit.serial_kernels`)
    on the worker *worker* beside the stylizer, which meanwhile may run parallel kernels;
    where the stages run in turn (:func:`overlapping`), run now, still with serial kernels:
    where it ran cannot change a bit of its result."""
    future = beside(_serially, job, worker=worker)
    if future is None:
        future = Future()
        future.set_result(_serially(job))
    return future


class _Failed:
    def __init__(self, exc: BaseException):
        self.exc = exc


class Prefetch:
    """Iterate ``(frame, motion)`` computed in a thread, *depth* frames ahead.

    *motion* is ``motion_fn(prev, frame)`` unless the frame starts a shot (its index in the
    reader is in *starts*) or *motion_fn* is None; *prev* is the frame before the reader's
    first (None at a shot's start).
    """

    def __init__(self, reader, prev, motion_fn, starts, timings: dict, depth: int = 3):
        self._reader, self._prev, self._starts = reader, prev, frozenset(starts)
        self._motion, self._timings = motion_fn, timings
        self._queue: queue.Queue = queue.Queue(maxsize=depth)
        self._stop = threading.Event()
        self._thread = None
        if overlapping():
            self._thread = threading.Thread(target=self._run, name="brushwork-frames",
                                            daemon=True)
            self._thread.start()

    def _items(self):
        """``(frame, motion)`` in order, decoded and estimated on the calling thread."""
        t = self._timings
        frames, prev, i = iter(self._reader), self._prev, 0
        while not self._stop.is_set():
            tick = time.perf_counter()
            frame = next(frames, None)
            t["decode"] += time.perf_counter() - tick
            if frame is None:
                return
            motion = None
            if prev is not None and i not in self._starts and self._motion is not None:
                tick = time.perf_counter()
                motion = self._motion(prev, frame)
                t["flow"] += time.perf_counter() - tick
            yield frame, motion
            prev, i = frame, i + 1

    def _run(self) -> None:
        try:
            for item in self._items():
                self._put(item)
            self._put(_END)
        except BaseException as exc:  # raised again on the main thread
            self._put(_Failed(exc))

    def _put(self, item) -> None:
        while not self._stop.is_set():
            try:
                self._queue.put(item, timeout=0.05)
                return
            except queue.Full:
                continue

    def __iter__(self):
        if self._thread is None:  # one thread: the stages in turn
            yield from self._items()
            return
        while True:
            tick = time.perf_counter()
            item = self._queue.get()
            self._timings["wait"] = self._timings.get("wait", 0.0) + time.perf_counter() - tick
            if item is _END:
                return
            if isinstance(item, _Failed):
                raise item.exc
            yield item

    def close(self) -> None:
        """Stop the thread (it finishes the frame it is on) and wait for it."""
        import contextlib

        self._stop.set()
        if self._thread is None:
            return
        while self._thread.is_alive():
            try:
                self._queue.get(timeout=0.05)
            except queue.Empty:
                pass
        self._thread.join()
        with contextlib.suppress(queue.Full):  # a consumer waiting in another thread stops
            self._queue.put_nowait(_END)


class BackgroundWriter:
    """Hand frames to *writer* from one worker thread, at most *depth* waiting."""

    def __init__(self, writer, timings: dict, depth: int = 4):
        self.writer, self._timings, self._depth = writer, timings, depth
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="brushwork-encode") \
            if overlapping() else None
        self._pending: deque = deque()

    def _write(self, frame) -> None:
        if isinstance(frame, Future):  # a frame still being rendered (render_beside)
            frame = frame.result()
        tick = time.perf_counter()
        self.writer.write(frame)
        self._timings["encode"] += time.perf_counter() - tick

    def write(self, frame) -> None:
        """Queue a frame (a copy is written: the caller may reuse its array), or the future
        of one (:func:`render_beside`: the frame is its own)."""
        if self._pool is None:  # one thread: encoded now
            self._write(frame)
            return
        while len(self._pending) >= self._depth:
            self._pending.popleft().result()
        if not isinstance(frame, Future):
            frame = np.array(frame, copy=True)
        self._pending.append(self._pool.submit(self._write, frame))

    def close(self) -> None:
        """Write what is queued, then close the writer (raises what the writer raised)."""
        try:
            while self._pending:
                self._pending.popleft().result()
            tick = time.perf_counter()
            self.writer.close()
            self._timings["encode"] += time.perf_counter() - tick
        finally:
            if self._pool is not None:
                self._pool.shutdown(wait=True)

    def abort(self) -> None:
        """Drop what is queued and remove what the writer wrote."""
        for f in self._pending:
            f.cancel()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
        self._pending.clear()
        self.writer.abort()


class CoarseMotion:
    """Motion of consecutive frames estimated on their luma shrunk by *scale* -- the flows
    *and* the validity masks -- then enlarged to the frames' size (flows bilinearly and
    multiplied by the size ratio, masks by nearest neighbour).

    :func:`~brushwork.video.motion.estimate_motion` with ``scale`` shrinks only for the flow
    and checks consistency at full size; at 640 x 360 and scale 0.5 that check and the
    enlarging cost as much as the two DIS calls (11 + 9 ms against 16 ms, measured).  Each
    frame is shrunk once (the current frame is the next pair's previous one).
    """

    def __init__(self, method: str = "dis", scale: float = 1.0):
        self.method, self.scale = method, scale
        self._last = (None, None)

    def _small(self, frame: np.ndarray) -> np.ndarray:
        import cv2

        from ..image import REC709

        if self._last[0] is frame:
            return self._last[1]
        h, w = frame.shape[:2]
        size = (max(8, round(w * self.scale)), max(8, round(h * self.scale)))
        y = cv2.transform(frame, REC709.reshape(1, 3)) if frame.ndim == 3 else frame
        small = np.clip(cv2.resize(y, size, interpolation=cv2.INTER_AREA), 0.0, 1.0)
        self._last = (frame, small)
        return small

    def __call__(self, prev: np.ndarray, curr: np.ndarray):
        import cv2

        from .motion import Motion, estimate_motion

        if self.scale >= 1:
            return estimate_motion(prev, curr, method=self.method)
        m = estimate_motion(self._small(prev), self._small(curr), method=self.method)
        h, w = curr.shape[:2]
        sh, sw = m.shape
        flows = []
        for f in (m.forward, m.backward):
            big = cv2.resize(f, (w, h), interpolation=cv2.INTER_LINEAR)
            big[..., 0] *= np.float32(w / sw)
            big[..., 1] *= np.float32(h / sh)
            flows.append(big)
        masks = [cv2.resize(v.view(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST).view(bool)
                 for v in (m.valid, m.valid_forward)]
        out = Motion(flows[0], flows[1], masks[0], masks[1])
        for a in (*flows, *masks):
            a.flags.writeable = False
        return out
