"""``brushwork warmup``: compile every numba kernel once, so that no first run waits for it.

numba compiles a kernel the first time it is called with a new signature and keeps the machine
code in its on-disk cache (:mod:`brushwork.jit`); on a fresh install that made a user's first
run of a technique slow (Hertzmann's painter 22 s, the anisotropic Kuwahara filter 10 s) before
every later one was fast.  Warmup calls every kernel path once on tiny inputs:

* every look -- each technique with its defaults and every preset -- through the same run
  logic as ``brushwork run`` (:func:`brushwork.runner.run_file`): read a small PNG, stylize,
  write; the defaults also on a picture with alpha and with ``--debug-dir`` (the debug views);
* every temporal method with every technique it applies to, on three frames of synthetic
  camera motion (flow estimated as the driver does), through the stylizer's ``reset`` and
  ``step``.

Nothing here names a technique or a method: the tasks come from the registries.  The work is
shared among ``--jobs`` processes (default: the machine's cores, at most 4), one task per
technique or method, the slowest kinds first; the cache on disk is shared, so what one process
compiled the other loads.  ``make demo`` runs it, so the README's first command leaves every
kernel ready.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import click

from .app import Mode, ProgressBar, cli, note

__all__ = ["warmup_command", "Task", "warmup_tasks", "run_task", "SIZE"]

SIZE = (72, 96)
"""Height and width of the pictures warmup renders: large enough for every technique's
passes (pyramids, the painters' largest brushes), small enough to take no time once compiled."""

_FRAMES = 3


@dataclass(frozen=True)
class Task:
    """One unit of warmup work: every look of one technique, or one temporal method with
    every technique it applies to."""

    kind: str                       # "looks" or "video"
    name: str                       # technique or temporal method
    items: tuple[str, ...]          # the looks ("name[:preset]") or the techniques

    @property
    def label(self) -> str:
        return self.name if self.kind == "looks" else f"video --temporal {self.name}"

    def lines(self) -> list[str]:
        """What the task renders, one line each (``--dry-run``)."""
        if self.kind == "looks":
            return list(self.items)
        return [f"{t} (video, --temporal {self.name})" for t in self.items]


def warmup_tasks(only: str | None = None) -> list[Task]:
    """Every task, or those of the techniques named in *only* (comma-separated); a temporal
    method's task keeps the techniques of *only* it applies to."""
    from .. import registry
    from ..video.temporal import temporal_methods

    table = registry.techniques()
    names = list(table) if not only else [n.strip() for n in only.split(",") if n.strip()]
    techs = [registry.get_technique(n) for n in names]  # an unknown name: one line, the choices
    # painters first: they compile the most (the slowest tasks first keep both cores busy)
    techs.sort(key=lambda t: (t.kind != "strokes", t.name))
    # a video technique has no looks on a picture: its presets run on the video path
    tasks = [Task("looks", t.name, (t.name, *(f"{t.name}:{p}" for p in t.presets)))
             for t in techs if t.kind != "video"]
    for name, method in temporal_methods().items():
        fits = tuple(spec for t in techs if method.applies_to(t)
                     for spec in (t.name, *(f"{t.name}:{p}" for p in t.presets
                                            if t.kind == "video")))
        if not method.coherent:  # the baseline runs the technique alone: one is enough
            fits = fits[:1]
        if fits:
            tasks.append(Task("video", name, fits))
    return tasks


def _picture():
    """A small crop of scikit-image's astronaut (face, suit, flag: edges and flat areas)."""
    import cv2
    from skimage import data

    from ..image import as_float32

    img = as_float32(data.astronaut())[20:420, 60:460]
    h, w = SIZE
    return cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)


def _frames():
    """Three frames of a camera panning 2 pixels a frame across the astronaut."""
    import cv2
    from skimage import data

    from ..image import as_float32

    img = as_float32(data.astronaut())
    h, w = SIZE
    out = []
    for i in range(_FRAMES):
        crop = img[40 + 3 * i:440 + 3 * i, 50 + 3 * i:450 + 3 * i]
        out.append(cv2.resize(crop, (w, h), interpolation=cv2.INTER_AREA))
    return out


def _scratch() -> str | None:
    """Where warmup's throwaway files go: memory (``/dev/shm``) where there is one, since
    every write is ``fsync``-ed (:mod:`brushwork.io.atomic`) and a busy disk made that most of
    a warm run's time; else the system's temporary folder."""
    shm = "/dev/shm"
    return shm if os.path.isdir(shm) and os.access(shm, os.W_OK | os.X_OK) else None


