"""Reading and writing image files: the only code in brushwork that touches them.

Design
------
Allow-list and sniffing
    PNG, JPEG, TIFF, WebP and BMP only.  A file being read has its format *sniffed from its
    first bytes* (:func:`sniff_format`), never from its extension, and Pillow may only use the
    decoder of that format.  A file being written takes its format from the path's extension.
Limits
    The pixel count is read from the header (Pillow opens lazily) and checked *before*
    decoding, against ``max_pixels``, else the environment variable ``BRUSHWORK_MAX_PIXELS``,
    else :data:`DEFAULT_MAX_PIXELS` (100 megapixels).  While brushwork decodes, Pillow's own
    bomb check is off, ``ImageFile.LOAD_TRUNCATED_IMAGES`` is forced to False (a truncated
    file is an error, never grey fill), Pillow's warnings are ignored and OpenCV's log is
    silenced; all are restored when the last concurrent read ends.
    Every failure is an :class:`~brushwork.errors.InputError` of one line naming the file and
    the reason, e.g. ``cannot read 'a.png': corrupt or truncated PNG data (...)``.
Depth and orientation
    Pillow truncates 16-bit RGB to 8 bits and cannot open multi-channel float TIFF, so PNG and
    TIFF with more than 8 bits or float samples are decoded by OpenCV (``IMREAD_UNCHANGED``,
    BGR turned into RGB) and written by it.  TIFF headers are read here (the first IFD: size,
    bits, sample format, photometric), so float32 and float64 TIFF of one, three or four
    channels are read (values must lie in [0, 1]).  :func:`load_image` also says the file's
    *depth* (``"8"``, ``"16"`` or ``"float"``), which a render follows by default
    (:func:`output_depth`); :func:`write_image` writes 8 bits, 16 bits (PNG, TIFF) or float32
    (TIFF).  The EXIF orientation
    is applied with NumPy (the eight transforms of ``ImageOps.exif_transpose``); in PNG and
    TIFF the tag is neutralised in the bytes first, because OpenCV 5 applies it even with
    ``IMREAD_UNCHANGED`` and Pillow 13's TIFF loader scrambles orientations 5-8.
    Palette, 1-bit and CMYK files become gray or RGB; alpha is dropped unless asked for; a
    multi-frame file gives its first frame; gray WebP reads back as RGB (WebP has no gray).
Hostile headers
    A BMP's width and height are read as the signed numbers they are (a negative width is a
    corrupt header, not 4294967136 pixels); a GIF, HEIF, AVIF, BigTIFF, PSD or JPEG 2000 file
    is named as the unsupported format it is.  Pillow's warnings (corrupt EXIF, odd tags)
    never reach the user: they are ignored while brushwork decodes, like OpenCV's log.
Atomic writes
    :func:`write_image` encodes to memory and writes the bytes with
    :func:`brushwork.io.atomic.atomic_write_bytes` (a hidden temporary file in the target
    folder, ``fsync``, :func:`os.replace`): the final path is never half-written.  No metadata
    (EXIF, ICC, text chunks) is written.  Output paths are checked by
    :func:`brushwork.io.paths.check_target` before any work.
"""

from __future__ import annotations

import contextlib
import io
import os
import stat
import struct
import threading
import warnings
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np
from PIL import Image, ImageFile, UnidentifiedImageError

from ..errors import InputError
from ..image import check_image
from .atomic import atomic_write_bytes
from .paths import check_target, error_reason, quote_path

__all__ = ["DEFAULT_MAX_PIXELS", "DEPTHS", "IMAGE_EXTENSIONS", "ImageWithAlpha", "LoadedImage",
           "read_image", "load_image", "write_image", "check_image_file", "check_output_path",
           "output_depth", "pixel_limit", "sniff_format", "is_image_file"]

DEFAULT_MAX_PIXELS = 100_000_000
"""Largest image (width x height) read by default; see ``BRUSHWORK_MAX_PIXELS``."""

DEPTHS = ("8", "16", "float")
"""The sample depths of image files: 8 bits, 16 bits, 32-bit float (TIFF only)."""

_NAMES = {"png": "PNG", "jpeg": "JPEG", "tiff": "TIFF", "webp": "WebP", "bmp": "BMP"}
_EXTENSIONS = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg", ".tif": "tiff", ".tiff": "tiff",
               ".webp": "webp", ".bmp": "bmp"}
