"""Moment-based strokes: Treavett & Chen (1997), Shiraishi & Yamaguchi (2000).

Technique ``moments`` (kind ``strokes``).  Each stroke is a rectangle that approximates the
local region of the photo around its location (tutorial Part I, "2nd order moments"):

1. **Colour-difference image.**  At a stroke's tentative location the stroke colour ``C`` is
   the photo's colour there; the photo is cropped to a square window of side ``S`` around it,
   and each pixel of the crop gets ``I = f(d(C, C_w))``, large where its colour is close to
   ``C``: ``f(d) = (1 - (d / d_0)^2)^2`` for ``d < d_0``, else 0, with ``d`` the CIE distance
   of the two colours (``color_distance`` is ``d_0``).
2. **Moments.**  ``M_lm = sum x^l y^m I(x, y)`` over the window give the centroid
   ``x_c = M10 / M00``, ``y_c = M01 / M00`` (the stroke's centre) and the central second
   moments ``a = M20/M00 - x_c^2``, ``b = 2 (M11/M00 - x_c y_c)``, ``c = M02/M00 - y_c^2``;
   the stroke is the rectangle with the same moments: angle ``theta = atan2(b, a - c) / 2``
   (along the major axis of the similar-coloured region), width
   ``w = sqrt(6 (a + c - sqrt(b^2 + (a - c)^2)))`` and length
   ``l = sqrt(6 (a + c + sqrt(b^2 + (a - c)^2)))``.  A window of one colour gives
   ``w = l = S``; an edge through it shrinks the stroke to its own side.
3. **Density.**  The *stroke area image* is ``M_00`` of every pixel's own window (how much of
   the window the pixel's colour explains): small in detail, ``S^2`` in flat regions.  The
   stroke density is inversely proportional to it (``density / M_00`` strokes per pixel), so
   detail gets many small strokes and flat regions few large ones, each pixel covered about
   ``density`` times.  The locations come from dithering this density map with error
   diffusion along a Hilbert curve (the paper's space-filling-curve dithering), randomised by
   the seed (the curve's offset and orientation, the starting error, a sub-pixel jitter).
4. **Multi-scale.**  ``scales`` window sides from ``window`` down to ``window_min`` (log
   spaced).  Each location uses the largest window of which its colour fills at least the
   fraction ``coherence`` (``M_00 / S^2``), the finest where none does: large strokes in flat
   regions, small ones in detail (after Nehab & Velho's multiscale variant).
5. **Order.**  Strokes are painted from the largest (``w l``) to the smallest, as in the paper,
   so the fine strokes of the detail end on top.

Two additions make the strokes read as brush strokes rather than as a mosaic of squares (set
``aspect = 1`` and ``anisotropy_min = 0``, preset ``moments:paper``, for the papers' plain
rectangles): a rectangle rounder than ``aspect`` is stretched along its axis to that length
over width, keeping its area; and where a window's moments are nearly isotropic (flat regions,
where ``theta`` is decided by noise) the stroke takes the direction of its anisotropic
neighbours, the largest window's doubled-angle field ``(a - c, b) / (a + c)`` interpolated from
where its length is at least ``anisotropy_min`` (:func:`brushwork.fields.orientation.fill_orientation`, as
Litwinowicz interpolates from strong edges).  Along a given direction the sides are the second
moments along and across it (``l = sqrt(12 var_along)``, ``w = sqrt(12 var_across)``), which
along the major axis are exactly the tutorial's ``l`` and ``w``.

The moments of all strokes are computed in one parallel numba loop over the strokes
(:mod:`._moments_kernels`), the stroke area image on a grid of a quarter window and
interpolated.  Strokes are straight two-point polylines with round caps whose radius is
``w / 2`` and whose total length is ``l`` (the renderer's strokes; the paper's are
rectangles).
"""

from __future__ import annotations

import math
from typing import Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..fields.blur import gaussian_blur
from ..fields.orientation import fill_orientation, guide_field
from ..guides import check_mask
from ..image import check_image, rgb_to_lab, to_rgb
from ..params import param
from ..registry import register
from ..rng import as_generator
from .curves import CURVES
from .litwinowicz import hole_dabs, render_painting
from .model import StrokeSet
from .render import RenderParams

__all__ = ["MomentsParams", "moments", "window_sides"]

_POLYLINE = CURVES.index("polyline")
_MIN_WIDTH = 2.0  # px: the thinnest brush (thinner strokes would neither read as paint nor cover)


