"""Where a batch's tasks run: one small interface, two executors.

:class:`Executor` is all the batch needs: ``submit(fn, *args, key=...)`` returns a future
(``result()`` gives the value or raises the task's error), ``wait(futures)`` blocks until at
least one of them is finished and returns those that are, ``close()`` lets go.

* :class:`LocalPool` -- this machine: with one worker the tasks run in this process, one at a
  time, in the order submitted; with more, in a pool of processes
  (:class:`concurrent.futures.ProcessPoolExecutor`) forked from multiprocessing's fork
  server, which has numba and the driver imported once (the server stays, idle, as long as
  the calling process).
* :class:`DaskExecutor` -- a Dask distributed cluster (``tcp://HOST:PORT``), or a
  ``LocalCluster`` of N worker processes started here (``local:N``).  Dask schedules; a
  task whose worker dies is run again on another worker by Dask itself (a shot's render is
  idempotent: finished chunks are kept in the job folder, a half-written one is redone).

No scheduling of our own beyond that: the batch submits what is ready (an image; a video's
plan; its shots once planned; its assembly once they are all done).

Threads
    Each worker process gets ``cores // workers`` threads for numba and OpenCV
    (``NUMBA_NUM_THREADS``, ``OMP_NUM_THREADS``, ``cv2.setNumThreads``), set before either
    is imported: N processes each using every core would fight over them.  Thread counts do
    not change the frames (numba's kernels are parallel over rows).  A worker process runs
    one brushwork task at a time (numba's workqueue layer takes one caller at a time), so
    start a cluster's workers with one thread each and as many processes as you like:
    ``dask-worker tcp://HOST:8786 --nworkers 8 --nthreads 1``.
"""

from __future__ import annotations

import abc
import logging
import os
import threading
import uuid
from concurrent.futures import FIRST_COMPLETED, Future
from typing import Any, Callable

from ..errors import ParameterError

__all__ = ["Executor", "LocalPool", "DaskExecutor", "make_executor", "worker_threads",
           "usable_cores", "start_fork_server"]


def usable_cores() -> int:
    """Cores this process may run on (its affinity: a container's or ``taskset``'s share)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def worker_threads(workers: int) -> int:
    """Threads each of *workers* processes on this machine gets."""
    return max(1, usable_cores() // max(workers, 1))


def _thread_env(threads: int) -> dict[str, str]:
    return {"NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads),
            "OPENBLAS_NUM_THREADS": str(threads)}


# What a pool's processes import once, in the fork server they are forked from (numba, PyAV,
# OpenCV and brushwork: 0.5-0.8 s): each worker starts with it loaded instead of loading it anew.
_PRELOAD = ["brushwork.batch.preload"]


def start_fork_server() -> bool:
    """Start the local pool's fork server now, if this platform has one (False if not).

    It loads :mod:`brushwork.batch.preload` (about a second) on a core of its own, and the
    first worker waits for it; the command line calls this as soon as it sees ``--workers``
    above 1, so the loading overlaps the command's own start-up instead of following it.
    Calling it again does nothing.
    """
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    from multiprocessing import forkserver

    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(_PRELOAD)
    forkserver.ensure_running()
    return True


def _init_worker(threads: int) -> None:
    """A pool process's start: its share of the cores."""
    os.environ.update(_thread_env(threads))  # for what is not imported yet (OpenMP, BLAS)


def _set_threads(threads: int | None) -> None:
    """numba's and OpenCV's threads for the tasks of this thread (numba: loaded already in a
    forked worker, so its environment variable would come too late)."""
    import sys

    if threads is None:
        return
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    import cv2

    cv2.setNumThreads(threads)


_ONE_AT_A_TIME = threading.Lock()


def _call(fn, args, threads: int | None):
    """Run a task in a worker, with OpenCV's threads set to the worker's share (left alone
    on a remote cluster's workers: None).  One task at a time per process: numba's workqueue
    threading layer (:mod:`brushwork.jit`) must not be entered by two threads at once, as a
    Dask worker started with several threads would."""
    with _ONE_AT_A_TIME:
        _set_threads(threads)
        return fn(*args)


class Executor(abc.ABC):
    """Runs a batch's tasks (see the module's docstring)."""

    workers: int = 1
    name: str = "executor"

    @abc.abstractmethod
    def submit(self, fn: Callable, /, *args: Any, key: str) -> Any:
        """Start ``fn(*args)``; *key* names the task (unique within the batch)."""

    @abc.abstractmethod
    def wait(self, futures) -> set:
        """Block until one of *futures* (a non-empty collection) is finished; return the
        finished ones."""

    @abc.abstractmethod
    def close(self, cancel: bool = False) -> None:
        """Let go of the workers (with *cancel*, drop the tasks not started)."""

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *rest) -> None:
        self.close(cancel=exc_type is not None)