IMAGE_EXTENSIONS = frozenset(_EXTENSIONS)
"""The extensions an image output may have (lower case, with the dot)."""
# (format, ((offset, bytes), ...)): the signatures a file must start with.
_MAGIC = (("png", ((0, b"\x89PNG\r\n\x1a\n"),)), ("jpeg", ((0, b"\xff\xd8\xff"),)),
          ("tiff", ((0, b"II*\x00"),)), ("tiff", ((0, b"MM\x00*"),)),
          ("webp", ((0, b"RIFF"), (8, b"WEBP"))), ("bmp", ((0, b"BM"),)))
# Formats people try that are not supported: (offset, magic, name); HEIF/AVIF by their brand.
_OTHER_FORMATS = ((0, b"GIF8", "GIF"), (0, b"II+\x00", "BigTIFF"), (0, b"MM\x00+", "BigTIFF"),
                  (0, b"8BPS", "PSD"), (0, b"\x00\x00\x00\x0cjP  ", "JPEG 2000"),
                  (0, b"\xffO\xffQ", "JPEG 2000"), (8, b"heic", "HEIF"), (8, b"heix", "HEIF"),
                  (8, b"mif1", "HEIF"), (8, b"avif", "AVIF"))
_SUPPORTED = "PNG, JPEG, TIFF, WebP or BMP"
# What decoders of untrusted bytes raise (UserWarning: Pillow's, when warnings are errors);
# any of these becomes an InputError.
_DECODE_ERRORS = (OSError, SyntaxError, ValueError, EOFError, struct.error, IndexError, KeyError,
                  TypeError, ZeroDivisionError, OverflowError, cv2.error, UserWarning)
# EXIF orientation -> transform of an (H, W[, C]) array, as ImageOps.exif_transpose does.
_ORIENT = {2: lambda x: x[:, ::-1], 3: lambda x: x[::-1, ::-1], 4: lambda x: x[::-1],
           5: lambda x: x.swapaxes(0, 1), 6: lambda x: np.rot90(x, -1),
           7: lambda x: x.swapaxes(0, 1)[::-1, ::-1], 8: lambda x: np.rot90(x, 1)}


class ImageWithAlpha(NamedTuple):
    """What ``read_image(..., with_alpha=True)`` returns; unpacks as ``image, alpha``."""

    image: np.ndarray
    alpha: np.ndarray | None


class LoadedImage(NamedTuple):
    """What :func:`load_image` returns: the picture, its alpha (or None), the file's sample
    depth (one of :data:`DEPTHS`) and its format (``"png"``, ``"jpeg"``...)."""

    image: np.ndarray
    alpha: np.ndarray | None
    depth: str
    format: str


def read_head(path_or_bytes, n: int) -> bytes:
    """The first *n* bytes of a file (or of a bytes-like object), for sniffing its format.

    Raises :class:`~brushwork.errors.InputError` naming the file if it cannot be opened.
    """
    if isinstance(path_or_bytes, (bytes, bytearray, memoryview)):
        return bytes(path_or_bytes[:n])
    try:
        with open(path_or_bytes, "rb") as f:
            return f.read(n)
    except OSError as exc:
        raise InputError(f"cannot read {quote_path(path_or_bytes)}: {error_reason(exc)}") from exc


def sniff_format(path_or_bytes) -> str | None:
    """Name the image format of a file (its first 16 bytes) or of leading bytes.

    Returns ``"png"``, ``"jpeg"``, ``"tiff"``, ``"webp"``, ``"bmp"``, or None for anything
    else.  Raises :class:`~brushwork.errors.InputError` if the path cannot be opened.
    """
    head = read_head(path_or_bytes, 16)
    for fmt, tests in _MAGIC:
        if len(head) >= 14 and all(head[at:at + len(magic)] == magic for at, magic in tests):
            return fmt
    return None


def is_image_file(path) -> bool:
    """Return True if *path* is a regular file whose content is a supported image format."""
    try:
        return os.path.isfile(path) and sniff_format(path) is not None
    except (InputError, OSError, ValueError):
        return False


