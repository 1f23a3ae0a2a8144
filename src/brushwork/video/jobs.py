"""Render jobs: a folder of finished chunks, so a killed render resumes and shots can be
rendered apart (in another process, on another machine) and in any order.

Layout of a job folder (by default hidden next to the output, ``.OUT.mp4.brushwork-job``)::

    manifest.json      the render's identity and its plan (frames, cuts, shots, chunks),
                       written once by the plan step, atomically
    lock               flock()ed: exclusively while planning or assembling, shared while
                       shots are rendered
    shot-000002.lock   flock()ed exclusively while shot 2 is rendered (one renderer a shot)
    chunk-000003.mp4   chunk 3 as H.264 (video outputs), written atomically by VideoWriter
    chunk-000003/      ... or as numbered PNGs (image-sequence outputs); a side chunk (a
                       segment's lead or tail, for its seam's cross-fade) is always a
                       folder of 16-bit PNGs
    chunk-000003.json  the record that chunk 3 is finished: its frames, resets and state file
                       (also of a seam's cross-fade, made by the assembly: shot -1)
    state-000003.npz   what the frame after chunk 3 depends on (the stylizer's state and the
                       previous original frame): only while the rest of its shot is not done

Identity
    The manifest's ``identity`` holds everything the frames depend on: the input's
    fingerprint (:func:`input_fingerprint`), the render request's identity (technique,
    parameters, seed, temporal method and its parameters, flow, cuts, chunking, encoder),
    the frame range, the output kind and the brushwork and PyAV versions.  A job is continued
    only when ``resume`` is asked *and* the identity is equal; otherwise its chunks are
    deleted and the render starts over (the log says why), so stale work is never reused.
Commit order
    A chunk's frames are closed into their file (atomic rename), then its state is written
    (temporary file, fsync, rename), then its record (same).  A kill at any point leaves
    either no record (the chunk is redone) or a record with all its files; files that no
    record names are removed when the folder is next planned, or the shot next rendered.
Safety
    A folder that exists, is not empty and holds no brushwork manifest is never touched (an
    error instead).  The input is only read.
"""

from __future__ import annotations

import contextlib
import hashlib
import io as _io
import json
import logging
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..io.atomic import atomic_write_bytes

__all__ = ["Job", "default_job_dir", "input_fingerprint", "file_fingerprint", "save_state",
           "load_state", "JOB_FORMAT"]

JOB_FORMAT = 3  # 2: a plan in the manifest, one record file per chunk; 3: side chunks and
# seams of split shots (the chunks of a split shot are numbered otherwise)
_MANIFEST = "manifest.json"
_SAMPLE = 1 << 20  # bytes hashed at each end of a large input
log = logging.getLogger("brushwork")


def _q(path) -> str:
    return f"'{os.fsdecode(path)}'"


def default_job_dir(output) -> Path:
    """The hidden job folder next to *output*: ``.NAME.brushwork-job``."""
    out = Path(os.fsdecode(output))
    return out.parent / f".{(out.name or 'frames').replace('%', '_')}.brushwork-job"


