"""Haeberli (1990), "Paint by numbers": strokes placed by hand or pseudo-randomly (Haggerty 1991).

Haeberli's painting is an ordered list of brush strokes; the user places each stroke (position,
size, order) and the program samples its colour — and, with orientable brushes, its direction —
from the photo, optionally adding RGB noise for an impressionist effect.  :func:`paint_by_numbers`
is that semi-automatic painter: give it the user's list (a JSON file or a list of dicts) and it
returns exactly those strokes.  The same function will back interactive painting in the web
studio.

The automatic variant after Haggerty (1991), technique ``haeberli`` (tutorial Part I, "Paint by
numbers: pseudo-random"): strokes are placed regularly or at random, their scale comes from the
Sobel edge magnitude of the blurred image (small strokes where there is detail), they are
painted in random order, and each is a short brush — a rectangle/ellipse, here a straight
round-capped stroke of length ``size`` and width ``size / aspect`` — turned along the edge
(normal to the gradient).

Placement keeps the paint coverage even although the scale varies: the local spacing is
``sqrt(area / density)`` for the local stroke area, so about ``density`` strokes cover each
pixel everywhere.  ``grid`` placement puts the strokes on a quadtree of regular lattices (each
place takes the lattice whose spacing fits its stroke size, the coarse lattices in flat regions
and the fine ones along edges); ``random`` keeps the points of the finest lattice with
probability ``(g / spacing)^2``, jittered within their cells.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Literal, Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..errors import InputError
from ..fields import sobel_gradients
from ..fields.orientation import stroke_orientation
from ..guides import check_mask
from ..image import check_image, to_rgb
from ..params import param
from ..registry import register
from ..rng import as_generator
from .curves import CURVES
from .litwinowicz import bilinear_colors, blurred_intensity, hole_dabs, nearest_sample, render_painting
from .model import StrokeSet
from .render import RenderParams

__all__ = ["HaeberliParams", "haeberli", "paint_by_numbers"]

_POLYLINE = CURVES.index("polyline")
_KEYS = {"position", "size", "order", "angle"}


class HaeberliParams(RenderParams):
    """Parameters of Haeberli's paint by numbers (the automatic variant after Haggerty)."""

    placement: Literal["grid", "random"] = param("grid", "Where strokes go: regular lattices or random points.")
    density: float = param(2.0, "Average number of strokes covering each pixel.", ge=0.25, le=16.0)
    size_min: float = param(4.0, "Stroke length where the edge magnitude is strongest, in pixels.",
                            ge=1.0, le=256.0, unit="px")
    size_max: float = param(24.0, "Stroke length in flat regions, in pixels.", ge=1.0, le=256.0, unit="px")
    edge_scale: float = param(0.06, "Sobel magnitude (intensity per pixel) at which strokes reach size_min.",
                              gt=0.0, le=1.0)
    aspect: float = param(3.0, "Length of a stroke over its width (1: round dabs).", ge=1.0, le=16.0)
    size_jitter: float = param(0.2, "Random change of each stroke's size, uniform in +- this fraction.",
                               ge=0.0, le=0.9)
    jitter: float = param(0.5, "Random offset of grid strokes, as a fraction of their spacing.", ge=0.0, le=1.0)
    blur_sigma: float = param(1.5, "Standard deviation of the Gaussian blur before the Sobel filter, "
                                   "in pixels (0: none).", ge=0.0, le=16.0, unit="px")
    interpolate: bool = param(False, "Interpolate the orientation of weak-gradient regions from the "
                                     "strong edges.")
    orientation_threshold: float = param(0.02, "Sobel magnitude from which an edge keeps its own direction "
                                               "when interpolating.", ge=0.0, le=1.0)
    rgb_noise: float = param(0.04, "Random change of each colour channel, uniform in +- this "
                                   "(Haeberli's RGB noise).", ge=0.0, le=0.5)
    angle_jitter: float = param(0.0, "Random turn of each stroke, uniform in +- this many degrees.",
                                symbol="Delta theta", ge=0.0, le=90.0, unit="deg")
    order: Literal["random", "coarse-to-fine"] = param("random", "Painting order: random (Haggerty) or "
                                                                 "large strokes first.")
    opacity: float = param(1.0, "Opacity of every stroke.", symbol="alpha", ge=0.01, le=1.0)

    @model_validator(mode="after")
    def _ranges(self) -> Self:
        if self.size_min > self.size_max:
            raise ValueError(f"size_min ({self.size_min}) must not exceed size_max ({self.size_max})")
        return self


def _capsule(size, aspect: float):
    """Radius and segment half-length of a brush of length *size* and width ``size / aspect``."""
    radius = size / (2.0 * aspect)
    return radius, np.maximum(size / 2.0 - radius, 0.0)