def read_image(path, *, max_pixels: int | None = None, with_alpha: bool = False):
    """Read an image file as a contract image.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its format is sniffed from the content (PNG, JPEG, TIFF, WebP, BMP).
    max_pixels : int, optional
        Refuse larger images (checked from the header, before decoding).  Default: the
        environment variable ``BRUSHWORK_MAX_PIXELS`` if set, else :data:`DEFAULT_MAX_PIXELS`.
    with_alpha : bool
        Also return the alpha channel.

    Returns
    -------
    image : numpy.ndarray
        float32, C-contiguous, ``(H, W)`` or ``(H, W, 3)``, sRGB in [0, 1], EXIF-oriented.
    alpha : numpy.ndarray or None
        With ``with_alpha=True`` only (an :class:`ImageWithAlpha`): float32 ``(H, W)`` in
        [0, 1], or None when the file has none.

    Raises
    ------
    InputError
        Missing, empty, unreadable, unsupported, too large, corrupt or truncated file.
    """
    loaded = load_image(path, max_pixels=max_pixels)
    return ImageWithAlpha(loaded.image, loaded.alpha) if with_alpha else loaded.image


def load_image(path, *, max_pixels: int | None = None) -> LoadedImage:
    """Read an image file with everything a render keeps of it: a :class:`LoadedImage` of the
    picture and alpha as :func:`read_image` gives them, the file's sample depth (``"8"``,
    ``"16"`` or ``"float"``) and its format.  Raises what :func:`read_image` raises."""
    where = f"cannot read {quote_path(path)}"
    limit = pixel_limit(max_pixels)
    data = _file_bytes(path, where)
    fmt = _supported_format(data, where)
    try:
        with _decoder_settings():
            arr, alpha, depth, k = _decode(data, fmt, limit)
        turn = _ORIENT.get(k, lambda x: x)
        image = check_image(np.ascontiguousarray(turn(arr), dtype=np.float32))
        if alpha is not None:
            alpha = check_image(np.ascontiguousarray(turn(alpha), dtype=np.float32), name="alpha")
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from exc
    except MemoryError as exc:
        raise InputError(f"{where}: not enough memory to decode it") from exc
    except _DECODE_ERRORS as exc:
        why = "header not understood" if isinstance(exc, UnidentifiedImageError) else error_reason(exc)
        raise InputError(f"{where}: corrupt or truncated {_NAMES[fmt]} data ({why})") from exc
    return LoadedImage(image, alpha, depth, fmt)


def check_image_file(path) -> str:
    """Check cheaply (its first bytes) that *path* is a file of a supported image format, and
    return the format; raises the InputError :func:`read_image` would (missing, a folder, not
    a regular file, empty, a GIF or another unsupported format).  Front ends call it before
    checking an output, so the input's problem is the one reported."""
    where = f"cannot read {quote_path(path)}"
    return _supported_format(_file_bytes(path, where, head=32), where)


def _supported_format(data: bytes, where: str) -> str:
    fmt = sniff_format(data)
    if fmt is None:
        other = _other_format(data)
        raise InputError(f"{where}: {other} is not a supported image format (use {_SUPPORTED})"
                         if other else f"{where}: not a supported image (PNG, JPEG, TIFF, WebP, "
                         "BMP)")
    return fmt


def _file_bytes(path, where: str, head: int = -1) -> bytes:
    """The content of a regular, non-empty file (its first *head* bytes if given), or a
    one-line InputError."""
    try:
        mode = os.stat(path).st_mode
        if stat.S_ISDIR(mode):
            raise InputError(f"{where}: is a folder, not an image file")
        if not stat.S_ISREG(mode):
            raise InputError(f"{where}: not a regular file")
        with open(path, "rb") as f:
            data = f.read(head)
    except FileNotFoundError as exc:
        raise InputError(f"{where}: no such file") from exc
    except OSError as exc:
        raise InputError(f"{where}: {error_reason(exc)}") from exc
    if not data:
        raise InputError(f"{where}: empty file")
    return data


def _other_format(data: bytes) -> str | None:
    """The name of a known unsupported image format that *data* starts with, if any."""
    for at, magic, name in _OTHER_FORMATS:
        if data[at:at + len(magic)] == magic and (at != 8 or data[4:8] == b"ftyp"):
            return name
    return None


def _check_size(w: int, h: int, limit: int) -> None:
    if w * h > limit:
        raise InputError(
            f"{w} x {h} = {w * h:,} pixels exceeds the limit of {limit:,} "
            "(raise it with max_pixels= or the BRUSHWORK_MAX_PIXELS environment variable)")