class MomentsParams(RenderParams):
    """Parameters of the moment-based painter (defaults sized for photos ~500 px wide)."""

    window: float = param(32.0, "Side of the largest window, the size of the largest strokes, in pixels.",
                          symbol="S", ge=3.0, le=256.0, unit="px")
    window_min: float = param(8.0, "Side of the smallest window, in pixels.", symbol="S_min", ge=3.0,
                              le=256.0, unit="px")
    scales: int = param(3, "Number of window sides from window down to window_min (log spaced).",
                        ge=1, le=8)
    coherence: float = param(0.4, "Fraction of a window the stroke colour must fill (M00 / S^2) for that "
                                  "window to be used; otherwise the next smaller one.", ge=0.0, le=1.0)
    color_distance: float = param(12.0, "CIE Lab distance at which a colour stops counting as the stroke's "
                                        "in the colour-difference image.", symbol="d_0", gt=0.0, le=200.0)
    density: float = param(2.0, "Average number of strokes covering each pixel (strokes per pixel times "
                                "the stroke area image).", ge=0.25, le=16.0)
    width_scale: float = param(1.0, "Factor on every stroke's width w.", ge=0.1, le=4.0)
    length_scale: float = param(1.0, "Factor on every stroke's length l.", ge=0.1, le=4.0)
    aspect: float = param(3.0, "Smallest length over width of a stroke: rounder rectangles are "
                               "stretched along theta, keeping their area (1: the paper's rectangles).",
                          ge=1.0, le=16.0)
    blur_sigma: float = param(1.0, "Standard deviation of the Gaussian blur of the photo before the "
                                   "analysis and colour sampling, in pixels (0: none).", ge=0.0, le=16.0,
                              unit="px")
    anisotropy_min: float = param(0.3, "Moment anisotropy sqrt(b^2 + (a - c)^2) / (a + c) below which a stroke "
                                       "takes its angle from the orientation of its anisotropic neighbours, "
                                       "interpolated (0: always its own theta).", ge=0.0, le=1.0)
    opacity: float = param(1.0, "Opacity of every stroke.", symbol="alpha", ge=0.01, le=1.0)

    @model_validator(mode="after")
    def _ranges(self) -> Self:
        if self.window_min > self.window:
            raise ValueError(f"window_min ({self.window_min}) must not exceed window ({self.window})")
        return self


def window_sides(p: MomentsParams) -> list[float]:
    """The window sides of the scales, largest first (log spaced from ``window`` to ``window_min``)."""
    if p.scales == 1 or p.window_min == p.window:
        return [float(p.window)]
    ratio = p.window_min / p.window
    return [float(p.window * ratio ** (k / (p.scales - 1))) for k in range(p.scales)]


