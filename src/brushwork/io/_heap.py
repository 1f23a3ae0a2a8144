"""Filled heap allocations around the H.264 encoder's calls, so that the same frames make the
same file.

libx264 as PyAV bundles it reads memory it has not written (valgrind finds thousands of reads
of uninitialised values a frame in it), and what it reads there changes what it encodes: the
same frames, encoded in a process whose heap held other things before, decoded to other
pictures (seen on the stylizer's own thread, where the render's arrays had come and gone:
two renders of one request gave two MP4 files, 0.2 apart in places).  glibc's ``M_PERTURB``
fills every block the allocator hands out with one byte, so whatever the encoder reads
unwritten is the same in every run (with ``MALLOC_PERTURB_=165`` in the environment, the
renders that had differed were all identical).

It is switched on only while a writer is inside the encoder (it costs a ``memset`` of every
allocation: 2-8 % of a whole render when left on), counted so that writers in two threads
do not switch it off under each other.  Elsewhere than glibc it is a no-op.
"""

from __future__ import annotations

import contextlib
import ctypes
import sys
import threading

__all__ = ["filled_allocations"]

_M_PERTURB = -6  # glibc's malloc.h
_FILL = 0x5A  # any byte but 0 (which means off)


def _find_mallopt():
    if not sys.platform.startswith("linux"):
        return None
    try:
        fn = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc
        return None
    fn.argtypes, fn.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return fn


_MALLOPT = _find_mallopt()
_LOCK = threading.Lock()
_USERS = 0


@contextlib.contextmanager
def filled_allocations():
    """Inside, every heap block malloc hands out starts filled with one byte (see above)."""
    global _USERS
    if _MALLOPT is None:
        yield
        return
    with _LOCK:
        _USERS += 1
        if _USERS == 1:
            _MALLOPT(_M_PERTURB, _FILL)
    try:
        yield
    finally:
        with _LOCK:
            _USERS -= 1
            if _USERS == 0:
                _MALLOPT(_M_PERTURB, 0)