def _decode(data: bytes, fmt: str, limit: int):
    """Decode *data* (of format *fmt*): ``(array, alpha, depth, EXIF orientation)``."""
    data, k = _strip_orientation(data, fmt) if fmt in ("png", "tiff") else (data, 1)
    if fmt == "tiff":
        tags = _tiff_tags(data)
        if 256 not in tags or 257 not in tags:
            raise OSError("no image size in its header")
        size = (int(tags[256][0]), int(tags[257][0]))
        _check_size(*size, limit)
        if max(tags.get(258, (1,))) > 8 or 3 in tags.get(339, ()):  # bits, float samples
            return (*_decode_deep(data, size, tags.get(262, (2,))[0] in (0, 1)), k)
    elif fmt == "bmp":
        _check_size(*_bmp_size(data), limit)
    im = Image.open(io.BytesIO(data), formats=[fmt.upper()])
    _check_size(*im.size, limit)
    if fmt == "png" and data[12:16] == b"IHDR" and data[24:25] > b"\x08":  # bits per sample
        return (*_decode_deep(data, im.size, data[25] in (0, 4)), k)
    im.load()
    k = im.getexif().get(0x0112, 1) if fmt in ("jpeg", "webp") else k
    return (*_from_pillow(im), "8", k)


# TIFF field types read by _tiff_tags: BYTE, SHORT, LONG.
_TIFF_TYPES = {1: "B", 3: "H", 4: "I"}
# The tags brushwork needs: width, height, bits per sample, photometric, samples, sample format.
_TIFF_WANTED = frozenset({256, 257, 258, 262, 277, 339})


def _tiff_tags(data: bytes) -> dict[int, tuple[int, ...]]:
    """The values of the wanted tags of a TIFF's first IFD (read here: Pillow cannot open
    multi-channel float TIFF, and a header is checked before anything is decoded)."""
    order = "<" if data[:2] == b"II" else ">"
    (ifd,) = struct.unpack_from(order + "I", data, 4)
    (count,) = struct.unpack_from(order + "H", data, ifd)
    tags: dict[int, tuple[int, ...]] = {}
    for e in range(ifd + 2, ifd + 2 + 12 * count, 12):
        tag, kind, n = struct.unpack_from(order + "HHI", data, e)
        if tag not in _TIFF_WANTED or kind not in _TIFF_TYPES:
            continue
        if not 1 <= n <= 64:
            raise ValueError(f"TIFF tag {tag} has {n} values")
        code = _TIFF_TYPES[kind]
        at = e + 8 if struct.calcsize(code) * n <= 4 else struct.unpack_from(order + "I", data,
                                                                             e + 8)[0]
        tags[tag] = struct.unpack_from(f"{order}{n}{code}", data, at)
    return tags


def _bmp_size(data: bytes) -> tuple[int, int]:
    """Width and height of a BMP, read as the signed numbers they are (a negative height is a
    top-down BMP; a negative width or a zero is a corrupt header)."""
    (header,) = struct.unpack_from("<I", data, 14)
    w, h = struct.unpack_from("<HH" if header == 12 else "<ii", data, 18)
    if w <= 0 or h == 0:
        raise InputError(f"corrupt BMP header (width {w}, height {h})")
    return w, abs(h)


def check_output_path(path, *, source=None, overwrite: bool = True) -> tuple[Path, str]:
    """Check, before any work is done, that an image can be written at *path*.

    Returns the path and the format its extension names.  Front ends call this before a long
    computation so a bad output path fails at once; :func:`write_image` calls it too.

    Raises
    ------
    InputError
        Unknown extension; the output is one of *source*, a folder, or exists with
        ``overwrite=False``; the folder is missing or not writable.
    """
    sources = [source] if isinstance(source, (str, os.PathLike)) else list(source or [])
    return check_target(path, _EXTENSIONS, "", sources, overwrite)