class _Deferred(Future):
    """A task of the one-worker pool: run when the batch waits for it."""

    def __init__(self, fn, args):
        super().__init__()
        self.call = (fn, args)


class LocalPool(Executor):
    """This machine's cores: in this process (*workers* = 1) or a process pool."""

    name = "local"

    def __init__(self, workers: int = 1):
        if not isinstance(workers, int) or workers < 1:
            raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = workers
        self._pool = None
        self._queue: list[_Deferred] = []
        if workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # Forked from a fork server (one thread, numba imported, no kernel run: safe to
            # fork), not from this process, whose threads a fork would copy half-way; spawn
            # where there is no fork server (every worker then imports everything itself).
            if start_fork_server():
                context = multiprocessing.get_context("forkserver")
            else:
                context = multiprocessing.get_context("spawn")
            self._threads = worker_threads(workers)
            self._pool = ProcessPoolExecutor(workers, mp_context=context,
                                             initializer=_init_worker, initargs=(self._threads,))

    def submit(self, fn, /, *args, key: str):
        if self._pool is not None:
            return self._pool.submit(_call, fn, args, self._threads)
        task = _Deferred(fn, args)
        self._queue.append(task)
        return task

    def wait(self, futures) -> set:
        futures = set(futures)
        if self._pool is not None:
            from concurrent.futures import wait

            return set(wait(futures, return_when=FIRST_COMPLETED).done)
        done = {f for f in futures if f.done()}
        if done:
            return done
        task = next(t for t in self._queue if t in futures)
        self._queue.remove(task)
        fn, args = task.call
        try:
            task.set_result(fn(*args))
        except Exception as exc:  # the task's failure, given back like a pool's
            task.set_exception(exc)
        return {task}

    def close(self, cancel: bool = False) -> None:
        """Wait for the pool's processes to end; with *cancel* (an error, Ctrl-C, SIGTERM)
        stop them at once: a video's finished chunks stay in its job folder."""
        self._queue.clear()
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if cancel:
            # the stdlib pool can only wait for running tasks; its processes are ours to end
            for process in list(getattr(pool, "_processes", {}).values()):
                if process.is_alive():
                    process.terminate()
        pool.shutdown(wait=True, cancel_futures=cancel)


class DaskExecutor(Executor):
    """A Dask distributed cluster: ``tcp://HOST:PORT`` (a running scheduler) or ``local:N``
    (a ``LocalCluster`` of N single-threaded worker processes, closed with the executor).

    Raises
    ------
    ParameterError
        A scheduler address that is neither, or dask.distributed not installed.
    InputError
        The scheduler cannot be reached.
    """

    name = "dask"

    def __init__(self, scheduler: str, *, timeout: float = 10.0):  # a scheduler answers in ms
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ParameterError("--scheduler needs dask.distributed: pip install "
                                 "'brushwork[cluster]'") from None
        self.cluster, self._threads = None, None
        self._token = uuid.uuid4().hex[:12]
        spec = str(scheduler).strip()
        if spec.startswith("local:"):
            try:
                n = int(spec.split(":", 1)[1])
            except ValueError:
                n = 0
            if n < 1:
                raise ParameterError(f"scheduler {spec!r}: local:N needs N >= 1 workers")
            threads = self._threads = worker_threads(n)
            # no dashboard, any free port: nothing is left listening after close()
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        dashboard_address=None, scheduler_port=0,
                                        env=_thread_env(threads), silence_logs=logging.ERROR)
            address = self.cluster.scheduler_address
        elif "://" in spec:
            address = spec
        else:
            raise ParameterError(f"scheduler {spec!r} is not tcp://HOST:PORT or local:N")
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except OSError as exc:
            if self.cluster is not None:
                self.cluster.close()
            from ..errors import InputError

            raise InputError(f"cannot reach the Dask scheduler at {address} (waited "
                             f"{timeout:g} s): {exc}") from None
        self.address = address
        self.workers = max(len(self.client.scheduler_info().get("workers", {})), 1)

    def submit(self, fn, /, *args, key: str):
        return self.client.submit(_call, fn, args, self._threads,
                                  key=f"brushwork-{key}-{self._token}", pure=False)

    def wait(self, futures) -> set:
        from distributed import as_completed

        futures = list(futures)
        done = {f for f in futures if f.done()}
        if not done:
            next(iter(as_completed(futures, loop=self.client.loop)))
            done = {f for f in futures if f.done()}
        return done

    def close(self, cancel: bool = False) -> None:
        client, self.client = getattr(self, "client", None), None
        if client is not None:
            client.close()
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None


def make_executor(workers: int = 1, scheduler: str | None = None) -> Executor:
    """:class:`DaskExecutor` when a *scheduler* is given, else :class:`LocalPool`."""
    if scheduler:
        return DaskExecutor(scheduler)
    return LocalPool(workers)
