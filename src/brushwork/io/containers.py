"""What kind of file a video input is: containers sniffed from their first bytes.

A file being read has its container named from its content (:func:`sniff_container`), never
from its extension, and FFmpeg may only use that demuxer; :func:`check_input` also refuses
folders, empty files and MP4s cut short (see :mod:`brushwork.io.video`).
"""

from __future__ import annotations

import os
import stat

from ..errors import InputError
from .images import read_head
from .paths import error_reason

__all__ = ["sniff_container", "is_video_file", "check_input", "import_av", "gif_frames",
           "CONTAINER_NAMES"]

CONTAINER_NAMES = {"mov": "MP4/QuickTime", "matroska": "Matroska/WebM", "avi": "AVI",
               "mpegts": "MPEG-TS", "mpeg": "MPEG-PS", "flv": "FLV", "ogg": "Ogg", "asf": "ASF",
               "gif": "GIF", "yuv4mpegpipe": "Y4M"}
_BMFF_BOXES = (b"ftyp", b"moov", b"mdat", b"free", b"skip", b"wide", b"pnot")
_STILL_BRANDS = (b"heic", b"heix", b"mif1", b"avif")  # HEIF/AVIF still images


def import_av():
    """PyAV, imported on first use (importing it costs ~0.1 s)."""
    import av
    return av


def sniff_container(path_or_bytes) -> str | None:
    """Name the FFmpeg demuxer for a file's first bytes, or None if it is no video container.

    Raises :class:`~brushwork.errors.InputError` if the path cannot be opened.
    """
    head = read_head(path_or_bytes, 400)
    if head[4:8] in _BMFF_BOXES:
        return None if head[4:8] == b"ftyp" and head[8:12] in _STILL_BRANDS else "mov"
    magic = {b"\x1aE\xdf\xa3": "matroska", b"\x00\x00\x01\xba": "mpeg", b"OggS": "ogg",
             b"0&\xb2u": "asf", b"GIF8": "gif", b"YUV4": "yuv4mpegpipe"}
    if head[:4] in magic:
        return magic[head[:4]]
    if head[:4] == b"RIFF" and head[8:12] == b"AVI ":
        return "avi"
    if head[:3] == b"FLV":
        return "flv"
    if len(head) >= 377 and head[0] == head[188] == head[376] == 0x47:
        return "mpegts"
    return None


def gif_frames(path, stop: int = 2) -> int:
    """How many frames a GIF file holds, counted up to *stop* (an animated GIF, two frames or
    more, is a video input; a still one is a picture, and GIF is no supported image format).

    Walks the GIF's blocks without decoding (a truncated or garbled file counts the frames
    found before the damage).  Raises :class:`OSError` if the file cannot be read.
    """
    frames = 0
    with open(path, "rb") as f:
        head = f.read(13)
        if len(head) < 13 or head[:4] != b"GIF8":
            return 0
        if head[10] & 0x80:                     # global colour table
            f.seek(3 << ((head[10] & 7) + 1), os.SEEK_CUR)
        while frames < stop:
            kind = f.read(1)
            if kind == b"\x21":                 # extension: label, then data sub-blocks
                if not f.read(1) or not _skip_sub_blocks(f):
                    break
            elif kind == b"\x2c":               # image: descriptor, colour table, LZW data
                desc = f.read(9)
                if len(desc) < 9:
                    break
                frames += 1
                if desc[8] & 0x80:
                    f.seek(3 << ((desc[8] & 7) + 1), os.SEEK_CUR)
                if not f.read(1) or not _skip_sub_blocks(f):
                    break
            else:                                # trailer (0x3b), or damage
                break
    return frames


def _skip_sub_blocks(f) -> bool:
    """Skip GIF data sub-blocks up to their terminator; False at the end of the file."""
    while True:
        size = f.read(1)
        if not size:
            return False
        if size == b"\x00":
            return True
        f.seek(size[0], os.SEEK_CUR)


def is_video_file(path) -> bool:
    """True if *path* is a regular file whose content starts like a video container.

    Cheap (reads 400 bytes); :class:`VideoReader` does the full check (a video stream,
    decodable frames).  An audio-only MP4 is routed here and refused there with a clear error.
    """
    try:
        return os.path.isfile(path) and sniff_container(path) is not None
    except (InputError, OSError, ValueError):
        return False


def check_input(path, where: str) -> str:
    try:
        st = os.stat(path)
    except FileNotFoundError as exc:
        raise InputError(f"{where}: no such file") from exc
    except OSError as exc:
        raise InputError(f"{where}: {error_reason(exc)}") from exc
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{where}: is a folder, not a video file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{where}: not a regular file")
    if st.st_size == 0:
        raise InputError(f"{where}: empty file")
    fmt = sniff_container(path)
    if fmt is None:
        raise InputError(f"{where}: not a video file (MP4, MOV, MKV, WebM, AVI, MPEG, FLV, "
                         "Ogg, WMV, GIF, Y4M)")
    if fmt == "mov" and (box := _cut_box(path, st.st_size)):
        raise InputError(f"{where}: truncated MP4/QuickTime file (it ends inside its "
                         f"{box!r} box)")
    return fmt


def _cut_box(path, size: int) -> str | None:
    """The top-level ISO BMFF box that runs past the end of the file, if any (FFmpeg
    decodes a cut file without complaint when its index comes first)."""
    with open(path, "rb") as f:
        at = 0
        while at + 8 <= size:
            f.seek(at)
            head = f.read(16)
            n, kind = int.from_bytes(head[:4], "big"), head[4:8].decode("latin-1")
            if n == 1 and len(head) == 16:
                n = int.from_bytes(head[8:16], "big")
            if n == 0:
                return None
            if n < 8 or at + n > size:
                return kind if kind.isprintable() else "?"
            at += n
    return None