def run_task(task: Task) -> tuple[str, float, float]:
    """Run *task* in this process; returns its label, the seconds it took and the seconds
    spent compiling kernels (0 when every one came from the cache)."""
    import tempfile
    from pathlib import Path

    import numpy as np

    from ..jit import compile_parallel_of_twins, compile_seconds

    t0, c0 = time.perf_counter(), compile_seconds()
    with tempfile.TemporaryDirectory(prefix="brushwork-warmup-", dir=_scratch()) as tmp:
        folder = Path(tmp)
        if task.kind == "looks":
            from ..io.images import write_image
            from ..request import RenderRequest, RunOptions
            from ..runner import run_file

            picture = _picture()
            rgb = write_image(folder / "in.png", picture)
            h, w = SIZE
            alpha = np.ones(SIZE, np.float32)
            alpha[:, : w // 3] = 0.0
            rgba = write_image(folder / "alpha.png", picture, alpha=alpha)
            for i, spec in enumerate(task.items):
                request = RenderRequest.build(spec, seed=0)
                out = folder / f"out{i}.png"
                if i == 0:  # the defaults: also with alpha, and every debug view
                    run_file(request, rgba, folder / "alpha-out.png")
                    run_file(request, rgb, out, options=RunOptions(debug_dir=str(folder / "d")))
                else:
                    run_file(request, rgb, out)
        else:
            from ..video.motion import estimate_motion
            from ..video.render_loop import is_whole_shot
            from ..video.shot import frames_shot
            from ..video.temporal import make_stylizer

            frames = _frames()
            for tech in task.items:
                stylizer = make_stylizer(tech, temporal=task.name, seed=0)
                if is_whole_shot(stylizer):  # the mask: the middle of the picture
                    h, w = SIZE
                    mask = np.zeros(SIZE, bool)
                    mask[h // 3:2 * h // 3, w // 3:2 * w // 3] = True
                    list(stylizer.render_shot(frames_shot(frames, guides={"mask": mask})))
                    continue
                stylizer.reset(frames[0])
                for prev, curr in zip(frames, frames[1:]):
                    stylizer.step(curr, estimate_motion(prev, curr))
                stylizer.set_state(stylizer.get_state())
    compile_parallel_of_twins()  # the tiny pictures ran only the serial twins (jit.sized)
    return task.label, time.perf_counter() - t0, compile_seconds() - c0


def _default_jobs() -> int:
    return max(1, min(os.cpu_count() or 1, 4))


@cli.command("warmup")
@click.option("--only", default=None, metavar="NAME,...",
              help="Only these techniques (comma-separated): their looks and their video paths.")
@click.option("--jobs", "-j", type=click.IntRange(1, 64), default=None,
              help="Processes sharing the work [default: the cores, at most 4]; 1 works in "
                   "this process.")
@click.option("--dry-run", is_flag=True,
              help="List what would be rendered, one look or video path a line, and stop.")
@click.pass_obj
def warmup_command(mode: Mode, only: str | None, jobs: int | None, dry_run: bool) -> None:
    """Compile every numba kernel now (every technique, preset and temporal method, on tiny
    pictures), so that no later run waits for it. `make demo` runs it."""
    tasks = warmup_tasks(only)  # unknown names fail before any work
    if dry_run:
        for task in tasks:
            for line in task.lines():
                click.echo(line)
        return
    jobs = min(jobs or _default_jobs(), len(tasks)) or 1
    bar = ProgressBar(mode.quiet)
    bar.DELAY = 0.0
    t0 = time.perf_counter()
    compiled = 0.0
    try:
        bar(0, len(tasks), "warming up")
        if jobs == 1:
            for i, task in enumerate(tasks, 1):
                _, _, c = run_task(task)
                compiled += c
                bar(i, len(tasks), f"warmup: {task.label}")
        else:
            compiled = _in_processes(tasks, jobs, bar)
    finally:
        bar.close()
    if not mode.quiet:
        looks = sum(len(t.items) for t in tasks if t.kind == "looks")
        paths = sum(len(t.items) for t in tasks if t.kind == "video")
        note(f"warmup: {looks} looks and {paths} video paths in {time.perf_counter() - t0:.1f} s "
             f"({compiled:.1f} s compiling, {jobs} process{'es' if jobs > 1 else ''}); every "
             "kernel is in numba's cache now")


def _worker_start() -> None:
    """A worker leaves Ctrl-C to the command (which stops the pool) rather than printing a
    traceback of its own."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _in_processes(tasks: list[Task], jobs: int, bar) -> float:
    """Run *tasks* in *jobs* fresh processes (spawned: no inherited numba or thread state),
    in order as processes come free; returns the seconds they spent compiling.  On an error,
    Ctrl-C or SIGTERM the processes are stopped at once."""
    import multiprocessing

    compiled = 0.0
    pool = multiprocessing.get_context("spawn").Pool(jobs, initializer=_worker_start)
    try:
        for i, (label, _, c) in enumerate(pool.imap_unordered(run_task, tasks), 1):
            compiled += c
            bar(i, len(tasks), f"warmup: {label}")
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
    return compiled
