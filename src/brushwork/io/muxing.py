"""The last step of a render: the finished chunks of a job into the output, with the audio.

Video chunks are H.264 files made by :class:`~brushwork.io.video.VideoWriter` with the same
settings; their packets are copied one after the other into the output (each chunk starts
with a keyframe, and their codec headers are equal), timestamps shifted by the frames before
them.  x264 delays decoding timestamps by its B-frame depth, which is smaller in very short
chunks; every chunk's decoding timestamps are shifted back to the largest delay so they keep
increasing across the joints.  Should two chunks' headers differ (an encoder upgraded between
a kill and a resume), the chunks are decoded and encoded again instead.
"""

from __future__ import annotations

import contextlib
import os
from fractions import Fraction
from pathlib import Path

from ..errors import InputError
from .atomic import commit, temporary_path

__all__ = ["concat_video", "concat_frames"]


def _first_dts(stream_container) -> int:
    c = stream_container
    for pkt in c.demux(c.streams.video[0]):
        if pkt.dts is not None:
            return int(pkt.dts)
    return 0


def concat_video(files: list[tuple[Path, int]], out_path: Path, *, fps, audio, crf: int,
                 preset: str) -> None:
    """Join H.264 chunk files ``(path, first frame)`` into *out_path* with *audio*'s sound."""
    import av

    from .paths import error_reason
    from ._audio import AudioTrack
    from .video import check_video_output_path

    out_path, fmt = check_video_output_path(out_path)
    where = f"cannot write '{out_path}'"
    try:
        heads, delays, bases = [], [], []
        for path, _ in files:
            with av.open(os.fspath(path)) as c:
                s = c.streams.video[0]
                heads.append(bytes(s.codec_context.extradata or b""))
                bases.append(s.time_base)
                delays.append(-_first_dts(c) * s.time_base)
    except (av.FFmpegError, OSError) as exc:
        raise InputError(f"{where}: a chunk of the job is unreadable ({error_reason(exc)}); run "
                         "without --resume") from exc
    if len(set(heads)) > 1:
        _reencode(files, out_path, fps=fps, audio=audio, crf=crf, preset=preset)
        return
    delay = max(delays)
    tmp = temporary_path(out_path)
    out = track = None
    try:
        out = av.open(os.fspath(tmp), "w", format=fmt, options={"movflags": "+faststart"})
        with av.open(os.fspath(files[0][0])) as c:
            vs = out.add_stream_from_template(c.streams.video[0])
        if audio is not None and audio.has_audio:
            t0, t1 = audio.time_range()
            track = AudioTrack(audio.path, t0, t1, audio.start > 0, out)
            track = track if track.stream is not None else None
        for (path, first), d in zip(files, delays):
            with av.open(os.fspath(path)) as c:
                s = c.streams.video[0]
                tb = s.time_base
                shift = round(Fraction(first) / Fraction(fps) / tb)
                back = round((delay - d) / tb)
                for pkt in c.demux(s):
                    if pkt.dts is None:
                        continue
                    pkt.pts, pkt.dts = pkt.pts + shift, pkt.dts + shift - back
                    pkt.stream = vs
                    out.mux(pkt)
                    if track is not None:
                        track.mux_until(float(pkt.dts * tb))
        if track is not None:
            track.mux_until(float("inf"))
            track.close()
        out.close()
        out = None
        commit(tmp, out_path)
    except (av.FFmpegError, OSError) as exc:
        raise InputError(f"{where}: {error_reason(exc)}") from exc
    finally:
        for part in (track, out):
            if part is not None:
                with contextlib.suppress(Exception):
                    part.close()
        with contextlib.suppress(OSError):
            tmp.unlink()


def _reencode(files, out_path, *, fps, audio, crf, preset) -> None:
    from .video import VideoReader, VideoWriter

    with VideoWriter(out_path, fps=fps, crf=crf, preset=preset,
                     audio_from=audio if audio is not None and audio.has_audio else None) as w:
        for path, _ in files:
            with VideoReader(path) as r:
                for frame in r:
                    w.write(frame)


def concat_frames(files: list[tuple[Path, int]], out_path: Path) -> None:
    """Copy the PNG frames of chunk folders into the output folder or pattern, numbered from 0."""
    from .images import read_image
    from .sequences import ImageSequenceWriter, list_frames

    writer = ImageSequenceWriter(out_path)
    try:
        for folder, _ in files:
            for p in list_frames(folder):
                writer.write(read_image(p))
    except BaseException:
        writer.abort()
        raise
    writer.close()
