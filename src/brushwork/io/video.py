"""Reading and writing video files with PyAV (FFmpeg), and opening any frame source.

Design
------
Sniffing
    A file being read has its container *sniffed from its first bytes*
    (:func:`sniff_container`: MP4/MOV/3GP, Matroska/WebM, AVI, MPEG-TS, MPEG-PS, FLV, Ogg,
    ASF/WMV, animated GIF, Y4M), never from its extension, and FFmpeg may only use that
    demuxer: a text file is not probed into an "ANSI art" video.  An MP4 whose top-level box
    runs past the end of the file is refused as truncated (FFmpeg decodes what is there
    without complaint when the index comes first).  Every failure is an
    :class:`~brushwork.errors.InputError` of one line naming the file, e.g.
    ``cannot read 'a.mp4': corrupt or truncated video data at frame 51 (...)``.
Frames
    Frames are contract images: float32 ``(H, W, 3)`` RGB in [0, 1], 8-bit sources divided by
    255 and deeper ones (10-bit...) by 65535.  YUV is converted with the matrix the stream is
    tagged with; an untagged stream is taken as BT.709 when HD (width >= 1280 or height >
    576) and BT.601 otherwise, as players do.  The display rotation (the display matrix
    of phone videos) is applied like EXIF orientation on photos; ``rotation`` reports it in
    degrees clockwise (0, 90, 180, 270).  The file is opened and its first frame of the range
    decoded at construction, so a bad file fails before any work.
Frame range
    ``start`` (included) and ``stop`` (excluded) are 0-based frame indices.  Frames before
    *start* are reached by seeking to the keyframe before it when the stream's timestamps
    lie on its frame-rate grid, else by decoding from the beginning.
Writing
    :class:`VideoWriter` encodes H.264 (libx264, CRF, yuv420p, BT.709 limited range, tagged)
    into MP4 (``.mp4``, ``.m4v``) or QuickTime (``.mov``) with the index at the front
    (``faststart``).  A frame with an odd width or height is encoded in 4:4:4 (High 4:4:4
    profile, yuv444p) at its exact size: 4:2:0 needs even sizes, and H.264 can only crop 4:2:0
    by whole chroma samples (2 pixels), so padding would change the decoded size.  PyAV,
    FFmpeg and OpenCV decode it at the exact size; hardware decoders and some browsers do not
    play 4:4:4 (crop to even sizes for those).  Frames get the timestamps ``i / fps``
    (constant frame rate).  x264 runs with :data:`~brushwork.io.encoding.X264_THREADS`
    threads on every machine (its output depends on the count), so a machine's core count does
    not change the file.  It writes
    a hidden temporary file in the target folder and renames it over the final path at
    :meth:`VideoWriter.close`; :meth:`VideoWriter.abort` (or an exception inside ``with``)
    removes it, so the final path is never half-written.  ``audio_from`` copies the first audio
    stream of a file (a video, or MP3/WAV/FLAC): packet for packet where MP4 carries its codec (AAC, MP3, ALAC, AC-3,
    E-AC-3), else re-encoded to AAC, interleaved with the video as it is written.  Given a
    reader with a frame range, the audio of that time span is copied.
"""

from __future__ import annotations

import contextlib
import os
import weakref
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import InputError, ParameterError
from ..image import check_image, to_rgb
from .encoding import DEFAULT_CRF, DEFAULT_PRESET, X264_PRESETS, X264_THREADS, EncoderParams
from ._audio import AUDIO_COPY_CODECS, AudioTrack, audio_format
from ._heap import filled_allocations
from .containers import CONTAINER_NAMES, import_av, check_input, is_video_file, sniff_container
from .atomic import commit, temporary_path
from .paths import check_target, error_reason, quote_path
from .sequences import (ImageSequenceReader, ImageSequenceWriter, as_fps, frame_range,
                        is_sequence_pattern)

__all__ = ["VideoReader", "VideoWriter", "open_reader", "open_writer", "is_video_file",
           "sniff_container", "check_video_output_path", "AUDIO_COPY_CODECS", "X264_PRESETS",
           "DEFAULT_CRF", "DEFAULT_PRESET"]

_OUT_FORMATS = {".mp4": "mp4", ".m4v": "mp4", ".mov": "mov"}