def output_depth(path, depth: str = "auto", source: str | None = None) -> int | str:
    """The ``bit_depth`` that :func:`write_image` gets for output *path*.

    *depth* is ``"auto"`` (follow *source*, the input file's depth from :func:`load_image`:
    a 16-bit input gives 16 bits to PNG and TIFF, a float input float32 to TIFF and 16 bits to
    PNG; JPEG, WebP and BMP stay 8-bit), ``"8"``, ``"16"`` (PNG and TIFF only) or ``"float"``
    (TIFF only).  Called without *source* it checks an explicit depth against the output's
    format before any work.  Returns 8, 16 or ``"float"``.

    Raises
    ------
    InputError
        An explicit depth the output's format cannot store, e.g. ``depth 16`` to a JPEG.
    """
    fmt = _EXTENSIONS.get(Path(os.fsdecode(path)).suffix.lower())
    if depth not in ("auto", *DEPTHS):
        raise InputError(f"depth must be auto, 8, 16 or float, got {depth!r}")
    deep = ("png", "tiff") if depth != "float" else ("tiff",)
    if depth == "auto":
        if source not in ("16", "float") or fmt not in ("png", "tiff"):
            return 8
        return "float" if source == "float" and fmt == "tiff" else 16
    if depth != "8" and fmt is not None and fmt not in deep:
        raise InputError(f"cannot write {quote_path(path)}: {_NAMES[fmt]} stores "
                         f"{'8 bits' if fmt != 'png' else 'integer samples'}; depth {depth} "
                         f"needs {' or '.join('.' + e[:3] for e in deep)}")
    return {"8": 8, "16": 16}.get(depth, depth)


def write_image(path, image, *, alpha=None, bit_depth: int | str = 8, quality: int = 95,
                overwrite: bool = True, source=None) -> Path:
    """Write a contract image to a file, atomically and without metadata.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; its extension picks the format (.png, .jpg/.jpeg, .tif/.tiff, .webp, .bmp).
    image : array_like
        Float ``(H, W)`` or ``(H, W, 3)``, values in [0, 1] (:func:`brushwork.image.check_image`).
    alpha : array_like, optional
        Float ``(H, W)`` in [0, 1]; PNG, TIFF and WebP only.
    bit_depth : {8, 16, "float"}
        Bits per sample; 16 for PNG and TIFF only; ``"float"``: 32-bit float samples, TIFF
        only.  :func:`output_depth` picks it from a render's depth setting.
    quality : int
        1..100, for JPEG and WebP.
    overwrite : bool
        Replace an existing file (default); if False an existing file is an error.
    source : str, os.PathLike or iterable of them, optional
        Input file(s) of the job: writing over one of them is refused.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    InputError
        Bad extension, option, image or alpha; the output is an input, a folder, or exists
        with ``overwrite=False``; the folder is missing or not writable.
    """
    out, fmt = check_output_path(path, source=source, overwrite=overwrite)
    where = f"cannot write {quote_path(path)}"
    if bit_depth not in (8, 16, "float") or isinstance(bit_depth, bool):
        raise InputError(f"{where}: bit_depth must be 8 or 16 (or 'float' for TIFF), got "
                         f"{bit_depth!r}")
    if bit_depth == 16 and fmt not in ("png", "tiff"):
        raise InputError(f"{where}: {_NAMES[fmt]} cannot store 16 bits; use .png or .tif")
    if bit_depth == "float" and fmt != "tiff":
        raise InputError(f"{where}: {_NAMES[fmt]} cannot store float samples; use .tif")
    if isinstance(quality, bool) or not isinstance(quality, (int, np.integer)) \
            or not 1 <= quality <= 100:
        raise InputError(f"{where}: quality must be an integer in 1..100, got {quality!r}")
    try:
        img = check_image(image)
        a = None if alpha is None else check_image(alpha, name="alpha", rgb=False)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from exc
    if a is not None and a.shape != img.shape[:2]:
        raise InputError(f"{where}: alpha has shape {a.shape}, image has {img.shape[:2]}")
    if a is not None and fmt in ("jpeg", "bmp"):
        raise InputError(f"{where}: {_NAMES[fmt]} cannot store an alpha channel; "
                         "use .png, .tif or .webp")
    _atomic_write(out, _encode(img, a, fmt, bit_depth, int(quality), where), where)
    return out


_lock = threading.Lock()
_users = 0
_saved: tuple = ()


