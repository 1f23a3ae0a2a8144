"""The project's numba decorators, defined once.

* ``kernel``: ``numba.njit(cache=True, fastmath=..., nogil=True)`` for serial kernels.
* ``parallel_kernel``: the same with ``parallel=True``; use ``numba.prange`` over rows.

Compiled machine code is cached on disk.  numba stores it next to the module in
``__pycache__`` when that folder is writable (an editable or user install) and otherwise in the
user-wide cache (``~/.cache/numba`` or ``$NUMBA_CACHE_DIR``), so an installed, read-only package
still compiles only once.

The threading layer is set to ``workqueue`` before numba starts its pool: with another process
busy on the second core, the default OpenMP layer made a parallel kernel 6.6x slower than one
thread on the project's 2-core machines (DESIGN.md, "Known traps").

Large NumPy temporaries are kept in the C heap rather than mapped and unmapped on every call
(glibc ``mallopt``): the pipelines allocate a dozen frame-sized arrays per frame, and with the
default settings each was a fresh ``mmap`` whose page faults and ``munmap`` TLB shoot-downs cost
a third of the run time of ``abstraction`` at 640x480 here.  Set ``BRUSHWORK_TUNE_MALLOC=0`` to
leave the allocator alone.

The first time a brushwork kernel is really compiled (not loaded from the cache) in a process,
a message goes to the ``brushwork`` logger at INFO level; the CLI shows it on stderr, so the first
run explains why it is slow.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import logging
import os
import sys
import threading
import types

__all__ = ["kernel", "parallel_kernel", "sized", "PARALLEL_ITEMS", "compile_parallel_of_twins",
           "serial_kernels", "for_thread", "prange", "compile_seconds", "numba_loaded"]

logger = logging.getLogger("brushwork")
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")  # before anyone starts numba's pool


class _Prange:
    """Stand-in for ``numba.prange`` until numba is imported: a kernel module's global
    ``prange`` is replaced by the real one when its first kernel is bound (see
    :class:`LazyKernel`).  Called from Python it is ``range``."""

    def __call__(self, *args):
        return range(*args)

    def __repr__(self) -> str:
        return "brushwork.jit.prange"


prange = _Prange()
_numba = None
_load_lock = threading.RLock()


def _load_numba():
    """Import numba once, set up as this module's docstring says (threading layer, no BLAS
    probe, the compile announcer)."""
    global _numba
    if _numba is not None:
        return _numba
    with _load_lock:
        if _numba is None:
            import numba
            from numba.core import event

            numba.config.THREADING_LAYER = "workqueue"
            _defer_blas_probe()

            class _Listener(event.Listener):  # numba's events reach the announcer below
                def on_start(self, ev):
                    _announcer.on_start(ev)

                def on_end(self, ev):
                    _announcer.on_end(ev)

            event.register("numba:compile", _Listener())
            _numba = numba
    return _numba


def numba_loaded() -> bool:
    """Whether this process has imported numba (a kernel was called, or someone imported it)."""
    return _numba is not None


def _defer_blas_probe() -> None:
    """Have numba's CPU target import ``numba.np.arraymath`` through :func:`_skip_blas_probe`
    when it first loads its lowering registries (a compile, or :func:`warm_up`), not before:
    loading a cached kernel needs neither (see :func:`_load_cached`)."""
    from numba.core import cpu

    real = cpu.CPUContext.load_additional_registries
    if getattr(real, "_brushwork", False):
        return

    def load_additional_registries(self):
        _skip_blas_probe()
        return real(self)

    load_additional_registries._brushwork = True
    cpu.CPUContext.load_additional_registries = load_additional_registries


def _skip_blas_probe() -> None:
    """Import ``numba.np.arraymath`` without its start-up probe for a BLAS.

    The probe imports ``scipy.linalg.cython_blas`` (0.2-0.3 s, a fifth of a cold ``brushwork
    run``) only to learn whether ``np.dot`` can be compiled.  scipy is a dependency, so the
    answer is yes; the real check is put back at once, and a kernel that does use linear
    algebra still runs it (and imports scipy's BLAS) when it is compiled.
    """
    if "numba.np.arraymath" in sys.modules:
        return
    import numba.np.linalg as linalg

    real = linalg.ensure_blas
    linalg.ensure_blas = lambda: None
    try:
        import numba.np.arraymath as arraymath
    finally:
        linalg.ensure_blas = real
    arraymath.ensure_blas = real


def _tune_allocator() -> bool:
    """Serve allocations up to 32 MiB from the heap and keep freed memory for reuse (glibc)."""
    if os.environ.get("BRUSHWORK_TUNE_MALLOC", "1") == "0" or not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        m_trim_threshold, m_mmap_threshold = -1, -3
        ok = libc.mallopt(m_mmap_threshold, 32 * 1024 * 1024)  # glibc's maximum on 64-bit
        ok &= libc.mallopt(m_trim_threshold, 512 * 1024 * 1024)
        return bool(ok)
    except (OSError, AttributeError):  # not glibc (musl, macOS): nothing to tune
        return False


ALLOCATOR_TUNED = _tune_allocator()

# Fast-math flags of every kernel.  No 'nnan'/'ninf': NaN checks stay honest.  No 'reassoc': with
# it LLVM may reorder float sums differently depending on what it has inlined, and a kernel
# compiled in the running process and the same kernel loaded from the disk cache were optimised
# in different contexts -- the first run of kuwahara:anisotropic differed from every later run
# by up to 1e-4 on 89 % of the pixels (likewise the flow/oriented bilaterals, structure-adaptive,
# flow-abstraction and relaxation), breaking "the same command gives the same picture".
# 'contract' (fused multiply-add) is kept: it does not depend on the inlining context here.
_FASTMATH = {"nsz", "arcp", "contract", "afn"}


_KERNEL_MODULES: set[str] = set()  # the modules declaring kernels with the decorators here
_OPTIONS: dict = {}  # each kernel's Python function -> its declared numba options


class LazyKernel:
    """A kernel compiled (or loaded from numba's cache) when it is first called.

    ``import numba`` costs 0.3-0.5 s and binding the first cached kernel as much again; a
    module that declares kernels must not pay that when it is only imported (the registry
    imports every technique's module to list them; the command line needs one).  On its first
    call the kernel becomes a ``numba.njit`` dispatcher, and its module's globals are *bound*:
    every lazy kernel and :data:`prange` in them is replaced by the real object, recursively
    through the modules those kernels live in, so numba sees dispatchers, never this wrapper,
    when it types a kernel that calls another.  Python callers may keep the wrapper: calling
    it forwards to the dispatcher; attributes (``py_func``, ``signatures``...) are the
    dispatcher's.
    """

    def __init__(self, fn, options) -> None:
        self.py_func = fn
        _KERNEL_MODULES.add(fn.__module__)
        _OPTIONS[fn] = self._options = options
        self._dispatcher = None
        functools.update_wrapper(self, fn)

    def dispatcher(self):
        """The numba dispatcher (made, and the module bound, on first use)."""
        if self._dispatcher is None:
            numba = _load_numba()
            with _load_lock:
                if self._dispatcher is None:
                    dispatcher = numba.njit(**self._options)(self.py_func)
                    _stamp_with_dependencies(dispatcher, self.py_func)
                    _load_cached(dispatcher)
                    self._dispatcher = dispatcher
                    _bind(self.py_func.__globals__, numba)
        return self._dispatcher

    def __call__(self, *args, **kwargs):
        return self.dispatcher()(*args, **kwargs)

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.dispatcher(), name)

    def __reduce__(self):  # pickled by reference, like the function it wraps
        return (_by_name, (self.py_func.__module__, self.py_func.__qualname__))

    def __repr__(self) -> str:
        return f"<lazy kernel {self.py_func.__module__}.{self.py_func.__qualname__}>"


def _load_cached(dispatcher) -> None:
    """Let *dispatcher* load its machine code from the disk cache without building numba's
    whole CPU target first.

    numba's ``Cache.load_overload`` refreshes the target context before it reads the cache:
    it imports and installs every typing and lowering registry (linear algebra, random
    generators, typed containers, datetimes...), 0.3-0.45 s of a cold ``brushwork run`` of
    1.3 s.  Rebuilding a cached kernel needs none of them -- only the runtime that its code
    calls into (``rtsys``: allocation, reference counts), which is initialised here.  A
    signature missing from the cache is compiled by numba's compiler, which refreshes the
    contexts itself.  The machine code is the same either way; only what is imported beside it
    differs.  Left as numba has it when its cache object lacks the private methods used
    (another numba version).
    """
    cache = getattr(dispatcher, "_cache", None)
    load = getattr(cache, "_load_overload", None)
    guard = getattr(cache, "_guard_against_spurious_io_errors", None)
    if load is None or guard is None:
        return
    from numba.core.runtime import rtsys

    def load_overload(sig, target_context):
        rtsys.initialize(target_context)
        with guard():
            return load(sig, target_context)

    cache.load_overload = load_overload


def _kernel_files(namespace: dict) -> set[str]:
    """The files of the modules whose kernels a module's kernels may call (and numba inline
    into them): those of the kernels declared here (lazy or bound) found in *namespace*, and
    of the modules named there that declare kernels, and theirs in turn."""
    from numba.core.dispatcher import Dispatcher

    files: set[str] = set()
    seen: set[int] = set()

    def visit(ns: dict) -> None:
        if id(ns) in seen:
            return
        seen.add(id(ns))
        for value in list(ns.values()):
            module = None
            if isinstance(value, (LazyKernel, Dispatcher)) \
                    and value.py_func.__module__ in _KERNEL_MODULES:
                module = sys.modules.get(value.py_func.__module__)
            elif isinstance(value, types.ModuleType) and value.__name__ in _KERNEL_MODULES:
                module = value
            if module is not None and getattr(module, "__file__", None):
                files.add(module.__file__)
                visit(vars(module))

    visit(namespace)
    return files


def _stamp_with_dependencies(dispatcher, py_func) -> None:
    """Make the disk cache of *dispatcher* stale when a kernel it calls changes, not only when
    its own file does.

    numba stamps a cached kernel with its own source file's time and size, but it compiles
    the kernels it calls *into* it: after an upgrade that changed ``patch_cost`` and not the
    file of the image-analogy kernels that inline it, those would run the old ``patch_cost``
    on the new data layout.  The stamp here adds the time and size of every file of
    :func:`_kernel_files`.  (Plain constants imported from another module are frozen into the
    code as well and are not covered: kernels take such values as arguments or from their
    own module.)  Left as numba has it when its cache object lacks the attribute used."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    own = getattr(cache_file, "_source_stamp", None)
    if own is None:
        return
    deps = _DEPENDENCY_STAMPS.get(py_func.__module__)
    if deps is None:  # once per module: its kernels share their globals
        found = []
        for path in sorted(_kernel_files(py_func.__globals__) - {py_func.__code__.co_filename}):
            try:
                st = os.stat(path)
            except OSError:
                continue
            found.append((os.path.basename(path), st.st_mtime, st.st_size))
        deps = _DEPENDENCY_STAMPS[py_func.__module__] = tuple(found)
    if deps:
        cache_file._source_stamp = (own, deps)


_DEPENDENCY_STAMPS: dict[str, tuple] = {}  # module -> the stamps of the kernel files it calls


_BOUND: set[int] = set()


def _bind(namespace: dict, numba) -> None:
    """Replace the lazy kernels and the prange stand-in in a module's globals by the real ones
    (and bind the brushwork modules it refers to by name, whose kernels numba resolves as
    attributes)."""
    if id(namespace) in _BOUND:
        return
    _BOUND.add(id(namespace))
    for key, value in list(namespace.items()):
        if isinstance(value, LazyKernel):
            namespace[key] = value.dispatcher()
        elif value is prange:
            namespace[key] = numba.prange
        elif isinstance(value, types.ModuleType) and value.__name__.startswith("brushwork.") \
                and any(isinstance(v, LazyKernel) for v in vars(value).values()):
            _bind(vars(value), numba)


def _by_name(module: str, qualname: str):
    import importlib

    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def kernel(fn=None, /, **options):
    """Serial nopython kernel, cached on disk, compiled or loaded on first call."""
    opts = dict(cache=True, nogil=True, fastmath=_FASTMATH)
    opts.update(options)
    if fn is None:
        return lambda f: LazyKernel(f, opts)
    return LazyKernel(fn, opts)


def parallel_kernel(fn=None, /, **options):
    """Parallel nopython kernel (``prange`` over rows), cached on disk.  Where it may be called
    with little work, call it through :func:`sized`."""
    return kernel(fn, parallel=True, **options)


# Below this many items of work (pixels, points, segments) a parallel kernel runs its serial
# twin (:func:`sized`).  A launch of numba's workqueue pool costs 0.2-0.5 ms here (its threads
# sleep between launches and are woken through the hypervisor) whatever the work, against
# 3 us for OpenMP's spinning threads, which the project cannot use (DESIGN.md: they made a
# kernel 6.6x slower beside a busy process).  In the video pipeline, where decoding, flow and
# encoding threads hold the other core, the orientation fill's 184 Jacobi sweeps a frame of
# 640 x 272 (most of them on coarse levels) took 55 ms in parallel and 10 ms serial, and the
# 16 calls a frame of bilinear sampling of carried strokes 19 ms against 1.5 ms.
PARALLEL_ITEMS = 1 << 18

_TWINS: dict = {}  # a parallel kernel's function -> (the kernel, its serial twin)
_TWINS_LOCK = threading.Lock()


def _serial_twin(k) -> LazyKernel:
    """The serial twin of the parallel kernel *k* (a lazy kernel or its dispatcher): the same
    Python function compiled without ``parallel`` (``prange`` is then ``range``), cached on disk
    under its own name (``<name>_serial``: numba keys its cache files by the function's name,
    and the two must not share them)."""
    fn = k.py_func
    entry = _TWINS.get(fn)
    if entry is None:
        with _TWINS_LOCK:
            entry = _TWINS.get(fn)
            if entry is None:
                options = dict(_OPTIONS[fn])  # as declared (a dispatcher's have numba's own)
                options.pop("parallel", None)
                copy = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_serial",
                                          fn.__defaults__, fn.__closure__)
                copy.__qualname__ = fn.__qualname__ + "_serial"
                copy.__module__, copy.__doc__ = fn.__module__, fn.__doc__
                entry = _TWINS[fn] = (k, LazyKernel(copy, options))
    return entry[1]


def compile_parallel_of_twins() -> None:
    """Compile every parallel kernel whose serial twin ran in this process, for the twin's
    signatures (and cache it on disk): ``brushwork warmup`` renders tiny pictures, which
    :func:`sized` gives to the twins only, and a user's first full-sized picture must not
    wait for the parallel kernels' compilation."""
    for k, twin in list(_TWINS.values()):
        for sig in twin.signatures:
            k.compile(sig)


_THREAD = threading.local()  # .serial: parallel kernels run their twins on this thread


@contextlib.contextmanager
def serial_kernels():
    """Within, the parallel kernels called through :func:`for_thread` or :func:`sized` run
    their serial twins on the calling thread: for work on a thread beside one that runs
    parallel kernels (numba's workqueue pool takes one caller at a time; a second one at
    once aborts the process), such as a frame's render beside the next frame's stroke
    bookkeeping (:func:`brushwork.video._pipeline.render_beside`)."""
    old = _serial_here()
    _THREAD.serial = True
    try:
        yield
    finally:
        _THREAD.serial = old


def _serial_here() -> bool:
    return getattr(_THREAD, "serial", False)


def for_thread(k):
    """The parallel kernel *k*, or its serial twin inside :func:`serial_kernels`."""
    return _serial_twin(k) if _serial_here() else k


def sized(k, items: int):
    """The parallel kernel *k* for a call with *items* items of work (pixels, points...): *k*
    itself from :data:`PARALLEL_ITEMS` on, its serial twin below (a parallel launch costs more
    than such a call's work).  Only for kernels whose twin gives the same bits, so that the
    size of a call never changes a picture: no reduction across ``prange`` iterations, and
    checked, since under the fast-math flags LLVM may vectorize the two compiles differently
    (the twins of Hertzmann's stroke growth and of the render's segment table were a
    rounding off).  tests/test_jit.py checks every kernel called through here.  Inside
    :func:`serial_kernels`, always the twin."""
    if items >= PARALLEL_ITEMS and not _serial_here():
        return k
    return _serial_twin(k)


class _CompileAnnouncer:
    """Logs once per process when a brushwork kernel is compiled rather than loaded (numba's
    compile events reach it once numba is loaded, :func:`_load_numba`)."""

    def __init__(self) -> None:
        self.announced = False
        self.seconds = 0.0
        self._depth = 0
        self._t0 = 0.0

    @staticmethod
    def _ours(data) -> bool:
        disp = (data or {}).get("dispatcher")
        module = getattr(getattr(disp, "py_func", None), "__module__", "") or ""
        return module.startswith("brushwork")

    def on_start(self, event) -> None:
        if not self._ours(event.data):
            return
        import time

        if self._depth == 0:
            self._t0 = time.perf_counter()
        self._depth += 1
        if not self.announced:
            self.announced = True
            logger.info("compiling numba kernels (first run only; later runs load them from the cache)...")
        logger.debug("compiling %s", event.data["dispatcher"].py_func.__qualname__)

    def on_end(self, event) -> None:
        if not self._ours(event.data):
            return
        import time

        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._t0


_announcer = _CompileAnnouncer()


def compile_seconds() -> float:
    """Seconds this process spent compiling brushwork kernels (0 when all came from the cache)."""
    return _announcer.seconds


def warm_up() -> None:
    """Import numba and build its CPU target (its typing and lowering registries: 0.3-0.4 s
    of the first kernel call) without compiling or running a kernel, so no thread starts:
    what a fork server does once for every worker it forks."""
    _load_numba()
    from numba.core.registry import cpu_target

    cpu_target.target_context.refresh()
    cpu_target.typing_context.refresh()
