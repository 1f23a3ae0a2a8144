"""Atomic file writes: the one place brushwork replaces a file so that it is never half-written.

Every output (images, stroke files and SVG, video chunks and files, job manifests and states)
is written the same way: into a hidden temporary file in the target's own folder (a rename
within one file system is atomic; a temporary file elsewhere would make it a copy), flushed
and ``fsync``-ed, renamed over the target with :func:`os.replace`, and then the folder itself
is ``fsync``-ed so that the rename survives a crash (best effort: some file systems refuse).
On any failure the temporary file is removed and the target keeps its old content.

Three forms, for three kinds of writer:

* :func:`atomic_write_bytes` / :func:`atomic_write_text` when the content is in memory;
* :func:`atomic_path`, a context manager yielding the temporary path, when a library writes
  the file itself (``np.savez``, PyAV) inside one block;
* :func:`temporary_path` and :func:`commit` when opening and finishing are separate calls
  (a video writer opened in ``__init__`` and closed in ``close``).

Temporary files are created with mode ``0o644`` minus the umask (``os.open`` applies it; a
``mkstemp`` file would be ``0o600``), with ``O_EXCL`` so two writers never share one.  Errors
are the :class:`OSError` of the failing call: callers word them for their users.  This module
imports only the standard library, so the stroke model can use it and still import cheaply.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_path", "temporary_path", "commit",
           "fsync_folder"]

_NAME_LIMIT = 100  # characters of the target's name kept in the temporary name (NAME_MAX is 255)


def temporary_path(path) -> Path:
    """A fresh hidden name beside *path*: ``.<name>.<16 hex digits>.tmp`` in the same folder."""
    out = Path(os.fsdecode(path))
    return out.parent / f".{out.name[:_NAME_LIMIT]}.{secrets.token_hex(8)}.tmp"


def fsync_folder(folder) -> None:
    """Make the entries of *folder* (a rename into it) durable; best effort, never raises."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    with contextlib.suppress(OSError):
        os.fsync(fd)
    os.close(fd)


def commit(tmp, path) -> Path:
    """Finish a temporary file written by someone else: ``fsync`` it, rename it over *path*,
    ``fsync`` the folder.  Returns *path* as a :class:`~pathlib.Path`; on failure *tmp* is
    left for the caller to remove (it may still want to report or retry)."""
    out = Path(os.fsdecode(path))
    with open(tmp, "rb+") as f:
        os.fsync(f.fileno())
    os.replace(tmp, out)
    fsync_folder(out.parent)
    return out


def _remove(tmp: Path) -> None:
    with contextlib.suppress(OSError):
        os.unlink(tmp)


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write *data* to *path* atomically (see the module); returns *path* as a Path.

    Raises
    ------
    OSError
        From creating, writing or renaming the temporary file (which is then removed), e.g.
        :class:`PermissionError`, :class:`IsADirectoryError`, :class:`FileNotFoundError` for a
        missing folder.
    """
    out = Path(os.fsdecode(path))
    tmp = temporary_path(out)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o644)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out)
    except BaseException:
        _remove(tmp)
        raise
    fsync_folder(out.parent)
    return out


def atomic_write_text(path, text: str) -> Path:
    """:func:`atomic_write_bytes` of *text* encoded as UTF-8, newlines written as given."""
    return atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a temporary path beside *path* for a library to write; commit it on a clean exit.

    ::

        with atomic_path(out) as tmp:
            container = av.open(os.fspath(tmp), "w", format="mp4")
            ...                                    # mux the streams
            container.close()

    The file must exist when the block ends (the writer created it).  If the block raises,
    or the commit fails, the temporary file is removed and the exception propagates.
    """
    tmp = temporary_path(path)
    try:
        yield tmp
        commit(tmp, path)
    except BaseException:
        _remove(tmp)
        raise