@contextlib.contextmanager
def _decoder_settings():
    """Pillow's bomb check off, truncated loads forbidden, Pillow's warnings (corrupt EXIF,
    odd tags) ignored, OpenCV's log (libpng and libtiff complaints on stderr) silenced; all
    restored when the last concurrent read ends."""
    global _users, _saved
    log = cv2.utils.logging
    with _lock:
        if _users == 0:
            quiet = warnings.catch_warnings()
            quiet.__enter__()
            warnings.filterwarnings("ignore", module=r"PIL(\.|$)")
            _saved = (Image.MAX_IMAGE_PIXELS, ImageFile.LOAD_TRUNCATED_IMAGES, log.getLogLevel(),
                      quiet)
            Image.MAX_IMAGE_PIXELS, ImageFile.LOAD_TRUNCATED_IMAGES = None, False
            log.setLogLevel(log.LOG_LEVEL_SILENT)
        _users += 1
    try:
        yield
    finally:
        with _lock:
            _users -= 1
            if _users == 0:
                Image.MAX_IMAGE_PIXELS, ImageFile.LOAD_TRUNCATED_IMAGES, level, quiet = _saved
                log.setLogLevel(level)
                quiet.__exit__(None, None, None)


def pixel_limit(value: int | None = None) -> int:
    """The largest picture read: *value*, else ``BRUSHWORK_MAX_PIXELS``, else
    :data:`DEFAULT_MAX_PIXELS`; an InputError for a limit that is no positive integer."""
    origin, env = "max_pixels", os.environ.get("BRUSHWORK_MAX_PIXELS", "").strip()
    if value is None and env:
        origin = "BRUSHWORK_MAX_PIXELS"
        try:
            value = int(env)
        except ValueError:
            raise InputError(f"BRUSHWORK_MAX_PIXELS={env!r} is not an integer") from None
    value = DEFAULT_MAX_PIXELS if value is None else value
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{origin} must be a positive integer, got {value!r}")
    return int(value)


def _strip_orientation(data: bytes, fmt: str) -> tuple[bytes, int]:
    """Return PNG/TIFF *data* with its EXIF orientation neutralised, and that orientation."""
    if fmt == "png":  # drop the eXIf chunk
        pos = 8
        while pos + 8 <= len(data):
            (length,) = struct.unpack(">I", data[pos:pos + 4])
            end = pos + 12 + length
            if data[pos + 4:pos + 8] == b"eXIf":
                exif = Image.Exif()
                exif.load(data[pos + 8:end - 4])
                return data[:pos] + data[end:], exif.get(0x0112, 1)
            pos = end
        return data, 1
    order = "<" if data[:2] == b"II" else ">"  # TIFF: set tag 0x0112 of IFD0 to 1
    (ifd,) = struct.unpack(order + "I", data[4:8])
    (count,) = struct.unpack(order + "H", data[ifd:ifd + 2])
    for e in range(ifd + 2, ifd + 2 + 12 * count, 12):
        tag, kind = struct.unpack(order + "HH", data[e:e + 4])
        if tag == 0x0112 and kind == 3:
            (k,) = struct.unpack(order + "H", data[e + 8:e + 10])
            return data[:e + 8] + struct.pack(order + "H", 1) + data[e + 10:], k
    return data, 1


def _decode_deep(data: bytes, size: tuple[int, int], gray: bool):
    """A 16-bit or float PNG/TIFF decoded by OpenCV: ``(array, alpha, depth)``."""
    arr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if arr is None or arr.shape[:2] != (size[1], size[0]):
        raise OSError("OpenCV could not decode it")
    if arr.dtype.kind == "u":
        depth = "16" if arr.dtype.itemsize > 1 else "8"
        arr = arr.astype(np.float32) / np.float32(np.iinfo(arr.dtype).max)
    elif arr.dtype.kind == "f":
        depth = "float"
        arr = _float_samples(arr)
    else:
        raise InputError(f"unsupported sample type {arr.dtype}")
    alpha = None
    if arr.ndim == 3:
        if arr.shape[2] in (2, 4):
            arr, alpha = arr[..., :-1], arr[..., -1]
        arr = arr[..., 0] if gray or arr.shape[2] == 1 else arr[..., 2::-1]
    return arr, alpha, depth


_FLOAT_SLACK = 1e-3  # float samples this far outside [0, 1] are rounding, and clipped


