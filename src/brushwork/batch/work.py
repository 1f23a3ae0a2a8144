"""A batch run: every input of a folder rendered by an executor, what was done summed up.

The tasks (:func:`image_task`, :func:`pieces_task`, :func:`score_task`, :func:`plan_task`,
:func:`shot_task`, :func:`assemble_task`) are plain module functions of picklable arguments,
so any executor can run them in any process: an image is one task
(:func:`brushwork.runner.run_file`); a video is planned once
(:func:`brushwork.video.driver.plan`: its cuts, shots and segments, stored in its job folder
beside the output) -- with several workers its cut pass is first split into pieces scored at
once (:mod:`brushwork.video.cut_pass`: the same cuts; one worker reading every frame while
the others waited was a batch's serial part) --, each shot or segment is a task
(:func:`~brushwork.video.driver.render_shot`)
and the assembly with its audio (:func:`~brushwork.video.driver.assemble`) is submitted when
they are all done.  The driver's job folder makes every step resumable: a video's plan is
made with ``resume=True``, so a killed batch run again continues its videos after their last
finished chunks (a changed request or input starts over: the job's identity says so).

A failure is one file's: its one-line reason goes in the summary, the other files go on.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import BrushworkError, ParameterError
from ..request import RenderRequest
from .executors import Executor, make_executor
from .folder import BatchParams, Item, Records, make_output_folder, request_digest, scan

__all__ = ["FileResult", "BatchResult", "run_batch", "image_task", "pieces_task", "score_task",
           "plan_task", "shot_task", "assemble_task", "reason"]


@dataclass
class FileResult:
    """One input's outcome: *status* is "done", "skipped" or "failed" (with *reason*);
    *seconds* its tasks' time where they ran, *shots* a video's units of work."""

    input: str
    output: str
    kind: str
    status: str
    reason: str | None = None
    seconds: float = 0.0
    shots: int | None = None
    request: dict | None = None
    render: dict | None = None

    def report(self) -> dict[str, Any]:
        """JSON values; *request* is the canonical dump of the file's render request, *render*
        a video's render report (cuts, shots, timings: what ``brushwork run --report``
        writes, so ``brushwork coherence --cuts-from`` can read it)."""
        out = {"input": self.input, "output": self.output, "kind": self.kind,
               "status": self.status, "reason": self.reason,
               "seconds": round(self.seconds, 3), "shots": self.shots,
               "request": self.request}
        if self.render is not None:
            out["render"] = self.render
        return out


@dataclass
class BatchResult:
    """What a batch did, file by file (in name order)."""

    files: list[FileResult] = field(default_factory=list)
    seconds: float = 0.0
    executor: str = "local"
    workers: int = 1
    request: dict = field(default_factory=dict)

    def _with(self, status: str) -> list[FileResult]:
        return [f for f in self.files if f.status == status]

    @property
    def done(self) -> list[FileResult]:
        return self._with("done")

    @property
    def skipped(self) -> list[FileResult]:
        return self._with("skipped")

    @property
    def failed(self) -> list[FileResult]:
        return self._with("failed")

    @property
    def ok(self) -> bool:
        """No input failed."""
        return not self.failed

    def report(self) -> dict[str, Any]:
        return {"done": len(self.done), "skipped": len(self.skipped),
                "failed": len(self.failed), "seconds": round(self.seconds, 3),
                "executor": self.executor, "workers": self.workers, "request": self.request,
                "files": [f.report() for f in self.files]}


# ---------------------------------------------------------------------- tasks (any process)
# Each returns ``(value, seconds)``: the seconds the task took where it ran.
def image_task(request: RenderRequest, input: str, output: str) -> tuple[None, float]:
    from ..runner import run_file

    t0 = time.perf_counter()
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    run_file(request, input, output)
    return None, time.perf_counter() - t0


def pieces_task(request: RenderRequest, input: str, output: str,
                pieces: int) -> tuple[list, float]:
    """A video's cut pass in up to *pieces* pieces (``[]``: the plan makes its own pass, or
    needs none, :func:`~brushwork.video.driver.cut_pieces`)."""
    from ..video.driver import cut_pieces

    t0 = time.perf_counter()
    Path(output).parent.mkdir(parents=True, exist_ok=True)  # (a frame pattern's folder too)
    return cut_pieces(request, input, output, pieces=pieces, resume=True), \
        time.perf_counter() - t0


def score_task(piece) -> tuple[Any, float]:
    """One piece of a video's cut pass: its frames' change scores."""
    from ..video.driver import score_cuts

    t0 = time.perf_counter()
    return score_cuts(piece), time.perf_counter() - t0


def plan_task(request: RenderRequest, input: str, output: str,
              cut_scores=None) -> tuple[Any, float]:
    """A video's plan (its job folder next to the output, resumed if it holds this render),
    from its cut pass's pieces when they were scored apart."""
    from ..video.driver import plan

    t0 = time.perf_counter()
    Path(output).parent.mkdir(parents=True, exist_ok=True)  # (a frame pattern's folder too)
    return plan(request, input, output, resume=True, cut_scores=cut_scores), \
        time.perf_counter() - t0


