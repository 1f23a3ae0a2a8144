"""The audio track of a render: the first audio stream of a file, copied or re-encoded to AAC,
interleaved with the video as it is written (see :mod:`brushwork.io.video`)."""

from __future__ import annotations

import contextlib
import os
from fractions import Fraction

from ..errors import InputError
from .containers import check_input, import_av
from .paths import error_reason, quote_path

__all__ = ["AudioTrack", "AUDIO_COPY_CODECS", "audio_format"]

AUDIO_COPY_CODECS = frozenset({"aac", "mp3", "alac", "ac3", "eac3"})
"""Audio codecs copied into MP4/MOV as they are; any other is re-encoded to AAC."""

_AAC_LAYOUTS = {1: "mono", 2: "stereo", 3: "3.0", 4: "4.0", 5: "5.0", 6: "5.1", 7: "6.1", 8: "7.1"}
_AAC_RATES = (96000, 88200, 64000, 48000, 44100, 32000, 24000, 22050, 16000, 12000, 11025, 8000)


class AudioTrack:
    """The first audio stream of a file as output packets, copied or re-encoded to AAC, in
    time order: the output's time 0 is *t0* on the file's clock (seconds), *t1* the end;
    with *trim*, what precedes *t0* is dropped (else kept, e.g. encoder priming)."""

    def __init__(self, path, t0: float, t1: float | None, trim: bool, output):
        av = import_av()
        self._where = f"cannot copy the audio of {quote_path(path)}"
        fmt = audio_format(path)
        try:
            self._in = av.open(os.fspath(path), format=fmt)
        except (av.FFmpegError, OSError, ValueError) as exc:
            raise InputError(f"{self._where}: {error_reason(exc)}") from exc
        self.stream = None
        if not self._in.streams.audio:
            self._in.close()
            return
        ins = self._in.streams.audio[0]
        self._copy = ins.codec_context.name in AUDIO_COPY_CODECS
        if self._copy:
            self.stream = output.add_stream_from_template(ins)
        else:
            rate = ins.rate if ins.rate in _AAC_RATES else 48000
            layout = _AAC_LAYOUTS.get(ins.channels, "stereo")
            self.stream = output.add_stream("aac", rate=rate, layout=layout, format="fltp")
        self._packets = self._generate(ins, t0, t1, trim)
        self._next = None

    def _generate(self, ins, t0, t1, trim):
        tb = ins.time_base
        off = round(t0 / tb)
        end = None if t1 is None else round(t1 / tb)
        samples = None
        for pkt in self._in.demux(ins):
            if pkt.dts is None:
                continue
            pts = pkt.pts if pkt.pts is not None else pkt.dts
            if end is not None and pts >= end:
                break
            if trim and pts < off:
                continue
            if self._copy:
                if off:
                    pkt.pts, pkt.dts = pts - off, pkt.dts - off
                pkt.stream = self.stream
                yield pkt
                continue
            for frame in pkt.decode():
                if samples is None:  # where the audio starts relative to the video
                    samples = max(0, round((pts * tb - t0) * frame.sample_rate))
                frame.pts, frame.time_base = samples, Fraction(1, frame.sample_rate)
                samples += frame.samples
                yield from self.stream.encode(frame)
        if not self._copy:
            yield from self.stream.encode(None)

    def mux_until(self, t: float) -> None:
        """Mux the packets that start before *t* seconds."""
        av = import_av()
        try:
            while True:
                if self._next is None:
                    self._next = next(self._packets, False)
                if self._next is False:
                    return
                p = self._next
                if p.pts is not None and float(p.pts * p.time_base) > t:
                    return
                self.stream.container.mux(p)
                self._next = None
        except av.FFmpegError as exc:
            raise InputError(f"{self._where}: {error_reason(exc)}") from exc

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._in.close()


def audio_format(path) -> str:
    """The demuxer for an audio source: a video container or a plain audio file."""
    try:
        return check_input(path, f"cannot copy the audio of {quote_path(path)}")
    except InputError:
        fmt = _sniff_audio(path)
        if fmt is None:
            raise
        return fmt


def _sniff_audio(path) -> str | None:
    """FFmpeg's demuxer for a plain audio file (MP3, WAV, FLAC), or None."""
    try:
        with open(path, "rb") as f:
            head = f.read(12)
    except OSError:
        return None
    if head[:3] == b"ID3" or (len(head) > 1 and head[0] == 0xFF and head[1] & 0xE0 == 0xE0):
        return "mp3"
    return "wav" if head[:4] == b"RIFF" and head[8:12] == b"WAVE" else (
        "flac" if head[:4] == b"fLaC" else None)
