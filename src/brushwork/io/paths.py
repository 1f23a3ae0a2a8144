"""Output paths checked before any work, and file errors worded in one line.

Every writer of the ``io`` room (images, image sequences, videos, stroke files through the
front ends) checks its target with :func:`check_target` before a long computation, so a bad
output path fails at once, and words an :class:`OSError` with :func:`quote_path` and
:func:`error_reason`: ``cannot write 'out.png': permission denied``.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

from ..errors import InputError

__all__ = ["quote_path", "error_reason", "check_target", "check_name_length", "same_file"]

_NAME_MAX = 255  # bytes in one file name on Linux and macOS file systems


def quote_path(path) -> str:
    """The path quoted for a one-line message; a name longer than any file system allows is
    shortened (``'aaaa...(300 characters)...aa.png'``)."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        return repr(path)
    parts = os.fsdecode(path).split(os.sep)
    return repr(os.sep.join(p if len(os.fsencode(p)) <= _NAME_MAX
                            else f"{p[:32]}...({len(p)} characters)...{p[-12:]}" for p in parts))


def check_name_length(path, verb: str) -> None:
    """Refuse, in one line, a path that names a file the file system cannot hold (a name over
    its limit: ``cannot write 'aaa...': file name too long``); *verb* is "read" or "write"."""
    try:
        os.stat(path)
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            raise InputError(f"cannot {verb} {quote_path(path)}: {error_reason(exc)}") from None
    except ValueError as exc:  # an embedded NUL
        raise InputError(f"cannot {verb} {quote_path(path)}: {error_reason(exc)}") from None


def error_reason(exc: BaseException) -> str:
    """A short one-line reason from an exception, lower-cased unless it starts with a name."""
    text = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    text = " ".join(text.split())[:150] or type(exc).__name__
    return text[0].lower() + text[1:] if text[1:2].islower() else text


def same_file(a, b: Path) -> bool:
    """Whether *a* names the file *b* (or will, for a *b* not written yet)."""
    try:
        return os.path.samefile(a, b) if b.exists() else Path(a).resolve() == b.resolve()
    except (OSError, ValueError):  # a missing source is not the output
        return False


def check_target(path, formats: dict, kind: str, sources: list, overwrite: bool) -> tuple[Path, str]:
    """The checks every output file gets; returns the path and the format its extension names.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    formats : dict
        Extension (lower case, with the dot) -> format name.
    kind : str
        Word put before "extension" in the message (``"video "``), or ``""``.
    sources : list
        The job's input files: writing over one of them is refused.
    overwrite : bool
        If False, an existing file is refused.

    Raises
    ------
    InputError
        Unknown extension; the output is one of *sources*, a folder, or exists with
        ``overwrite=False``; the folder is missing or not writable.
    """
    out = Path(os.fsdecode(path))
    where = f"cannot write {quote_path(path)}"
    fmt = formats.get(out.suffix.lower())
    if fmt is None:
        raise InputError(f"{where}: unknown {kind}extension {out.suffix!r}; use one of "
                         + ", ".join(formats))
    folder = out.parent
    try:
        if not folder.is_dir():
            raise InputError(f"{where}: folder {quote_path(folder)} does not exist"
                             if not folder.exists()
                             else f"{where}: {quote_path(folder)} is not a folder")
        if out.is_dir():
            raise InputError(f"{where}: is a folder")
    except OSError as exc:  # a name too long for the file system, a loop of links...
        raise InputError(f"{where}: {error_reason(exc)}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{where}: permission denied (folder {quote_path(folder)} is not writable)")
    for src in sources:
        if same_file(src, out):
            raise InputError(f"{where}: output path is the input")
    if not overwrite and out.exists():
        raise InputError(f"{where}: file exists (pass overwrite=True to replace it)")
    return out, fmt