def shot_task(plan, shot: int) -> tuple[int, float]:
    from ..video.driver import render_shot

    t0 = time.perf_counter()
    render_shot(plan, shot)
    return shot, time.perf_counter() - t0


def assemble_task(plan) -> tuple[dict, float]:
    from ..video.driver import assemble

    t0 = time.perf_counter()
    return assemble(plan).report(), time.perf_counter() - t0


def longest_first(shots) -> list[int]:
    """The order to submit a plan's shots in: most frames to stylize first (a segment's lead
    included), ties in frame order.

    Both executors start tasks in the order they are submitted, so this is the longest-
    processing-time rule: a long shot submitted last would run alone while the other workers
    idle (on a 4-shot clip whose first shot was a third of the frames, two workers waited
    3 s of 24 for it).
    """
    return sorted(range(len(shots)), key=lambda i: (-(shots[i].lead + shots[i].frames), i))


def reason(exc: BaseException) -> str:
    """A task's failure in one line."""
    if isinstance(exc, BrushworkError):
        text = str(exc)
    else:
        name = type(exc).__name__
        text = f"{'worker died' if name == 'KilledWorker' else name}: {exc}"
    return " ".join(text.split())


# ---------------------------------------------------------------------- the coordinator
class _File:
    """The coordinator's view of one input in flight."""

    def __init__(self, item: Item, request: RenderRequest, digest: str, fingerprint: dict):
        self.item, self.request, self.digest, self.fingerprint = item, request, digest, fingerprint
        self.busy = 0.0  # seconds its tasks took, wherever they ran
        self.plan = None
        self.cut_scores: list = []  # the scored pieces of its cut pass, in order
        self.pieces_left: set[int] = set()
        self.shots_left: set[int] = set()
        self.failed: str | None = None
        self.render: dict | None = None  # a video's render report, from its assembly


def _request_for(base: RenderRequest, item: Item, video: Mapping | None) -> RenderRequest:
    if item.kind == "video":
        return base.for_video(dict(video or {}))
    return base


def run_batch(request: RenderRequest, in_dir, out_dir, params: BatchParams | None = None, *,
              video: Mapping | None = None, executor: Executor | None = None,
              progress=None) -> BatchResult:
    """Render every input of *in_dir* into *out_dir* with *request* (see :func:`.batch`).

    *video* is the video section (a :class:`~brushwork.request.VideoRequest` mapping) applied
    to video inputs; *executor* one to use instead of the one *params* names (it is then
    not closed here).
    """
    from ..video.jobs import file_fingerprint

    t_call = time.perf_counter()
    params = params if params is not None else BatchParams()
    if not isinstance(request, RenderRequest):
        raise ParameterError(f"request must be a RenderRequest, got {type(request).__name__}")
    if request.video is not None:
        video = {**request.video.model_dump(), **dict(video or {})}
        request = RenderRequest.parse({**request.model_dump(), "video": None})
    items, refused = scan(in_dir, out_dir, params)
    make_output_folder(out_dir)
    records = Records(out_dir)
    results: dict[str, FileResult] = {n: FileResult(n, "", "?", "failed", why)
                                      for n, why in refused.items()}
    todo: list[_File] = []
    for item in items:
        try:
            req = _request_for(request, item, video)
            fingerprint = file_fingerprint(item.input)
        except BrushworkError as exc:
            results[item.name] = FileResult(item.name, item.key, item.kind, "failed", reason(exc))
            continue
        digest = request_digest(req)
        if not params.force and records.is_done(item, digest, fingerprint):
            results[item.name] = FileResult(item.name, item.key, item.kind, "skipped",
                                            request=req.dump())
        else:
            todo.append(_File(item, req, digest, fingerprint))
    own = executor is None
    pool = make_executor(params.workers, params.scheduler) if own and todo else executor
    try:
        if todo:
            _drive(pool, todo, records, results, progress)
    except BaseException:  # Ctrl-C, SIGTERM, a bug: stop the workers (job folders stay)
        if own and pool is not None:
            pool.close(cancel=True)
        raise
    if own and pool is not None:
        pool.close()
    order = sorted(results)
    return BatchResult([results[n] for n in order], time.perf_counter() - t_call,
                       getattr(pool, "name", "local"), getattr(pool, "workers", 1),
                       request.dump())