def _segments(cx, cy, tx, ty, half) -> np.ndarray:
    """End points ``(2 n, 2)`` of straight strokes centred on ``(cx, cy)`` along ``(tx, ty)``."""
    pts = np.empty((cx.size, 2, 2))
    pts[:, 0, 0], pts[:, 0, 1] = cx - half * tx, cy - half * ty
    pts[:, 1, 0], pts[:, 1, 1] = cx + half * tx, cy + half * ty
    return pts.reshape(-1, 2)


def _stroke_set(points, radius, color, order, opacity, rgb, meta) -> StrokeSet:
    n = radius.size
    return StrokeSet(points, np.arange(0, 2 * n + 1, 2), radius, color, opacity, shape=rgb.shape[:2],
                     order=order, curve=np.full(n, _POLYLINE, np.uint8),
                     background=tuple(float(v) for v in rgb.reshape(-1, 3).mean(axis=0)), meta=meta)


def _sample(rgb, cx, cy, noise, rng):
    color = bilinear_colors(rgb, cx.astype(np.float32), cy.astype(np.float32))
    if noise > 0:
        color = np.clip(color + rng.uniform(-noise, noise, color.shape), 0.0, 1.0)
    return color


def _read_placements(placements, shape) -> tuple[np.ndarray, ...]:
    """Validate the user's list: ``(x, y, size, order, angle)`` arrays (angle NaN where not given)."""
    where = "placements"
    if isinstance(placements, (str, Path)):
        where = f"'{placements}'"
        try:
            placements = json.loads(Path(placements).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"{where}: cannot read placements ({exc.__class__.__name__}: {exc})") from None
        except json.JSONDecodeError as exc:
            raise InputError(f"{where}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    if isinstance(placements, Mapping) and "placements" in placements:
        placements = placements["placements"]
    if not isinstance(placements, Sequence) or isinstance(placements, (str, bytes)):
        raise InputError(f"{where}: expected a list of strokes {{position, size, order, angle}}")
    h, w = shape
    rows = []
    for i, item in enumerate(placements):
        if not isinstance(item, Mapping) or not {"position", "size"} <= set(item) or set(item) - _KEYS:
            raise InputError(f"{where}: stroke {i} must have 'position' and 'size' and optionally "
                             f"'order' and 'angle' (degrees), got {item!r}"[:300])
        try:
            x, y = (float(v) for v in item["position"])
            row = (x, y, float(item["size"]), float(item.get("order", i)),
                   float(item["angle"]) if item.get("angle") is not None else math.nan)
        except (TypeError, ValueError):
            raise InputError(f"{where}: stroke {i} needs a position [x, y] and numbers for size, order "
                             f"and angle, got {item!r}"[:300]) from None
        if not all(math.isfinite(v) for v in row[:4]) or math.isinf(row[4]):
            raise InputError(f"{where}: stroke {i} has a value that is not finite")
        if not (-0.5 <= x <= w - 0.5 and -0.5 <= y <= h - 0.5):
            raise InputError(f"{where}: stroke {i} at ({x:g}, {y:g}) lies outside the {w}x{h} canvas")
        if not 0 < row[2] <= 4 * max(h, w):
            raise InputError(f"{where}: stroke {i} has size {row[2]:g}; it must be > 0 and at most "
                             f"{4 * max(h, w)} px")
        rows.append(row)
    arr = np.array(rows, dtype=np.float64).reshape(-1, 5)
    return tuple(arr[:, k] for k in range(5))


def _analyse(img, p: HaeberliParams, orientation):
    gx, gy = sobel_gradients(blurred_intensity(img, p.blur_sigma))
    mag = np.hypot(gx, gy).astype(np.float32)
    debug.view("edge-magnitude", mag, "scalar")
    tangent, _ = stroke_orientation(gx, gy, threshold=p.orientation_threshold, interpolate=p.interpolate,
                                    orientation=orientation)
    return mag, tangent


def paint_by_numbers(image: np.ndarray, placements, *, aspect: float = 3.0, rgb_noise: float = 0.0,
                     opacity: float = 1.0, blur_sigma: float = 1.5, orientation=None, seed=None,
                     params: HaeberliParams | None = None) -> StrokeSet:
    """Haeberli's semi-automatic painting: the user's strokes, coloured and turned by the photo.

    Parameters
    ----------
    image : numpy.ndarray
        Contract image (the photo the colours and directions come from); not modified.
    placements : path, str or list of dict
        A JSON file (a list, or an object with a ``"placements"`` list) or the list itself; each
        stroke ``{"position": [x, y], "size": s, "order": o, "angle": a}`` with the position in
        pixels (``image[y, x]``), the brush length ``s`` in pixels (its width is ``s / aspect``),
        an optional painting-order key (default: the list index; smaller is painted first) and
        an optional angle in degrees from +x towards +y (default: along the photo's edge there).
    aspect, rgb_noise, opacity, blur_sigma : float
        Brush length over width, uniform noise added to each colour channel, stroke opacity,
        and the blur before the Sobel filter whose gradient orients the strokes.
    orientation : array_like, optional
        Orientation guide replacing the photo's (see :func:`brushwork.fields.orientation.guide_field`).
    seed : int, numpy.random.Generator or None
        Randomness of the RGB noise.
    params : HaeberliParams, optional
        Used by the ``haeberli`` technique: takes ``aspect``, ``rgb_noise``, ``opacity``,
        ``blur_sigma`` and the orientation settings from it instead.

    Returns
    -------
    StrokeSet
        Exactly one straight stroke per placement, in the given order, centred on its position;
        with ``rgb_noise = 0`` its colour is the photo's (bilinear) value there.

    Raises
    ------
    InputError
        A malformed list: missing or unknown keys, non-numbers, a position off the canvas, a size
        that is not positive.
    """
    p = params if params is not None else HaeberliParams(aspect=aspect, rgb_noise=rgb_noise, opacity=opacity,
                                                         blur_sigma=blur_sigma)
    img = check_image(image)
    rgb = to_rgb(img)
    rng = as_generator(seed)
    shape = img.shape[:2]
    x, y, size, order, angle = _read_placements(placements, shape)
    tx, ty = np.ones_like(x), np.zeros_like(x)
    if np.isnan(angle).any():
        _, tangent = _analyse(img, p, orientation)
        t = nearest_sample(tangent, x, y).astype(np.float64)
        tx, ty = t[:, 0], t[:, 1]
    given = ~np.isnan(angle)
    tx = np.where(given, np.cos(np.radians(np.nan_to_num(angle))), tx)
    ty = np.where(given, np.sin(np.radians(np.nan_to_num(angle))), ty)
    color = _sample(rgb, x, y, p.rgb_noise, rng)
    radius, half = _capsule(size, p.aspect)
    return _stroke_set(_segments(x, y, tx, ty, half), radius, color, order, p.opacity, rgb,
                       {"technique": "haeberli", "mode": "paint-by-numbers"})


def _stroke_area(size, aspect: float):
    radius, half = _capsule(size, aspect)
    return 4.0 * radius * half + math.pi * radius * radius


def _place(p: HaeberliParams, size_map: np.ndarray, rng) -> tuple[np.ndarray, np.ndarray]:
    """Stroke centres whose local spacing is ``sqrt(area / density)`` (see the module docstring)."""
    h, w = size_map.shape
    spacing_map = np.sqrt(_stroke_area(size_map, p.aspect) / p.density)
    g = max(float(np.sqrt(_stroke_area(p.size_min * (1 - p.size_jitter), p.aspect) / p.density)), 0.75)
    if p.placement == "random":
        xs = np.arange(0.0, w, g)
        ys = np.arange(0.0, h, g)
        x, y = (a.ravel() for a in np.meshgrid(xs, ys))
        x = x + rng.uniform(0.0, g, x.size) - 0.5
        y = y + rng.uniform(0.0, g, y.size) - 0.5
        keep = rng.uniform(0.0, 1.0, x.size) < (g / nearest_sample(spacing_map, x, y)) ** 2
        return np.clip(x[keep], -0.5, w - 0.5), np.clip(y[keep], -0.5, h - 0.5)
    levels = max(int(math.ceil(math.log2(max(float(spacing_map.max()) / g, 1.0)))) + 1, 1)
    out_x, out_y = [], []
    for k in range(levels):
        step = g * 2 ** k
        xs = np.arange(step / 2, w + step / 2, step) - 0.5
        ys = np.arange(step / 2, h + step / 2, step) - 0.5
        x, y = (a.ravel() for a in np.meshgrid(xs, ys))
        level = np.floor(np.log2(np.maximum(nearest_sample(spacing_map, x, y) / g, 1.0)))
        keep = np.minimum(level, levels - 1) == k
        x, y = x[keep], y[keep]
        out_x.append(x + rng.uniform(-0.5, 0.5, x.size) * p.jitter * step)
        out_y.append(y + rng.uniform(-0.5, 0.5, y.size) * p.jitter * step)
    return (np.clip(np.concatenate(out_x), -0.5, w - 0.5), np.clip(np.concatenate(out_y), -0.5, h - 0.5))


@register("haeberli", params=HaeberliParams, kind="strokes", references=["haeberli1990", "haggerty1991"],
          render=render_painting)
def haeberli(image: np.ndarray, params: HaeberliParams | None = None, /, *, seed=None, placements=None,
             orientation=None, emphasis=None, **overrides) -> StrokeSet:
    """Paint by numbers: short brushes sized by the edge magnitude, in random order.

    Parameters
    ----------
    image : numpy.ndarray
        Contract image, ``(H, W)`` or ``(H, W, 3)`` float in [0, 1]; not modified.
    params : HaeberliParams, mapping or None
        Parameters; keyword *overrides* are applied on top.
    seed : int, numpy.random.Generator or None
        Randomness of placement, sizes, order and noise; same seed, same strokes.
    placements : path, str or list of dict, optional
        The user's stroke list: switches to the semi-automatic painter
        (:func:`paint_by_numbers`, which uses ``aspect``, ``rgb_noise``, ``opacity``, the blur
        and orientation settings of *params*).
    orientation : array_like, optional
        Orientation guide replacing the image's: ``(H, W)`` angles in radians from +x towards +y
        (NaN where unknown) or ``(H, W, 2)`` vectors (zero where unknown).
    emphasis : array_like, optional
        ``(H, W)`` grey mask in [0, 1] replacing the normalised Sobel magnitude: strokes shrink
        from ``size_max`` where it is 0 to ``size_min`` where it is 1 (and grow denser there).

    Returns
    -------
    StrokeSet
        Straight strokes on a background of the image's mean colour.

    Notes
    -----
    The stroke scale is ``size_max + (size_min - size_max) e`` with
    ``e = min(|grad| / edge_scale, 1)`` (or the emphasis mask), times a random factor in
    ``1 +- size_jitter``.  Haggerty's placement has one stroke per grid cell at a fixed spacing;
    here the spacing follows the stroke size so that small strokes leave no holes (the module
    docstring), and spots no stroke covers (random placement leaves ``exp(-density)`` of the
    canvas bare) get a dab of the local brush radius, painted first (negative order keys).
    Brushes are round-capped strokes rather than Haeberli's rectangles, ellipses and textured
    shapes; they are oriented normal to the gradient of the blurred luma (along the edges), as
    in Haeberli's orientable strokes.  ``order = "coarse-to-fine"`` paints large strokes first (after
    Hertzmann 1998) and keeps the detail that random order paints over.
    """
    p = HaeberliParams.from_call(params, overrides)
    if placements is not None:
        return paint_by_numbers(image, placements, orientation=orientation, seed=seed, params=p)
    img = check_image(image)
    rng = as_generator(seed)
    h, w = img.shape[:2]
    rgb = to_rgb(img)
    mag, tangent = _analyse(img, p, orientation)
    detail = (check_mask(emphasis, (h, w)) if emphasis is not None
              else np.minimum(mag / np.float32(p.edge_scale), np.float32(1.0)))
    debug.view("detail", detail, "unit")
    size_map = p.size_max + (p.size_min - p.size_max) * detail
    cx, cy = _place(p, size_map, rng)
    n = cx.size
    size = nearest_sample(size_map, cx, cy) * rng.uniform(1.0 - p.size_jitter, 1.0 + p.size_jitter, n)
    t = nearest_sample(tangent, cx, cy).astype(np.float64)
    turn = np.radians(rng.uniform(-p.angle_jitter, p.angle_jitter, n))
    tx = t[:, 0] * np.cos(turn) - t[:, 1] * np.sin(turn)
    ty = t[:, 0] * np.sin(turn) + t[:, 1] * np.cos(turn)
    if p.order == "random":
        order = rng.permutation(n).astype(np.float64)
    else:
        order = np.argsort(np.argsort(-size + rng.uniform(0.0, 1e-3, n), kind="stable")).astype(np.float64)
    radius, half = _capsule(size, p.aspect)
    points = _segments(cx, cy, tx, ty, half)
    # Holes between the strokes (random placement leaves exp(-density) of the canvas bare) get a
    # dab of the local brush radius each, painted first.
    dabs, dab_radius = hole_dabs(points, np.arange(0, 2 * n + 1, 2), radius,
                                 np.maximum(size_map / (2.0 * p.aspect), 1.0))
    m = len(dabs)
    if m:
        points = np.concatenate([points, np.repeat(dabs, 2, axis=0)])
        cx, cy = np.concatenate([cx, dabs[:, 0]]), np.concatenate([cy, dabs[:, 1]])
        radius = np.concatenate([radius, dab_radius])
        order = np.concatenate([order, rng.permutation(m) - float(m)])
    color = _sample(rgb, cx, cy, p.rgb_noise, rng)
    meta = {"technique": "haeberli", "seed": int(seed) if isinstance(seed, (int, np.integer)) else None}
    return _stroke_set(points, radius, color, order, p.opacity, rgb, meta)
