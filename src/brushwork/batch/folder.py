"""A batch's folders: which inputs there are, where each one's output goes, which are done.

Inputs
    Every file of ``IN_DIR`` (with ``recursive``, of its sub-folders too) whose name matches
    ``pattern`` (a shell glob on the name, ``*.jpg``) and whose extension is an image's or a
    video's.  Hidden files and folders (a leading dot: job folders, the batch's own record)
    are left out, and so is ``OUT_DIR`` when it lies inside ``IN_DIR``.  Whether a file is a
    video is read from its content (:func:`brushwork.runner.is_video_input`), as ``brushwork
    run`` decides.
Outputs
    Mirrored: ``IN_DIR/a/b.jpg`` -> ``OUT_DIR/a/b.<extension>`` (default: the input's own
    image extension, ``.png`` for a format that cannot be written), a video to
    ``OUT_DIR/a/b.mp4`` (``video_format``), or with ``video_format="frames"`` to the folder
    ``OUT_DIR/a/b/`` of numbered PNGs.  Two inputs that would write one output
    (``b.jpg`` and ``b.png`` with ``extension="png"``) are both refused, each with the reason.
Done
    ``OUT_DIR/.brushwork-batch.json`` records each output written: the digest of its render
    request's identity (:meth:`~brushwork.request.RenderRequest.identity`: what the pixels
    depend on) and the input's size and SHA-256 (:func:`brushwork.video.jobs.file_fingerprint`).
    An input is skipped only when its output is there *and* both are the same -- not by name
    alone: a changed parameter, seed or input renders again; an input only touched (same
    content, another modification time) is skipped.  The record is written atomically after
    each finished output, so a killed batch keeps what it finished.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ..errors import InputError
from pydantic import field_validator

from ..params import Params, param

__all__ = ["BatchParams", "Item", "scan", "make_output_folder", "RECORD", "Records",
           "request_digest"]

RECORD = ".brushwork-batch.json"
_RECORD_FORMAT = 1


class BatchParams(Params):
    """How a batch finds its inputs, names its outputs and where it runs (never part of a
    render's identity: the pixels do not depend on it)."""

    recursive: bool = param(False, "Also take the files of IN_DIR's sub-folders (mirrored in "
                            "OUT_DIR).")
    pattern: str = param("*", "Only the files whose name matches this shell glob (e.g. "
                         "'*.jpg').")
    extension: str | None = param(
        None, "Extension of image outputs, e.g. png, jpg, tif, webp, svg (a painter's strokes); "
        "default: the input's own (png for a format that cannot be written).")
    video_format: Literal["mp4", "mov", "m4v", "frames"] = param(
        "mp4", "What a video input becomes: an H.264 file with its audio, or frames (a folder "
        "of numbered PNGs named after the input).")
    workers: int = param(1, "Worker processes on this machine (each gets a share of the "
                         "cores; 1 renders in this process).", ge=1, le=256)
    scheduler: str | None = param(
        None, "Send the work to a Dask cluster: tcp://HOST:PORT of a running dask-scheduler, or "
        "local:N to start N worker processes here.  Every worker must reach IN_DIR and "
        "OUT_DIR by the same paths (a shared folder).")
    force: bool = param(False, "Render every input again, even those already done.")

    @field_validator("scheduler")
    @classmethod
    def _address(cls, value):
        if value is None:
            return value
        spec = value.strip()
        n = spec[6:] if spec.startswith("local:") else None
        if n is not None and not (n.isdigit() and int(n) >= 1) or n is None and "://" not in spec:
            raise ValueError(f"{value!r} is not tcp://HOST:PORT or local:N (N >= 1 workers)")
        return spec


@dataclass(frozen=True)
class Item:
    """One input of a batch: *input* (absolute path), *name* (relative to IN_DIR, for
    messages), *kind* ("image" or "video"), *output* (absolute path: a file, or for frames a
    pattern ``DIR/%05d.png``) and *key* (the output relative to OUT_DIR, as recorded)."""

    input: str
    name: str
    kind: str
    output: str
    key: str

    @property
    def output_target(self) -> Path:
        """The file or folder the output is (the folder of a frame pattern)."""
        out = Path(self.output)
        return out.parent if "%" in out.name else out


def _image_suffix(path: Path, extension: str | None) -> str:
    from ..io.images import IMAGE_EXTENSIONS

    if extension is not None:
        ext = "." + extension.lower().lstrip(".")
        if ext not in IMAGE_EXTENSIONS | {".svg", ".json"}:
            raise InputError(f"batch: extension {extension!r} is not one an image can be "
                             f"written as; use one of "
                             f"{', '.join(sorted(e[1:] for e in IMAGE_EXTENSIONS))}, svg, json")
        return ext
    suffix = path.suffix.lower()
    return suffix if suffix in IMAGE_EXTENSIONS else ".png"


def _candidates(root: Path, out_dir: Path, pattern: str, recursive: bool):
    from ..io.images import IMAGE_EXTENSIONS
    from ..runner import VIDEO_SUFFIXES

    known = IMAGE_EXTENSIONS | VIDEO_SUFFIXES | {".gif", ".jpe", ".jfif"}
    out_dir = out_dir.resolve()
    for folder, dirs, files in os.walk(root):
        here = Path(folder)
        dirs[:] = sorted(d for d in dirs if not d.startswith(".")
                         and (here / d).resolve() != out_dir) if recursive else []
        for f in sorted(files):
            if f.startswith(".") or not fnmatch.fnmatch(f, pattern):
                continue
            if Path(f).suffix.lower() in known:
                yield here / f


def scan(in_dir, out_dir, params: BatchParams) -> tuple[list[Item], dict[str, str]]:
    """The batch's inputs, in name order, and the refused ones (name -> one-line reason:
    outputs that collide).

    Raises
    ------
    InputError
        IN_DIR is not a folder, OUT_DIR is a file or IN_DIR itself, or an extension is
        unknown.
    """
    from ..runner import is_video_input

    root, out = Path(os.fsdecode(in_dir)), Path(os.fsdecode(out_dir))
    if not root.is_dir():
        raise InputError(f"batch: cannot read '{root}': "
                         f"{'not a folder' if root.exists() else 'no such folder'}")
    if out.exists() and not out.is_dir():
        raise InputError(f"batch: cannot write into '{out}': it is a file, not a folder")
    if out.exists() and out.resolve() == root.resolve():  # the outputs would be next inputs
        raise InputError(f"batch: OUT_DIR '{out}' is IN_DIR: give another folder (a folder "
                         "inside IN_DIR is fine: it is left out of the inputs)")
    items, owners, refused = [], {}, {}
    for path in _candidates(root, out, params.pattern, params.recursive):
        rel = path.relative_to(root)
        kind = "video" if is_video_input(path) else "image"
        if kind == "video" and params.video_format == "frames":
            key = rel.with_suffix("").as_posix()
            target = out / key / "%05d.png"
        elif kind == "video":
            key = rel.with_suffix("." + params.video_format).as_posix()
            target = out / key
        else:
            key = rel.with_suffix(_image_suffix(rel, params.extension)).as_posix()
            target = out / key
        item = Item(os.path.abspath(path), rel.as_posix(), kind, os.path.abspath(target), key)
        if key in owners:
            other = owners[key]
            refused[item.name] = (f"its output {key} is also {other.name}'s: give another "
                                  "--extension or render them apart")
            refused.setdefault(other.name, f"its output {key} is also {item.name}'s: give "
                                           "another --extension or render them apart")
            continue
        owners[key] = item
        items.append(item)
    items = sorted((i for i in items if i.name not in refused), key=lambda i: i.name)
    return items, refused


def make_output_folder(out_dir) -> Path:
    """OUT_DIR, made if needed and checked writable once, before any work: one line (an
    :class:`InputError`) instead of every file failing on its own."""
    from ..io.paths import error_reason

    out = Path(os.fsdecode(out_dir))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"batch: cannot make the folder '{out}': {error_reason(exc)}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"batch: cannot write into '{out}': permission denied")
    return out


def request_digest(request) -> str:
    """SHA-256 of a request's identity (canonical JSON)."""
    text = json.dumps(request.identity(), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _content(fingerprint: dict) -> dict:
    return {"size": fingerprint["size"], "sha256": fingerprint["sha256"]}


def _output_size(target: Path) -> int | None:
    """Bytes of an output file, or frames in an output folder; None if it is not there."""
    try:
        if target.is_dir():
            return sum(1 for p in target.iterdir() if p.suffix == ".png")
        return target.stat().st_size if target.is_file() else None
    except OSError:
        return None


class Records:
    """The record of finished outputs in ``OUT_DIR`` (see the module's docstring)."""

    def __init__(self, out_dir):
        self.path = Path(os.fsdecode(out_dir)) / RECORD
        self.entries: dict[str, dict] = {}
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
        except FileNotFoundError:  # a first batch into this folder
            return
        except (OSError, ValueError) as exc:  # unreadable: everything is rendered (and recorded) again
            logging.getLogger("brushwork").warning("batch: ignoring %s (%s): every file is "
                                                   "rendered again", self.path, exc)
            return
        if isinstance(data, dict) and data.get("format") == _RECORD_FORMAT:
            self.entries = dict(data.get("outputs") or {})

    def is_done(self, item: Item, digest: str, fingerprint: dict) -> bool:
        """Whether *item*'s output is there, from this request and this input's content."""
        entry = self.entries.get(item.key)
        return (isinstance(entry, dict) and entry.get("request") == digest
                and entry.get("input") == _content(fingerprint)
                and entry.get("output_size") is not None
                and entry.get("output_size") == _output_size(item.output_target))

    def mark(self, item: Item, digest: str, fingerprint: dict) -> None:
        """Record *item* as done and write the record (atomically)."""
        from ..io.atomic import atomic_write_bytes

        self.entries[item.key] = {"request": digest, "input": _content(fingerprint),
                                  "source": item.name,
                                  "output_size": _output_size(item.output_target)}
        data = {"format": _RECORD_FORMAT, "outputs": dict(sorted(self.entries.items()))}
        try:
            atomic_write_bytes(self.path, (json.dumps(data, indent=1) + "\n").encode())
        except OSError as exc:
            raise InputError(f"cannot write '{self.path}': {exc.strerror or exc}") from None