def _drive(pool: Executor, todo: list[_File], records: Records, results: dict, progress) -> None:
    """Submit what is ready, collect what finished, until every file is done or failed."""
    tasks: dict[Any, tuple[_File, str, int | None]] = {}  # (file, kind, shot or piece)
    units = {"done": 0, "total": 0}

    def submit(f: _File, what: str, fn, *args, index: int | None = None) -> None:
        key = f"{what}-{units['total']}"  # one number per task of the batch: keys never repeat
        tasks[pool.submit(fn, *args, key=key)] = (f, what, index)
        units["total"] += 1

    for f in todo:
        if f.item.kind == "image":
            submit(f, "image", image_task, f.request, f.item.input, f.item.output)
        elif pool.workers > 1:
            submit(f, "pieces", pieces_task, f.request, f.item.input, f.item.output,
                   pool.workers)
        else:
            submit(f, "plan", plan_task, f.request, f.item.input, f.item.output)

    def finish(f: _File, status: str, why: str | None = None) -> None:
        shots = len(f.plan.shots) if f.plan is not None else None
        if why is not None:  # the input by its name in the folder, not its whole path
            why = why.replace(f.item.input, f.item.name)
        results[f.item.name] = FileResult(f.item.name, f.item.key, f.item.kind, status, why,
                                          f.busy, shots, f.request.dump(), f.render)

    def tell() -> None:
        if progress is None:
            return
        names: list[str] = []
        for f, what, index in tasks.values():
            label = f.item.name + (f" shot {index + 1}/{len(f.plan.shots)}" if what == "shot"
                                   else "" if what == "image" else
                                   " (plan)" if what in ("pieces", "score") else f" ({what})")
            if label not in names:
                names.append(label)
        more = f" +{len(names) - 3}" if len(names) > 3 else ""
        progress(units["done"], units["total"],
                 "batch: " + ", ".join(names[:3]) + more if names else "batch")

    tell()
    while tasks:
        for fut in pool.wait(list(tasks)):
            f, what, index = tasks.pop(fut)
            units["done"] += 1
            if f.failed is not None:
                continue  # the file failed already: the rest of its work is dropped
            try:
                value, seconds = fut.result()
                f.busy += seconds
            except Exception as exc:
                f.failed = reason(exc)
                finish(f, "failed", f.failed)
                continue
            finally:
                # the value is here now: holding the future would keep it on its worker, and
                # Dask would compute it again if that worker died (a video's plan again, its
                # job folder locked away from the shots rendering meanwhile)
                del fut
            if what == "pieces":
                if not value:
                    submit(f, "plan", plan_task, f.request, f.item.input, f.item.output)
                f.cut_scores = [None] * len(value)
                f.pieces_left = set(range(len(value)))
                for i, piece in enumerate(value):
                    submit(f, "score", score_task, piece, index=i)
            elif what == "score":
                f.cut_scores[index] = value
                f.pieces_left.discard(index)
                if not f.pieces_left:
                    submit(f, "plan", plan_task, f.request, f.item.input, f.item.output,
                           f.cut_scores)
            elif what == "plan":
                f.plan = value
                f.shots_left = set(range(len(value.shots)))
                for i in longest_first(value.shots):
                    submit(f, "shot", shot_task, value, i, index=i)
            elif what == "shot":
                f.shots_left.discard(index)
                if not f.shots_left:
                    submit(f, "assemble", assemble_task, f.plan)
            else:  # an image, or a video's assembly: the output is complete
                if what == "assemble":
                    f.render = value
                try:
                    records.mark(f.item, f.digest, f.fingerprint)
                except BrushworkError as exc:
                    finish(f, "failed", reason(exc))
                    continue
                finish(f, "done")
        tell()