def _float_samples(arr: np.ndarray) -> np.ndarray:
    """Float samples as float32 in [0, 1]; NaN, infinity or a wider range (HDR) refused."""
    arr = arr.astype(np.float32, copy=False)
    lo, hi = float(arr.min()), float(arr.max())
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise InputError("float samples contain NaN or infinite values")
    if lo < -_FLOAT_SLACK or hi > 1.0 + _FLOAT_SLACK:
        raise InputError(f"float samples lie in [{lo:.4g}, {hi:.4g}]; expected [0, 1] (brushwork "
                         "reads display-referred pictures, not HDR)")
    return np.clip(arr, 0.0, 1.0)


def _from_pillow(im: Image.Image):
    has_alpha = "A" in im.mode or "transparency" in im.info
    if im.mode in ("P", "PA"):  # a palette of grays gives a gray image
        pal = np.asarray(im.getpalette() or [0, 0, 1], dtype=np.int32).reshape(-1, 3)
        gray = bool((pal == pal[:, :1]).all())
        im = im.convert(("LA" if has_alpha else "L") if gray else ("RGBA" if has_alpha else "RGB"))
    elif "transparency" in im.info and im.mode in ("1", "L"):
        im = im.convert("LA")
    elif "transparency" in im.info or im.mode not in _DIRECT_MODES:
        im = im.convert("RGBA" if has_alpha else "RGB")
    arr = np.asarray(im)  # bool (mode 1) or uint8
    arr = arr.astype(np.float32) / np.float32(255 if arr.dtype == np.uint8 else 1)
    alpha = None
    if arr.ndim == 3 and arr.shape[2] in (2, 4):
        arr, alpha = arr[..., :-1], arr[..., -1]
        arr = arr[..., 0] if arr.shape[2] == 1 else arr
    return arr, alpha


_DIRECT_MODES = ("1", "L", "LA", "RGB", "RGBA")  # deeper modes are decoded by OpenCV


def _encode(img: np.ndarray, alpha, fmt: str, bit_depth, quality: int, where: str) -> bytes:
    deep = bit_depth != 8  # written by OpenCV
    tripled = img.ndim == 2 and (fmt == "webp" or (deep and alpha is not None))
    if alpha is None and not tripled:
        q = img[..., None] if img.ndim == 2 else img  # no copy of the planes (1 MP: 20 ms)
    else:
        planes = [img] if img.ndim == 2 else [img[..., c] for c in range(3)]
        if tripled:
            planes *= 3  # WebP has no gray mode; OpenCV writes no deep gray+alpha
        if alpha is not None:
            planes.append(alpha)
        q = np.stack(planes, axis=-1)
    if bit_depth == "float":
        q = q.astype(np.float32)
    else:
        peak, dtype = (65535, np.uint16) if bit_depth == 16 else (255, np.uint8)
        scaled = np.multiply(q, np.float32(peak))  # one float temporary, rounded in place
        q = np.rint(scaled, out=scaled).astype(dtype)
    q = q[..., 0] if q.shape[2] == 1 else q
    if deep:
        bgr = q if q.ndim == 2 else np.ascontiguousarray(q[..., [2, 1, 0, 3][: q.shape[2]]])
        ok, buf = cv2.imencode("." + fmt, bgr)
        if not ok:
            kind = "16-bit" if bit_depth == 16 else "float"
            raise InputError(f"{where}: OpenCV could not encode a {kind} {_NAMES[fmt]}")
        return buf.tobytes()
    mode = {1: "L", 2: "LA", 3: "RGB", 4: "RGBA"}[1 if q.ndim == 2 else q.shape[2]]
    # zlib level 3: a 1 MP PNG encodes in 0.11 s instead of 0.25 s at level 6, 12 % larger
    options = {"png": {"compress_level": 3},
               "jpeg": {"quality": quality, "subsampling": 0 if quality >= 90 else 2},
               "tiff": {"compression": "tiff_adobe_deflate"},
               "webp": {"quality": quality}, "bmp": {}}[fmt]
    buf = io.BytesIO()
    Image.fromarray(q, mode).save(buf, format=fmt.upper(), **options)
    return buf.getvalue()


def _atomic_write(out: Path, data: bytes, where: str) -> None:
    try:
        atomic_write_bytes(out, data)
    except PermissionError as exc:
        raise InputError(f"{where}: permission denied") from exc
    except IsADirectoryError as exc:
        raise InputError(f"{where}: is a folder") from exc
    except OSError as exc:
        raise InputError(f"{where}: {error_reason(exc)}") from exc