def _upsample(grid: np.ndarray, stride: int, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear interpolation of a grid sampled at pixels ``(i * stride, j * stride)``."""
    import cv2

    h, w = shape
    m = np.array([[1.0 / stride, 0.0, 0.0], [0.0, 1.0 / stride, 0.0]])
    return cv2.warpAffine(np.ascontiguousarray(grid, dtype=np.float32), m, (w, h),
                          flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE)


def _shapes(p: MomentsParams, mom: np.ndarray, direction=None) -> tuple[np.ndarray, ...]:
    """Direction, width and length of the painted strokes for moments *mom*."""
    tx, ty, width, length = _rectangles(mom, direction)
    width = width * p.width_scale
    length = length * p.length_scale
    if p.aspect > 1.0:  # stretch round rectangles along their axis, keeping their area
        stretch = np.sqrt(np.maximum(p.aspect * width / np.maximum(length, 1e-6), 1.0))
        width, length = width / stretch, length * stretch
    width = np.maximum(width, _MIN_WIDTH)
    return tx, ty, width, np.maximum(length, width)


def _capsule_area(width, length):
    """Area of a round-capped stroke of total length *length* and width *width*."""
    return width * length - (1.0 - math.pi / 4.0) * width * width


def _window_maps(p: MomentsParams, lab, sides, inv_d0sq, guide):
    """Per window side: ``M00`` over the window's area, and the painted area of the stroke
    fitted there, for every pixel (computed on a grid of a quarter window, interpolated); and
    the doubled-angle vector ``(a - c, b) / (a + c)`` of the largest window's moments."""
    from . import _moments_kernels as K

    _, h, w = lab.shape
    fractions, areas, doubled = [], [], None
    for side in sides:
        n = max(int(round(side)), 1)
        stride = max(1, n // 4)
        gy, gx = np.meshgrid(np.minimum(np.arange((h - 1) // stride + 2) * stride, h - 1),
                             np.minimum(np.arange((w - 1) // stride + 2) * stride, w - 1), indexing="ij")
        mom = np.empty((gx.size, 7), np.float64)
        K.stroke_moments(lab, gx.ravel().astype(np.float32), gy.ravel().astype(np.float32),
                         np.full(gx.size, n, np.float32), inv_d0sq, mom)
        _, _, width, length = _shapes(p, mom, None if guide is None else guide[gy.ravel(), gx.ravel()])
        fractions.append(_upsample((mom[:, 0] / mom[:, 6]).reshape(gx.shape).astype(np.float32), stride, (h, w)))
        areas.append(_upsample(_capsule_area(width, length).reshape(gx.shape).astype(np.float32), stride, (h, w)))
        if doubled is None:
            trace = np.maximum(mom[:, 3] + mom[:, 5], 1e-12)
            doubled = np.stack([_upsample(((mom[:, 3] - mom[:, 5]) / trace).reshape(gx.shape).astype(np.float32),
                                          stride, (h, w)),
                                _upsample((mom[:, 4] / trace).reshape(gx.shape).astype(np.float32), stride, (h, w))],
                               axis=-1)
    return fractions, areas, doubled


def _scale_maps(p: MomentsParams, lab, emphasis, inv_d0sq, guide):
    """Per pixel: the window side to use and the area of its stroke (the density's divisor).

    Automatic: the largest window the pixel's colour fills to ``coherence``.  With an emphasis
    mask ``e``: the side ``window * (window_min / window)^e`` and the stroke area interpolated
    between the two nearest scales.
    """
    sides = window_sides(p)
    if emphasis is not None and len(sides) == 1:
        sides = [float(p.window), float(p.window_min)]
    fractions, areas, doubled = _window_maps(p, lab, sides, inv_d0sq, guide)
    debug.view("area-fraction", fractions[0], "unit")
    last = len(sides) - 1
    if emphasis is not None:
        side = (p.window * (p.window_min / p.window) ** emphasis).astype(np.float32)
        if last == 0:
            return side, areas[0], doubled
        t = emphasis * np.float32(last)
        lo = np.minimum(t.astype(np.int64), last - 1)
        f = t - lo
        return side, (1 - f) * np.choose(lo, areas) + f * np.choose(lo + 1, areas), doubled
    h, w = lab.shape[1:]
    level = np.full((h, w), last, np.int64)
    for k in range(last - 1, -1, -1):
        level[fractions[k] >= p.coherence] = k
    return np.asarray(sides, np.float32)[level], np.choose(level, areas), doubled


def _locations(density: np.ndarray, rng) -> tuple[np.ndarray, np.ndarray]:
    """Integer pixels of the stroke locations: Hilbert-curve error diffusion of *density*.

    The seed places the image in the curve's square (offset, mirror, transpose) and draws the
    starting error."""
    from . import _moments_kernels as K

    h, w = density.shape
    order = max(1, math.ceil(math.log2(max(h, w))))
    side = 1 << order
    flip_y, flip_x, transpose = (bool(v) for v in rng.integers(2, size=3))
    d = density[::-1 if flip_y else 1, ::-1 if flip_x else 1]
    if transpose:
        d = d.T
    d = np.ascontiguousarray(d)
    dh, dw = d.shape
    ox, oy = int(rng.integers(side - dw + 1)), int(rng.integers(side - dh + 1))
    out = np.empty((int(d.sum(dtype=np.float64)) + 2, 2), np.int64)
    n = K.hilbert_dither(d, order, ox, oy, float(rng.uniform(0.0, 1.0)), out)
    x, y = out[:n, 0], out[:n, 1]
    if transpose:
        x, y = y, x
    return (w - 1 - x if flip_x else x.copy()), (h - 1 - y if flip_y else y.copy())


def _rectangles(mom: np.ndarray, direction=None) -> tuple[np.ndarray, ...]:
    """Direction ``(tx, ty)``, width and length of the moment-equivalent rectangles.

    The direction is ``theta = atan2(b, a - c) / 2`` (the major axis), or *direction* ``(n, 2)``
    where given (rows of NaN: keep theta).  The sides are the second moments along and across
    the direction, ``l = sqrt(12 var_along)`` and ``w = sqrt(12 var_across)``: along the major
    axis exactly the tutorial's ``l = sqrt(6 (a + c + root))`` and ``w = sqrt(6 (a + c - root))``.
    """
    a, b, c = (mom[:, k].astype(np.float64) for k in (3, 4, 5))
    theta = 0.5 * np.arctan2(b, a - c)
    tx, ty = np.cos(theta), np.sin(theta)
    if direction is not None:
        given = np.isfinite(direction[:, 0])
        tx = np.where(given, direction[:, 0], tx)
        ty = np.where(given, direction[:, 1], ty)
    length = np.sqrt(12.0 * np.maximum(a * tx * tx + b * tx * ty + c * ty * ty, 0.0))
    width = np.sqrt(12.0 * np.maximum(a * ty * ty - b * tx * ty + c * tx * tx, 0.0))
    return tx, ty, width, length


def _anisotropy(mom: np.ndarray) -> np.ndarray:
    """``sqrt(b^2 + (a - c)^2) / (a + c)`` in [0, 1]: 0 for a round region, 1 for a line."""
    a, b, c = mom[:, 3], mom[:, 4], mom[:, 5]
    return np.hypot(b, a - c) / np.maximum(a + c, 1e-12)


def _moment_field(doubled: np.ndarray, threshold: float):
    """The moments' own orientation where they are anisotropic, interpolated elsewhere."""
    known = np.hypot(doubled[..., 0], doubled[..., 1]) >= threshold
    if not known.any():
        return None
    half = 0.5 * np.arctan2(doubled[..., 1], doubled[..., 0])
    raw = np.ascontiguousarray(np.stack([np.cos(half), np.sin(half)], axis=-1), dtype=np.float32)
    return fill_orientation(raw, known)


@register("moments", params=MomentsParams, kind="strokes", references=["treavett1997", "shiraishi2000"],
          render=render_painting)
def moments(image: np.ndarray, params: MomentsParams | None = None, /, *, seed=None, orientation=None,
            emphasis=None, **overrides) -> StrokeSet:
    """Rectangular strokes fitted to the photo by the image moments of local colour differences.

    Parameters
    ----------
    image : numpy.ndarray
        Contract image, ``(H, W)`` or ``(H, W, 3)`` float in [0, 1]; not modified.
    params : MomentsParams, mapping or None
        Parameters; keyword *overrides* are applied on top.
    seed : int, numpy.random.Generator or None
        Randomness of the dithering (curve offset and orientation, starting error), of the
        sub-pixel jitter and of the order among strokes of equal size; same seed, same strokes.
    orientation : array_like, optional
        User orientation guide replacing the moments' angle ``theta``: ``(H, W)`` stroke angles
        in radians (from +x towards +y; NaN where unknown) or ``(H, W, 2)`` vectors (zero where
        unknown); unknown pixels are interpolated (:func:`brushwork.fields.orientation.guide_field`).  Width and
        length are then the equivalent rectangle's along and across the guide.
    emphasis : array_like, optional
        ``(H, W)`` grey mask in [0, 1] replacing the detail measure (the stroke area image and
        the choice of scale): the window shrinks from ``window`` where the mask is 0 to
        ``window_min`` where it is 1 (log scale), and the density divides by the area of the
        strokes fitted in windows of that size: more, smaller strokes where it is bright.

    Returns
    -------
    StrokeSet
        Straight strokes, largest painted first (order keys ``0 .. n - 1``), on a background
        of the image's mean colour; then a dab on every spot no stroke covers, painted first
        (negative order keys), so the canvas is always fully painted.

    Notes
    -----
    Deviations from the papers: colour distances are CIE L*a*b* (the paper: L*u*v*); the
    dithering is plain error diffusion along a randomly placed Hilbert curve instead of Velho
    and Gomes' clustered space-filling-curve dithering; the density has a ceiling (the stroke
    area image is clamped to at least ``(window_min / 2)^2``) so that single odd pixels do not
    draw a swarm of strokes; the multi-scale choice of window is ours (after Nehab and Velho
    2002); strokes have round caps (total length ``l``, width ``w``, at least 2 px), the
    ``aspect`` stretch and the interpolated direction of isotropic windows are ours (module
    docstring), and so are the gap-filling dabs.  Pixels count as unit boxes in the second
    moments (``+1/12``), so that a window of one colour gives exactly ``w = l = S``; windows
    have an odd side (``2 floor(S / 2) + 1``) so that they are centred on their pixel.

    Debug views: ``area-fraction`` (``M00 / S^2`` of the largest window), ``orientation`` (the
    interpolated moment field, or the user's guide), ``window`` (the side chosen per pixel over
    ``window``), ``density`` (strokes per pixel, scaled to its maximum).
    """
    p = MomentsParams.from_call(params, overrides)
    img = check_image(image)
    rng = as_generator(seed)
    h, w = img.shape[:2]
    rgb = to_rgb(img)
    src = np.ascontiguousarray(np.clip(gaussian_blur(rgb, p.blur_sigma), 0.0, 1.0)) if p.blur_sigma > 0 else rgb
    lab = rgb_to_lab(src, planar=True)
    inv_d0sq = np.float32(1.0 / (p.color_distance * p.color_distance))
    emph = check_mask(emphasis, (h, w)) if emphasis is not None else None
    guide = None
    if orientation is not None:
        raw, known = guide_field(orientation, (h, w))
        guide = fill_orientation(raw, known)
        debug.view("orientation", guide, "orientation")

    side, area, doubled = _scale_maps(p, lab, emph, inv_d0sq, guide)
    field = guide
    if guide is None and p.anisotropy_min > 0:
        field = _moment_field(doubled, p.anisotropy_min)
        if field is not None:
            debug.view("orientation", field, "orientation")
    debug.view("window", side / np.float32(p.window), "unit")
    density = (np.float32(p.density) / np.maximum(area, np.float32(p.window_min ** 2 / 4.0))).astype(np.float32)
    debug.view("density", density / density.max(), "unit")
    px, py = _locations(np.ascontiguousarray(density), rng)
    n = px.size

    from . import _moments_kernels as K

    mom = np.empty((n, 7), np.float64)
    K.stroke_moments(lab, px.astype(np.float32), py.astype(np.float32), side[py, px], inv_d0sq, mom)
    direction = None
    if field is not None:
        direction = field[py, px].astype(np.float64)
        if guide is None:  # the field only turns the strokes whose own moments are round
            direction[_anisotropy(mom) >= p.anisotropy_min] = np.nan
    tx, ty, width, length = _shapes(p, mom, direction)
    cx = np.clip(px + mom[:, 1] + rng.uniform(-0.5, 0.5, n), -0.5, w - 0.5)
    cy = np.clip(py + mom[:, 2] + rng.uniform(-0.5, 0.5, n), -0.5, h - 0.5)
    radius = 0.5 * width
    half = 0.5 * np.maximum(length - width, 0.0)
    points = np.empty((n, 2, 2))
    points[:, 0, 0], points[:, 0, 1] = cx - half * tx, cy - half * ty
    points[:, 1, 0], points[:, 1, 1] = cx + half * tx, cy + half * ty
    points = points.reshape(-1, 2)
    order = np.argsort(np.argsort(-(width * length) + rng.uniform(0.0, 1e-3, n), kind="stable")).astype(np.float64)
    color = src[py, px]

    # Spots no stroke covers get a dab each (a quarter window across), painted first.
    dabs, dab_radius = hole_dabs(points, np.arange(0, 2 * n + 1, 2), radius, np.maximum(side / 4.0, 1.0))
    m = len(dabs)
    if m:
        points = np.concatenate([points, np.repeat(dabs, 2, axis=0)])
        radius = np.concatenate([radius, dab_radius])
        order = np.concatenate([order, rng.permutation(m) - float(m)])
        ix = np.clip(np.rint(dabs[:, 0]).astype(np.int64), 0, w - 1)
        iy = np.clip(np.rint(dabs[:, 1]).astype(np.int64), 0, h - 1)
        color = np.concatenate([color, src[iy, ix]])
    k = n + m
    meta = {"technique": "moments", "seed": int(seed) if isinstance(seed, (int, np.integer)) else None}
    return StrokeSet(points, np.arange(0, 2 * k + 1, 2), radius, color, p.opacity, shape=(h, w), order=order,
                     curve=np.full(k, _POLYLINE, np.uint8),
                     background=tuple(float(v) for v in rgb.reshape(-1, 3).mean(axis=0)), meta=meta)