class VideoReader:
    """Decode a video file into contract frames.

    Iterate once to get the frames of the range: float32 ``(H, W, 3)`` RGB in [0, 1].

    Parameters
    ----------
    path : str or os.PathLike
        The file; its container is sniffed from the content.
    start, stop : int, optional
        Frame range, 0-based, *stop* excluded (default: the whole video).

    Attributes
    ----------
    fps : Fraction
        Average frame rate of the stream.
    time_base : Fraction
        Unit of the stream's timestamps.
    frame_count : int or None
        Frames in the range when the container says how many the stream has, else None.
    duration : float or None
        Seconds of video in the range, when known.
    size : tuple of int
        ``(width, height)`` of the frames (after rotation); ``shape`` is ``(H, W, 3)``.
    rotation : int
        Degrees clockwise the stored picture is turned for display; frames are turned.
    has_audio : bool
        Whether the file has an audio stream.

    Raises
    ------
    InputError
        Missing, empty or unreadable file, unknown container, no video stream (audio only),
        no frames, start past the end, corrupt or truncated data (also while iterating).
    """

    def __init__(self, path, *, start=None, stop=None):
        self.path = Path(os.fsdecode(path))
        self.start, self.stop = frame_range(start, stop)
        self._where = f"cannot read {quote_path(path)}"
        fmt = check_input(path, self._where)
        self._format = fmt
        self._container = self._open()
        vs = self._stream
        rate = vs.average_rate or vs.guessed_rate or vs.base_rate
        if not rate or rate <= 0:
            self.close()
            raise InputError(f"{self._where}: the video stream has no frame rate")
        self.fps = Fraction(rate)
        self.time_base = vs.time_base
        self.start_time = float((vs.start_time or 0) * vs.time_base)
        self.has_audio = bool(self._container.streams.audio)
        total = vs.frames or None
        if total is not None and self.start >= total:
            self.close()
            raise InputError(f"{self._where}: start={self.start} is past the end ({total} frames)")
        self.frame_count = None if total is None else min(self.stop or total, total) - self.start
        self.duration = None if total is None else float(self.frame_count / self.fps)
        self._check_size(vs.codec_context.width, vs.codec_context.height)  # before decoding
        self._frames = self._decode()
        try:
            self._first = next(self._frames)
        except StopIteration:
            self.close()
            raise InputError(f"{self._where}: " + ("the video stream has no frames" if
                             self.start == 0 else f"start={self.start} is past the end")) from None
        except InputError:
            self.close()
            raise
        self._deep = max(c.bits for c in self._first.format.components) > 8
        turn = (-self._first.rotation) % 360
        self.rotation = int(90 * round(turn / 90)) % 360
        h, w = self._first.height, self._first.width
        self.shape = (w, h, 3) if self.rotation in (90, 270) else (h, w, 3)
        self.size = (self.shape[1], self.shape[0])
        hd = w >= 1280 or h > 576
        self._matrix = "itu709" if hd else "itu601"

    def _check_size(self, w: int, h: int) -> None:
        """The picture limit of images applies to every frame, checked from the stream's
        header before a frame is decoded (one 120 MP frame would take gigabytes)."""
        from .images import pixel_limit

        limit = pixel_limit()
        if w * h > limit:
            self.close()
            raise InputError(f"{self._where}: frames of {w} x {h} = {w * h / 1e6:.1f} MP are "
                             f"over the limit of {limit / 1e6:g} MP (raise it with the "
                             "BRUSHWORK_MAX_PIXELS environment variable)")

    @property
    def _stream(self):
        return self._container.streams.video[0]

    def _open(self):
        av = import_av()
        try:
            container = av.open(os.fspath(self.path), format=self._format)
        except (av.FFmpegError, OSError, ValueError) as exc:
            raise InputError(f"{self._where}: corrupt or unreadable {CONTAINER_NAMES[self._format]}"
                             f" data ({error_reason(exc)})") from exc
        if not container.streams.video:
            audio = bool(container.streams.audio)
            container.close()
            raise InputError(f"{self._where}: no video stream" + (" (audio only)" if audio else ""))
        container.streams.video[0].thread_type = "AUTO"
        return container

    def _decode(self):
        av = import_av()
        index, seek = 0, self.start > 0
        try:
            while True:
                vs = self._stream
                if seek:
                    try:
                        self._container.seek((vs.start_time or 0) + int(
                            self.start / self.fps / vs.time_base), stream=vs, backward=True)
                    except av.FFmpegError:
                        seek = False
                for frame in self._container.decode(vs):
                    if seek:
                        index = self._grid_index(frame)
                        if index is None or index > self.start:  # timestamps unusable: restart
                            break
                        seek = False
                    if self.stop is not None and index >= self.stop:
                        return
                    if index >= self.start:
                        yield frame
                    index += 1
                else:
                    return
                self._container.close()
                self._container, index, seek = self._open(), 0, False
        except av.FFmpegError as exc:
            raise InputError(f"{self._where}: corrupt or truncated video data at frame {index} "
                             f"({error_reason(exc)})") from exc

    def _grid_index(self, frame) -> int | None:
        if frame.pts is None:
            return None
        x = float((frame.pts - (self._stream.start_time or 0)) * self.time_base * self.fps)
        return round(x) if abs(x - round(x)) < 0.25 else None

    def _array(self, frame) -> np.ndarray:
        kw = {"src_colorspace": self._matrix} if frame.colorspace == 2 else {}  # 2: untagged
        if self._deep:
            arr = frame.to_ndarray(format="rgb48le", **kw).astype(np.float32) / np.float32(65535)
        else:
            arr = frame.to_ndarray(format="rgb24", **kw).astype(np.float32) / np.float32(255)
        if self.rotation:
            arr = np.ascontiguousarray(np.rot90(arr, -self.rotation // 90))
        if arr.shape != self.shape:
            raise InputError(f"{self._where}: frame size changes from {self.size[0]} x "
                             f"{self.size[1]} to {arr.shape[1]} x {arr.shape[0]}")
        return arr

    def __iter__(self):
        if self._first is not None:
            first, self._first = self._first, None
            yield self._array(first)
        for frame in self._frames:
            yield self._array(frame)

    def close(self) -> None:
        """Close the file (also done by ``with``)."""
        with contextlib.suppress(Exception):
            self._container.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def time_range(self) -> tuple[float, float | None]:
        """The range in seconds on the file's clock: ``(start, stop or None)`` (the first
        frame of the stream is at ``start_time``, usually 0)."""
        t = self.start_time + float(self.start / self.fps)
        return t, (None if self.stop is None else self.start_time + float(self.stop / self.fps))


def check_video_output_path(path, *, source=None, overwrite: bool = True) -> tuple[Path, str]:
    """Check, before any work, that a video can be written at *path*; return it and the
    container ("mp4" or "mov") its extension names.

    Raises
    ------
    InputError
        Unknown extension; the output is one of *source*, a folder, or exists with
        ``overwrite=False``; the folder is missing or not writable.
    """
    return check_target(path, _OUT_FORMATS, "video ", _paths(source), overwrite)


def _paths(source) -> list:
    items = [source] if isinstance(source, (str, bytes, os.PathLike)) or hasattr(source, "path") \
        else list(source or [])
    return [getattr(s, "path", s) for s in items if s is not None]




class VideoWriter:
    """Encode contract frames into an H.264 MP4 or MOV file, atomically, with the input's audio.

    Parameters
    ----------
    path : str or os.PathLike
        Output file: ``.mp4``, ``.m4v`` or ``.mov``.
    fps : Fraction, int or float
        Frame rate; frame *i* is shown at ``i / fps`` seconds.
    crf : int
        x264 constant rate factor, 0 (lossless) to 51; 18 is visually lossless.
    audio_from : path or VideoReader, optional
        Copy the first audio stream of this file (of the reader's frame range for a reader).
    source : path, reader or iterable of them, optional
        The job's inputs: writing over one (or over *audio_from*) is refused.
    preset : str
        x264 speed preset ("ultrafast" ... "veryslow").
    overwrite : bool
        Replace an existing file (default).

    Raises
    ------
    InputError
        Bad extension, missing folder, the output is an input; while writing: a frame of
        another size, an unreadable audio source, a failing encoder or disk.
    ParameterError
        Bad fps, crf or preset.
    """

    def __init__(self, path, *, fps, crf: int = DEFAULT_CRF, audio_from=None, source=None,
                 preset: str = DEFAULT_PRESET, overwrite: bool = True):
        self.path, self._format = check_video_output_path(
            path, source=_paths(source) + _paths(audio_from), overwrite=overwrite)
        self._where = f"cannot write {quote_path(path)}"
        self.fps = as_fps(fps)
        if isinstance(crf, bool) or not isinstance(crf, (int, np.integer)):
            raise ParameterError(f"video encoder: crf must be an integer, got {crf!r}")
        enc = EncoderParams.parse(crf=int(crf), preset=preset)  # the ranges, declared once
        self.crf, self.preset = enc.crf, enc.preset
        if audio_from is not None and not hasattr(audio_from, "has_audio"):
            audio_format(audio_from)  # a bad audio source fails now, before any work
        self._audio_from = audio_from
        self._tmp = temporary_path(self.path)
        self._container = self._video = self._audio = self.size = None
        self.frames_written = 0
        self.closed = False
        self._finalizer = weakref.finalize(self, _remove, self._tmp)

    @property
    def has_audio(self) -> bool:
        """Whether audio is being copied (known after the first frame; ``size``, the frames'
        ``(width, height)``, too)."""
        return self._audio is not None

    def _setup(self, h: int, w: int) -> None:
        av = import_av()
        self._container = av.open(os.fspath(self._tmp), "w", format=self._format,
                                  options={"movflags": "+faststart"})
        s = self._container.add_stream("libx264", rate=self.fps,
                                       options={"crf": str(self.crf), "preset": self.preset,
                                                "threads": str(X264_THREADS)})
        self._pix_fmt = "yuv444p" if (w % 2 or h % 2) else "yuv420p"  # see the module doc
        s.width, s.height, s.pix_fmt = w, h, self._pix_fmt
        cc = s.codec_context
        cc.time_base = 1 / self.fps
        cc.colorspace = cc.color_primaries = cc.color_trc = 1  # BT.709
        cc.color_range = 1  # limited ("MPEG")
        self._video, self.size = s, (w, h)
        self._reformatter = av.video.reformatter.VideoReformatter()
        src = self._audio_from
        if src is not None and getattr(src, "has_audio", True):
            t0, t1 = src.time_range() if hasattr(src, "time_range") else (0.0, None)
            trim = getattr(src, "start", 0) > 0
            audio = AudioTrack(getattr(src, "path", src), t0, t1, trim, self._container)
            self._audio = audio if audio.stream is not None else None

    def write(self, frame) -> None:
        """Encode the next frame: a contract image, ``(H, W, 3)`` or gray ``(H, W)``."""
        if self.closed:
            raise InputError(f"{self._where}: the writer is closed")
        try:
            img = to_rgb(check_image(frame, name="frame"))
        except InputError as exc:
            raise InputError(f"{self._where}: {exc}") from exc
        h, w = img.shape[:2]
        if self.size is not None and (w, h) != self.size:
            raise InputError(f"{self._where}: frame {self.frames_written} is {w} x {h}, the "
                             f"video is {self.size[0]} x {self.size[1]}")
        av = import_av()
        try:
            q = np.rint(img * np.float32(255)).astype(np.uint8)
            with filled_allocations():  # x264 reads memory it has not written: see _heap
                if self._container is None:
                    self._setup(h, w)
                vf = self._reformatter.reformat(av.VideoFrame.from_ndarray(q, format="rgb24"),
                                                format=self._pix_fmt, dst_colorspace="itu709",
                                                dst_color_range=1)
                vf.pts = self.frames_written
                self._mux(self._video.encode(vf))
            self.frames_written += 1
            if self._audio is not None:
                self._audio.mux_until(float(self.frames_written / self.fps))
        except (av.FFmpegError, OSError) as exc:
            self.abort()
            raise InputError(f"{self._where}: {error_reason(exc)}") from exc
        except BaseException:
            self.abort()
            raise

    def _mux(self, packets) -> None:
        for p in packets:
            self._container.mux(p)

    def close(self) -> None:
        """Finish the file and move it to its final path (also done by ``with``)."""
        if self.closed:
            return
        if not self.frames_written:
            self.abort()
            raise InputError(f"{self._where}: no frames were written")
        av = import_av()
        try:
            with filled_allocations():
                self._mux(self._video.encode(None))
            if self._audio is not None:
                self._audio.mux_until(float("inf"))
                self._audio.close()
            self._container.close()
            commit(self._tmp, self.path)
        except (av.FFmpegError, OSError) as exc:
            self.abort()
            raise InputError(f"{self._where}: {error_reason(exc)}") from exc
        except BaseException:
            self.abort()
            raise
        self.closed = True
        self._finalizer.detach()

    def abort(self) -> None:
        """Stop and remove the temporary file; the final path is left as it was."""
        self.closed = True
        for part in (self._audio, self._container):
            if part is not None:
                with contextlib.suppress(Exception):
                    part.close()
        self._finalizer()

    def __enter__(self):
        return self

    def __exit__(self, kind, *exc) -> None:
        self.abort() if kind is not None else self.close()


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):
        os.unlink(path)


def open_reader(source, *, start=None, stop=None, fps=None):
    """Open a video file, a folder of frames or a frame pattern for reading.

    Returns a :class:`VideoReader` or an :class:`~brushwork.io.sequences.ImageSequenceReader`
    (same interface); *fps* is used for image sequences only (default 25).
    """
    path = Path(os.fsdecode(source))
    if path.is_dir() or (is_sequence_pattern(path) and not path.exists()):
        return ImageSequenceReader(path, start=start, stop=stop,
                                   **({} if fps is None else {"fps": fps}))
    return VideoReader(path, start=start, stop=stop)


def open_writer(target, *, fps, crf: int = DEFAULT_CRF, audio_from=None, source=None,
                preset: str = DEFAULT_PRESET):
    """Open a video file (``.mp4``/``.m4v``/``.mov``), a frame pattern or a folder for writing.

    Returns a :class:`VideoWriter` or an :class:`~brushwork.io.sequences.ImageSequenceWriter`
    (frames only: *crf*, *preset* and *audio_from* do not apply).
    """
    path = Path(os.fsdecode(target))
    if path.is_dir() or is_sequence_pattern(path):
        return ImageSequenceWriter(path, fps=fps, source=_paths(source) + _paths(audio_from))
    return VideoWriter(path, fps=fps, crf=crf, audio_from=audio_from, source=source,
                       preset=preset)