def _file_print(path: Path) -> dict[str, Any]:
    st = path.stat()
    h = hashlib.sha256()
    with open(path, "rb") as f:
        if st.st_size <= 4 * _SAMPLE:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        else:
            h.update(f.read(_SAMPLE))
            f.seek(st.st_size // 2)
            h.update(f.read(_SAMPLE))
            f.seek(st.st_size - _SAMPLE)
            h.update(f.read(_SAMPLE))
    return {"name": path.name, "size": st.st_size, "mtime_ns": st.st_mtime_ns,
            "sha256": h.hexdigest()}


def file_fingerprint(path) -> dict[str, Any]:
    """One file's name, size, modification time and SHA-256 (of its first, middle and last
    MiB when over 4 MiB): what a batch compares to skip an input already rendered."""
    try:
        return _file_print(Path(os.fsdecode(path)))
    except OSError as exc:
        raise InputError(f"cannot read {_q(path)}: {exc.strerror or exc}") from exc


def input_fingerprint(reader) -> dict[str, Any]:
    """What identifies an input without reading all of it: for a file, its size, modification
    time and the SHA-256 of its content (of the first, middle and last MiB when over 4 MiB);
    for an image sequence, the same for the first and last frame of the range plus every
    frame's name, size and modification time."""
    files = getattr(reader, "files", None)
    try:
        if files is None:
            return {"path": os.path.abspath(reader.path), **_file_print(Path(reader.path))}
        listing = hashlib.sha256()
        for p in files:
            st = p.stat()
            listing.update(f"{p.name}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
        return {"path": os.path.abspath(reader.path), "frames": len(files),
                "listing": listing.hexdigest(), "first": _file_print(Path(files[0])),
                "last": _file_print(Path(files[-1]))}
    except OSError as exc:
        raise InputError(f"cannot read {_q(reader.path)}: {exc.strerror or exc}") from exc


def _flatten(value, arrays: dict[str, np.ndarray], key: str):
    if isinstance(value, np.ndarray):
        arrays[key] = value
        return {"__array__": key}
    if isinstance(value, dict):
        return {str(k): _flatten(v, arrays, f"{key}/{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_flatten(v, arrays, f"{key}/{i}") for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"state value of type {type(value).__name__} at {key!r} cannot be saved")


def _unflatten(value, arrays):
    if isinstance(value, dict):
        if set(value) == {"__array__"}:
            return arrays[value["__array__"]]
        return {k: _unflatten(v, arrays) for k, v in value.items()}
    if isinstance(value, list):
        return [_unflatten(v, arrays) for v in value]
    return value


def save_state(path, state: dict[str, Any]) -> None:
    """Write a state (nested dicts/lists of arrays and JSON values) to one ``.npz``, atomically."""
    arrays: dict[str, np.ndarray] = {}
    tree = _flatten(state, arrays, "")
    buf = _io.BytesIO()
    payload = {f"a{i}": a for i, a in enumerate(arrays.values())}
    names = dict(zip(arrays, payload))
    text = json.dumps({"tree": tree, "names": names}).encode()
    np.savez(buf, __json__=np.frombuffer(text, np.uint8), **payload)
    atomic_write_bytes(Path(path), buf.getvalue())


def load_state(path) -> dict[str, Any]:
    """Read a state written by :func:`save_state` (arrays come back bit for bit)."""
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(z["__json__"].tobytes())
        arrays = {k: z[v] for k, v in meta["names"].items()}
    return _unflatten(meta["tree"], arrays)


def _normal(value):
    return json.loads(json.dumps(value, sort_keys=True, default=str))


class Job:
    """A render's job folder (see the module's docstring).

    Open it with :meth:`open` (the plan step: may start over) or :meth:`attach` (a shot's
    renderer: never deletes finished work).

    Attributes
    ----------
    folder : pathlib.Path
    identity : dict
    plan : dict or None
        The plan stored by :meth:`set_plan` (None in a folder that was just started).
    video : bool
        Chunks are H.264 files (True) or folders of PNG frames (False).
    note : str or None
        Why finished work was not reused, when it was not.
    """

    def __init__(self, folder, identity: dict, *, video: bool = True):
        self.folder = Path(os.fsdecode(folder))
        self.identity = _normal(identity)
        self.video = video
        self.plan: dict | None = None
        self.note: str | None = None
        self._lock = None
        self._shot_locks: dict[int, Any] = {}

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(cls, folder, identity: dict, *, resume: bool, video: bool = True) -> "Job":
        """Take the folder exclusively: keep its finished chunks if *resume* and the identity
        is equal, else start over; remove files that no finished chunk names."""
        job = cls(folder, identity, video=video)
        job._open_folder(create=True)
        job._flock(exclusive=True)
        try:
            old = job._read_manifest()
            done = job.records()
            if old is not None and old.get("identity") == job.identity and resume:
                job.plan = old.get("plan")
            elif old is not None and done:
                if not resume:
                    job.note = "--resume was not given"
                elif not old:
                    job.note = job.note or "its format changed"
                else:
                    diff = sorted(k for k in set(old.get("identity", {})) | set(job.identity)
                                  if old.get("identity", {}).get(k) != job.identity.get(k))
                    job.note = f"{', '.join(diff) or 'its format'} changed"
            if job.note:
                frames = sum(r["stop"] - r["start"] for r in done.values())
                log.info("job folder %s: starting over, not reusing %d finished frames (%s)",
                         _q(job.folder), frames, job.note)
            if job.plan is None:
                job._write_manifest()
            job._sweep(keep_records=job.plan is not None)
        except BaseException:
            job.close()
            raise
        return job

    @classmethod
    def attach(cls, folder, identity: dict, *, video: bool = True,
               exclusive: bool = False) -> "Job":
        """Join a planned job to render some of its shots (a shared lock), or to assemble it
        (*exclusive*); never deletes finished work."""
        job = cls(folder, identity, video=video)
        job._open_folder(create=False)
        job._flock(exclusive=exclusive)
        old = job._read_manifest()
        if not old or old.get("identity") != job.identity or old.get("plan") is None:
            job.close()
            raise InputError(f"cannot use job folder {_q(job.folder)}: it holds no plan of this "
                             "render (plan it first)")
        job.plan = old["plan"]
        return job

    @classmethod
    def stored_plan(cls, folder, identity: dict) -> dict | None:
        """The plan a job folder holds for this *identity*, read without taking the folder
        (None: no such folder, another render's, or not planned yet).  Its manifest is only
        ever replaced whole, so a read never sees half of one."""
        job = cls(folder, identity)
        try:
            old = job._read_manifest()
        except OSError:
            return None
        if not old or old.get("identity") != job.identity:
            return None
        return old.get("plan")

    def _open_folder(self, create: bool) -> None:
        f = self.folder
        try:
            if f.exists() and not f.is_dir():
                raise InputError(f"cannot use job folder {_q(f)}: it is a file")
            if f.is_dir() and any(f.iterdir()) and not (f / _MANIFEST).exists():
                raise InputError(f"cannot use job folder {_q(f)}: it holds files that are not a "
                                 "brushwork job")
            if not f.exists():
                if not create:
                    raise InputError(f"cannot use job folder {_q(f)}: no such folder")
                f.mkdir(parents=False)
            self._lock = open(f / "lock", "a+b")
        except InputError:
            raise
        except OSError as exc:
            raise InputError(f"cannot use job folder {_q(f)}: {exc.strerror or exc}") from exc

    def _flock(self, exclusive: bool) -> None:
        import fcntl

        try:
            fcntl.flock(self._lock.fileno(),
                        (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | fcntl.LOCK_NB)
        except OSError:
            self.close()
            raise InputError(f"cannot use job folder {_q(self.folder)}: another render is using "
                             "it") from None

    def share(self) -> None:
        """Turn the exclusive lock of :meth:`open` into a shared one (shots may be rendered
        by other processes while this one renders too)."""
        self._flock(exclusive=False)

    def _read_manifest(self) -> dict | None:
        p = self.folder / _MANIFEST
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            self.note = "its manifest is unreadable"
            return {}
        return data if isinstance(data, dict) and data.get("format") == JOB_FORMAT else {}

    def _write_manifest(self) -> None:
        data = {"format": JOB_FORMAT, "identity": self.identity, "plan": self.plan}
        atomic_write_bytes(self.folder / _MANIFEST, json.dumps(data, indent=1).encode())

    def set_plan(self, plan: dict) -> None:
        """Store the render's plan (JSON values) in the manifest."""
        self.plan = _normal(plan)
        self._write_manifest()

    def _sweep(self, keep_records: bool) -> None:
        """Remove every file that no finished chunk names (all of them unless *keep_records*)."""
        records = self.records() if keep_records else {}
        keep = {_MANIFEST, "lock"}
        for r in records.values():
            keep |= {r["file"], _record_name(r["index"])} | ({r["state"]} if r["state"] else set())
        # (a state whose chunk's successor is finished is kept too: harmless, and it is
        # dropped by the next commit of its shot)
        for p in self.folder.iterdir():
            if p.name not in keep and not p.name.endswith(".lock"):
                _remove(p)

    # ------------------------------------------------------------------ chunks
    def records(self) -> dict[int, dict]:
        """The finished chunks by index: ``index``, ``shot``, ``start``, ``stop``
        (range-relative frames), ``file``, ``state`` (None at a shot's end; removed once the
        shot's next chunk is finished: see :meth:`has_state`), ``resets``."""
        out = {}
        for p in self.folder.glob("chunk-*.json"):
            try:
                r = json.loads(p.read_text(encoding="utf-8"))
                if (self.folder / r["file"]).exists():  # its state goes once the next is done
                    out[int(r["index"])] = r
            except (OSError, ValueError, KeyError, TypeError):
                continue  # a record being replaced or broken: the chunk is redone
        return dict(sorted(out.items()))

    def lock_shot(self, shot: int) -> None:
        """Take shot *shot* for this process (error if another renders it)."""
        import fcntl

        f = open(self.folder / f"shot-{shot:06d}.lock", "a+b")
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            raise InputError(f"cannot render shot {shot} of job folder {_q(self.folder)}: "
                             "another process is rendering it") from None
        self._shot_locks[shot] = f

    def unlock_shot(self, shot: int) -> None:
        f = self._shot_locks.pop(shot, None)
        if f is not None:
            with contextlib.suppress(OSError):
                f.close()

    def clear_chunks(self, indices) -> None:
        """Remove whatever unfinished chunks *indices* left (a killed renderer's files)."""
        done = self.records()
        for i in indices:
            if i not in done:
                for name in (_chunk_name(i, True), _chunk_name(i, False), f"state-{i:06d}.npz",
                             _record_name(i)):
                    _remove(self.folder / name)

    def has_state(self, index: int) -> bool:
        """Whether the state after chunk *index* is still in the folder."""
        return (self.folder / f"state-{index:06d}.npz").exists()

    def state(self, index: int) -> dict[str, Any]:
        """The state saved after finished chunk *index*."""
        try:
            return load_state(self.folder / f"state-{index:06d}.npz")
        except (OSError, ValueError, KeyError) as exc:
            raise InputError(f"cannot resume from job folder {_q(self.folder)}: its state is "
                             f"unreadable ({exc}); run without --resume") from exc

    def chunk_target(self, index: int, *, lossless: bool = False) -> Path:
        """Where chunk *index* is written: an ``.mp4`` path or a frame pattern in a folder
        (always a folder when *lossless*: PNG frames)."""
        if self.video and not lossless:
            return self.folder / _chunk_name(index, True)  # replaced atomically when closed
        d = self.folder / _chunk_name(index, False)
        if d.exists():  # a finished chunk written again: unrecorded until it is committed
            _remove(self.folder / _record_name(index))
            shutil.rmtree(d)
        d.mkdir()
        return d / "%05d.png"

    def commit(self, index: int, shot: int, start: int, stop: int, state: dict | None,
               resets: list[int], drop: int | None = None, *, lossless: bool = False) -> None:
        """Record chunk *index* of *shot* (frames *start* .. *stop* - 1, already written) with
        the *state* after its last frame (None at the end of a shot); then remove the state
        of chunk *drop* (the shot's previous chunk), no longer needed.  *lossless*: the chunk
        is a folder of PNG frames (:meth:`chunk_target`) whatever the output."""
        state_name = None
        if state is not None:
            state_name = f"state-{index:06d}.npz"
            save_state(self.folder / state_name, state)
        record = {"index": index, "shot": shot, "start": start, "stop": stop,
                  "file": _chunk_name(index, self.video and not lossless), "state": state_name,
                  "resets": list(resets)}
        atomic_write_bytes(self.folder / _record_name(index), json.dumps(record).encode())
        if drop is not None:
            _remove(self.folder / f"state-{drop:06d}.npz")

    def files(self, indices=None) -> list[tuple[Path, int]]:
        """The finished chunks' files with their first frame (of *indices*, default all)."""
        done = self.records()
        keys = sorted(done) if indices is None else indices
        return [(self.folder / done[i]["file"], done[i]["start"]) for i in keys]

    # ------------------------------------------------------------------ end
    def close(self) -> None:
        """Release the folder (keep its contents for a later resume)."""
        for shot in list(self._shot_locks):
            self.unlock_shot(shot)
        if self._lock is not None:
            with contextlib.suppress(OSError):
                self._lock.close()
            self._lock = None

    def remove(self) -> None:
        """Delete the job's files and its folder (after the output is complete)."""
        for p in list(self.folder.iterdir()):
            if p.name != "lock":
                _remove(p)
        self.close()
        _remove(self.folder / "lock")
        with contextlib.suppress(OSError):
            self.folder.rmdir()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _chunk_name(index: int, video: bool) -> str:
    return f"chunk-{index:06d}" + (".mp4" if video else "")


def _record_name(index: int) -> str:
    return f"chunk-{index:06d}.json"


def _remove(p: Path) -> None:
    with contextlib.suppress(OSError):
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()
