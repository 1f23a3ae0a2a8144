"""The stroke renderer: anti-aliased thick curves with round caps, composited in painting order.

Each stroke is its curve (:mod:`~brushwork.strokes.curves`, flattened to within r/16 px, at
most 0.25 px) swept by a disc of its radius: the union of a capsule per polyline segment.  A
pixel's coverage comes from its distance to the *nearest* segment, so a stroke with opacity
below 1 never darkens itself at its joints.  Coverage is the overlap of the pixel (a unit box)
with the stroke's cross-section at that distance: exact for straight edges, so a straight stroke
of length L and radius r covers ``2 r L + pi r^2`` pixels and a pixel centred on an edge gets
one half (thin lines, r < 1/2, get their width).  Strokes are composited with the "over"
operator on sRGB values (as paint is layered and as SVG renderers blend),
``C <- C + a (c - C)`` with ``a = coverage * opacity``, in the order of ``StrokeSet.order``.
Optional bristle texture and Fast Paint Texture are described in
:mod:`~brushwork.strokes.texture`.

Painters declare their rendering controls by inheriting :class:`RenderParams` (the fields then
appear in their CLI, presets and web form) and call ``render_strokes(strokes, params, seed=seed)``
with their own parameter object; :func:`rasterize` also returns coverage (E_cov of relaxation,
ink coverage of pen and ink) and paints a window only (local re-rendering).

How (``_render_kernels``): the canvas is cut into bands of rows; each band walks the strokes that
overlap it, in painting order, and paints their rows inside the band, so the bands run in
parallel without locks and the compositing order is kept.  Within a stroke, each polyline
segment evaluates only the pixels of its quad (clipped at the bisectors of its joints, where
valid), so a pixel's distance is computed about once, not once per overlapping capsule.
Measured on 100 000 strokes (``benchmarks/bench_strokes.py``), two things mattered beyond the
arithmetic: canvas planes whose rows and planes start 4 KiB apart share L1 cache sets (padding
them made compositing 3x faster), and the strokes of a band are scattered in memory (their
records are prefetched a few strokes ahead).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import debug
from ..errors import InputError, ParameterError
from ..image import check_image
from ..jit import for_thread
from ..params import Params, param
from .curves import polylines
from .model import StrokeSet
from .texture import N_BINS, SUB_BINS, light_planar, stroke_texture_keys, texture_table

__all__ = ["RenderParams", "Raster", "rasterize", "render_strokes"]

_THICKNESS = 0.4  # height of a stroke's paint layer, in height-field units
_RIDGE = 0.6      # height of the bristle ridges on top of it
_HEAD = 0.5       # streak contrast at a stroke's head (a loaded brush), relative to its tail


class RenderParams(Params):
    """How strokes are painted: bristle texture and Fast Paint Texture lighting.

    Stroke techniques inherit these fields, so every painter offers the same controls.
    """

    brush_texture: bool = param(True, "Paint bristle streaks along every stroke instead of flat colour.")
    bristle_width: float = param(1.0, "Width of one bristle streak across a stroke, in pixels.",
                                 ge=0.5, le=8.0, unit="px")
    bristle_strength: float = param(0.6, "How much thinner the paint of the driest bristles is (0 none, 1 bare).",
                                    ge=0.0, le=1.0)
    bristle_shade: float = param(0.08, "Lightness variation of the paint from bristle to bristle.",
                                 ge=0.0, le=0.5)
    bristle_fray: float = param(0.75, "How far before a stroke's tip its driest bristles run out of paint, "
                                "in brush radii (0: every bristle reaches the tip).", ge=0.0, le=4.0)
    paint_texture: bool = param(False, "Light the painting as a relief of paint (Hertzmann 2002).")
    height_scale: float = param(1.5, "Strength of the paint relief in the bump mapping.",
                                ge=0.0, le=10.0)
    light_azimuth: float = param(135.0, "Direction the light comes from, counter-clockwise from the right.",
                                 ge=0.0, le=360.0, unit="deg")
    light_elevation: float = param(45.0, "Height of the light above the canvas.", ge=5.0, le=90.0, unit="deg")
    specular: float = param(0.25, "Strength of the specular highlights on the paint.", ge=0.0, le=1.0)
    shininess: float = param(12.0, "Phong exponent of the highlights (larger: smaller and sharper).",
                             symbol="n", ge=1.0, le=256.0)


class Raster(NamedTuple):
    """What :func:`rasterize` paints: colours, and optionally coverage and paint height."""

    image: np.ndarray         #: ``(H, W, 3)`` float32 unlit colours in [0, 1]
    alpha: np.ndarray | None  #: ``(H, W)`` float32 accumulated coverage ("over" on a clear canvas)
    height: np.ndarray | None  #: ``(H, W)`` float32 paint height field


def _window(strokes: StrokeSet, window) -> tuple[int, int, int, int]:
    if window is None:
        return 0, 0, strokes.height, strokes.width
    try:
        y0, x0, y1, x1 = (int(v) for v in window)
    except (TypeError, ValueError):
        raise ParameterError(f"window must be (y0, x0, y1, x1), got {window!r}") from None
    if not (0 <= y0 < y1 <= strokes.height and 0 <= x0 < x1 <= strokes.width):
        raise ParameterError(f"window {(y0, x0, y1, x1)} must lie inside the canvas "
                             f"{strokes.height}x{strokes.width} and be non-empty")
    return y0, x0, y1, x1


def _padded(n: int, h: int, w: int) -> np.ndarray:
    """Zeroed ``(n, h, w)`` float32 planes whose rows and planes do not start 4 KiB apart.

    Strides that are multiples of 4 KiB put a pixel's R, G and B (and the rows of a band) on
    the same L1 cache sets; on a 1024-wide canvas that made compositing 3x slower.
    """
    wp = -(-w // 16) * 16
    if wp % 64 == 0:
        wp += 16
    plane = h * wp
    plane += 16 * next(k for k in range(1, 64) if 128 <= (plane + 16 * k) % 1024 <= 896)
    buf = np.zeros(n * plane, dtype=np.float32)
    return np.lib.stride_tricks.as_strided(buf, (n, h, w), (plane * 4, wp * 4, 4), writeable=True)


def _aligned(shape: tuple[int, int], dtype) -> np.ndarray:
    """An uninitialised C-contiguous array starting on a 64-byte cache line."""
    dt = np.dtype(dtype)
    nbytes = shape[0] * shape[1] * dt.itemsize
    raw = np.empty(nbytes + 64, dtype=np.uint8)
    start = -raw.ctypes.data % 64
    return raw[start:start + nbytes].view(dt).reshape(shape)


def _canvas_planes(canvas, strokes: StrokeSet, h: int, w: int, extra: int) -> np.ndarray:
    planes = _padded(3 + extra, h, w)
    if canvas is None:
        canvas = strokes.background
    arr = np.asarray(canvas)
    if arr.ndim >= 2:
        img = check_image(canvas, name="canvas")
        if img.shape[:2] != (h, w):
            raise InputError(f"canvas must be {h}x{w} (the canvas or window), got {img.shape[0]}x{img.shape[1]}")
        planes[:3] = np.moveaxis(img, 2, 0) if img.ndim == 3 else img[None]
        return planes
    try:
        color = np.broadcast_to(np.asarray(arr, dtype=np.float64), (3,))
    except (ValueError, TypeError):
        raise ParameterError(f"canvas must be None, a gray level, an RGB colour or an image, got {canvas!r}") from None
    if not (np.isfinite(color).all() and color.min() >= 0 and color.max() <= 1):
        raise ParameterError(f"canvas colour must be in [0, 1], got {tuple(color.tolist())}")
    planes[:3] = color.astype(np.float32)[:, None, None]
    return planes


def _paint(strokes, p: RenderParams, canvas, seed, window, with_alpha: bool, with_height: bool):
    if not isinstance(strokes, StrokeSet):
        raise InputError(f"strokes must be a StrokeSet, got {type(strokes).__name__}")
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    y0, x0, y1, x1 = _window(strokes, window)
    h, w = y1 - y0, x1 - x0
    planes = _canvas_planes(canvas, strokes, h, w, int(with_height) + int(with_alpha))
    n = len(strokes)
    if n == 0:
        return planes
    from . import _render_kernels

    vx, vy, voff = polylines(strokes)
    if x0 or y0:
        vx -= np.float32(x0)
        vy -= np.float32(y0)
    table = _aligned((len(vx), _render_kernels.TABLE_COLUMNS), np.float32)
    sint = _aligned((n, 4), np.int64)
    arc = np.empty(len(vx), np.float32)
    _render_kernels.segment_table(vx, vy, voff, strokes.radius, h, w, table, sint, arc)

    band_rows = max(4, min(32, h // 16))  # >= 16 bands: work to share between the threads
    n_bands = -(-h // band_rows)
    ptr, items = _render_kernels.band_lists(strokes.painting_order(), sint[:, 2], sint[:, 3], band_rows, n_bands)
    perm = np.argsort((np.arange(n_bands) * 0.6180339887498949) % 1.0, kind="stable")
    if p.brush_texture:
        texture = texture_table(int(seed), p.bristle_strength, p.bristle_shade, _RIDGE)
        prof, toff = stroke_texture_keys(strokes.id, int(seed))
    else:
        texture = np.ones((1, N_BINS * SUB_BINS, 4), np.float32)
        prof, toff = np.zeros(n, np.int64), np.zeros(n, np.float32)
    sflt = _aligned((n, 8), np.float32)
    sflt[:, 0], sflt[:, 1], sflt[:, 2:5] = strokes.radius, strokes.opacity, strokes.color
    sflt[:, 5], sflt[:, 6], sflt[:, 7] = toff, prof, arc[voff[1:] - 1]
    f = np.float32
    raster = for_thread(_render_kernels.rasterize)  # serial beside another thread's kernels
    raster(planes, table, sint, sflt, ptr, items, perm.astype(np.int64), band_rows, texture,
           f(SUB_BINS / p.bristle_width), f(_THICKNESS), arc, f(_HEAD), f(p.bristle_fray),
           f(np.abs(texture[..., 1] - 1).max()), bool(p.brush_texture), bool(with_height),
           bool(with_alpha))
    return planes


def _picture(planes: np.ndarray) -> np.ndarray:
    """The colour planes as an ``(h, w, 3)`` contract image, clipped to [0, 1] (OpenCV's
    merge interleaves them five to seven times faster than NumPy's strided copy: 0.3 of the
    1.1 ms a half-size decision raster of a few strokes cost)."""
    import cv2

    image = cv2.merge([planes[0], planes[1], planes[2]])
    return np.clip(image, 0.0, 1.0, out=image)


def rasterize(strokes: StrokeSet, params: RenderParams | None = None, /, *, canvas=None, seed: int = 0,
              window=None, alpha: bool = False, height: bool = False, **overrides) -> Raster:
    """Paint *strokes* and return the unlit colours, and on request coverage and paint height.

    Parameters
    ----------
    strokes : StrokeSet
    params : RenderParams (or a subclass: a painter's parameters), mapping or None
        Rendering controls; keyword *overrides* are applied on top.
    canvas : None, float, RGB triple or image
        What the strokes are painted on: ``None`` takes ``strokes.background``; an image must
        have the size of the canvas (or of *window*) and is not modified.
    seed : int
        Seed of the bristle texture (with each stroke's id).  Same strokes + same seed = same
        picture.
    window : (y0, x0, y1, x1), optional
        Paint only this part of the canvas (rows ``y0:y1``, columns ``x0:x1``); the result is
        exactly that crop of the full rendering, at a fraction of the cost.
    alpha, height : bool
        Also return the accumulated coverage / the paint height field.

    Returns
    -------
    Raster
        ``image`` ``(h, w, 3)`` float32 in [0, 1]; ``alpha`` and ``height`` ``(h, w)`` or None.

    Notes
    -----
    Painting ``A`` then ``B`` onto ``rasterize(A).image`` gives the same colours as painting
    ``A + B`` at once when ``B``'s order keys follow ``A``'s: painters can render layer by layer.
    """
    p = RenderParams.from_call(params, overrides)
    planes = _paint(strokes, p, canvas, seed, window, alpha, height)
    return Raster(_picture(planes), planes[-1].copy() if alpha else None, planes[3].copy() if height else None)


def render_strokes(strokes: StrokeSet, params: RenderParams | None = None, /, *, canvas=None,
                   seed: int = 0, window=None, **overrides) -> np.ndarray:
    """Render *strokes* to a contract image, with Fast Paint Texture lighting when enabled.

    Takes the same arguments as :func:`rasterize`; returns ``(h, w, 3)`` float32 in [0, 1].
    With ``paint_texture``, the height field is offered as the debug view ``paint-height``.

    Examples
    --------
    >>> s = StrokeSet.from_lists([[(4, 4), (28, 20)]], radius=3, color=(0.8, 0.2, 0.1), shape=(32, 32))
    >>> render_strokes(s, brush_texture=False).shape
    (32, 32, 3)
    """
    p = RenderParams.from_call(params, overrides)
    planes = _paint(strokes, p, canvas, seed, window, False, p.paint_texture)
    if not p.paint_texture:
        return _picture(planes)
    debug.view("paint-height", planes[3], "scalar")
    return light_planar(planes[:3], planes[3], p.height_scale, p.light_azimuth, p.light_elevation,
                        p.specular, p.shininess)
