"""Litwinowicz (1997), "Processing images and video for an impressionist effect": still images.

Technique ``litwinowicz`` (kind ``strokes``).  The paper's recipe for one frame:

1. **Seeding.**  Stroke centres on a regular grid, every ``spacing`` pixels (the paper: every
   2 pixels), each moved by a random offset (``jitter``), and painted in random order, which
   hides the regularity of the grid.
2. **Per-stroke attributes**, drawn once per stroke: length in ``[length_min, length_max]``
   and radius in ``[radius_min, radius_max]`` (the paper: 4-10 and 1.5-2 pixels); colour
   bilinearly sampled at the centre, then perturbed by ``Delta r, Delta g, Delta b`` uniform in
   ``[-color_jitter, color_jitter]`` (the paper: +-15 of 255) and scaled by an intensity factor
   uniform in ``[1 - intensity_jitter, 1 + intensity_jitter]`` (0.85-1.15); angle perturbed
   by ``Delta theta`` uniform in ``[-angle_jitter, angle_jitter]`` (+-15 degrees).
3. **Orientation.**  The image's intensity is blurred (``blur_sigma``) and Sobel filtered; a
   stroke runs normal to the gradient, along the edge.  Where the gradient magnitude is below
   ``orientation_threshold`` the gradient is discarded and the direction is interpolated from
   the strong edges around (the paper: a thin-plate spline; here a harmonic fill of the
   doubled-angle field, :mod:`brushwork.fields.orientation`).
4. **Clipping.**  From its centre each stroke grows in both directions in unit steps until it
   reaches half its length or finds an edge: *the Sobel magnitude of the blurred image decreases
   in the direction the stroke is growing* — the stroke ends on the crest of the edge, so its
   paint (its radius) spills at most a radius across it.  ``clip = false`` paints the full
   length regardless (the paper's unclipped figure).
5. **Rendering** with the stroke model's anti-aliased round-capped strokes (:mod:`.render`),
   whose bristle texture stands in for the paper's textured brush.

Strokes are straight two-point polylines, as in the paper; ``curved = true`` instead traces
each half along the (interpolated) tangent field, a streamline drawn as a Catmull-Rom curve
through a control point every two pixels (an extension, closer to Hertzmann 1998).
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple, Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..fields import sobel_gradients
from ..fields.blur import gaussian_blur
from ..fields.orientation import stroke_orientation
from ..guides import check_mask
from ..image import check_image, luma, to_rgb
from ..jit import sized
from ..params import param
from ..registry import register
from ..rng import as_generator
from .curves import CURVES
from .model import StrokeSet
from .render import RenderParams, render_strokes

__all__ = ["LitwinowiczParams", "litwinowicz", "render_painting", "StrokeFields",
           "stroke_fields", "stroke_directions", "stroke_colors", "grow_strokes", "grow_lengths", "seed_grid",
           "nearest_sample", "bilinear_colors", "blurred_intensity", "hole_dabs"]

_STEP = 1.0      # px: the growth samples the edge magnitude every pixel
_EVERY = 2       # curved strokes: a control point every 2 steps
_COVER_MARGIN = 0.5  # px: a pixel is (all but) wholly painted within radius - 0.5 of a stroke axis


class LitwinowiczParams(RenderParams):
    """Parameters of Litwinowicz's impressionist strokes (defaults sized for ~1 megapixel photos;
    the paper's 640x480 frames used spacing 2, radius 1.5-2 and length 4-10)."""

    spacing: float = param(3.0, "Distance between stroke centres on the seeding grid, in pixels.",
                           ge=1.0, le=64.0, unit="px")
    jitter: float = param(0.5, "Random offset of each centre, as a fraction of the spacing "
                               "(1: anywhere in its cell).", ge=0.0, le=1.0)
    radius_min: float = param(1.5, "Smallest brush radius, in pixels.", ge=0.5, le=32.0, unit="px")
    radius_max: float = param(2.5, "Largest brush radius, in pixels.", ge=0.5, le=32.0, unit="px")
    length_min: float = param(4.0, "Shortest stroke length (end to end, before clipping), in pixels.",
                              ge=0.0, le=256.0, unit="px")
    length_max: float = param(10.0, "Longest stroke length (end to end, before clipping), in pixels.",
                              ge=0.0, le=512.0, unit="px")
    clip: bool = param(True, "Stop strokes at edges: where the blurred image's Sobel magnitude starts "
                             "to fall.")
    clip_threshold: float = param(0.02, "Smallest Sobel magnitude of an edge that clips strokes "
                                        "(intensity per pixel; 0: every fall).", ge=0.0, le=1.0)
    blur_sigma: float = param(2.0, "Standard deviation of the Gaussian blur before the Sobel filter, "
                                   "in pixels (0: none).", ge=0.0, le=16.0, unit="px")
    interpolate: bool = param(True, "Interpolate the orientation of weak-gradient regions from the "
                                    "strong edges.")
    orientation_threshold: float = param(0.02, "Sobel magnitude from which an edge is strong and keeps its "
                                               "own direction (intensity per pixel).", ge=0.0, le=1.0)
    color_jitter: float = param(0.06, "Random change of each colour channel, uniform in +- this "
                                      "(the paper: 15 of 255).",
                                symbol="Delta r, Delta g, Delta b", ge=0.0, le=0.5)
    intensity_jitter: float = param(0.15, "Random scaling of the colour, uniform in 1 +- this.",
                                    symbol="Delta i", ge=0.0, le=0.5)
    angle_jitter: float = param(15.0, "Random turn of each stroke, uniform in +- this many degrees.",
                                symbol="Delta theta", ge=0.0, le=90.0, unit="deg")
    color_source: Literal["image", "blurred"] = param("image", "Sample stroke colours from the image or "
                                                               "from its blurred version.")
    curved: bool = param(False, "Bend strokes along the orientation field instead of painting straight lines.")
    opacity: float = param(1.0, "Opacity of every stroke.", symbol="alpha", ge=0.01, le=1.0)

    @model_validator(mode="after")
    def _ranges(self) -> Self:
        if self.radius_min > self.radius_max:
            raise ValueError(f"radius_min ({self.radius_min}) must not exceed radius_max "
                             f"({self.radius_max})")
        if self.length_min > self.length_max:
            raise ValueError(f"length_min ({self.length_min}) must not exceed length_max "
                             f"({self.length_max})")
        return self


def render_painting(strokes: StrokeSet, params: RenderParams, *, seed, source) -> np.ndarray:
    """Render a painter's strokes with its render controls; gray source -> gray picture."""
    out = render_strokes(strokes, params, seed=0 if seed is None else int(seed))
    return luma(out) if np.ndim(source) == 2 else out


def blurred_intensity(img: np.ndarray, sigma: float) -> np.ndarray:
    """Luma of a contract image, Gaussian blurred by *sigma* (none for 0)."""
    gray = luma(img)
    return gaussian_blur(gray, sigma) if sigma > 0 else gray


def seed_grid(shape: tuple[int, int], spacing: float, jitter: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """Centres of the cells of a grid of *spacing* over the canvas, moved by up to
    ``jitter * spacing / 2`` in x and y; float64 ``(n,)`` x and y."""
    h, w = shape
    nx, ny = max(1, round(w / spacing)), max(1, round(h / spacing))
    sx, sy = w / nx, h / ny  # cells tile the canvas exactly
    gx = (np.arange(nx) + 0.5) * sx - 0.5
    gy = (np.arange(ny) + 0.5) * sy - 0.5
    x, y = (a.ravel() for a in np.meshgrid(gx, gy))
    n = x.size
    x = x + rng.uniform(-0.5, 0.5, n) * (jitter * sx)
    y = y + rng.uniform(-0.5, 0.5, n) * (jitter * sy)
    return np.clip(x, -0.5, w - 0.5), np.clip(y, -0.5, h - 0.5)


def bilinear_colors(rgb: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Colours ``(n, 3)`` float32 of an ``(H, W, 3)`` float32 image at the points ``(x, y)``
    (float32 arrays), bilinear, clamped to the border pixels, exact at pixel centres."""
    from . import _sampling_kernels as K

    out = np.empty((np.size(x), 3), np.float32)
    sized(K.sample_rgb, np.size(x))(rgb, x, y, out)
    return out


def nearest_sample(field: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``field`` at the pixels nearest to the points ``(x, y)`` (clamped to the canvas)."""
    h, w = field.shape[:2]
    ix = np.clip(np.rint(x).astype(np.int64), 0, w - 1)
    iy = np.clip(np.rint(y).astype(np.int64), 0, h - 1)
    return field[iy, ix]


@register("litwinowicz", params=LitwinowiczParams, kind="strokes", references=["litwinowicz1997"],
          render=render_painting)
def litwinowicz(image: np.ndarray, params: LitwinowiczParams | None = None, /, *, seed=None,
                orientation=None, emphasis=None, **overrides) -> StrokeSet:
    """Impressionist painting of short, edge-clipped strokes along the edge tangents.

    Parameters
    ----------
    image : numpy.ndarray
        Contract image, ``(H, W)`` or ``(H, W, 3)`` float in [0, 1]; not modified.
    params : LitwinowiczParams, mapping or None
        Parameters; keyword *overrides* are applied on top.
    seed : int, numpy.random.Generator or None
        Randomness of the seeding, order and perturbations; same seed, same strokes.
    orientation : array_like, optional
        User orientation guide replacing the image's: ``(H, W)`` stroke angles in radians (from
        +x towards +y; NaN where unknown) or ``(H, W, 2)`` vectors (zero where unknown); unknown
        pixels are interpolated (:func:`~brushwork.fields.orientation.guide_field`).
    emphasis : array_like, optional
        ``(H, W)`` grey mask in [0, 1] replacing the Sobel magnitude as the measure of detail:
        strokes are clipped at edges only in proportion to it (the clipping magnitude is the
        Sobel magnitude times the mask), and their random length is drawn from
        ``[length_min, length_min + (length_max - length_min)(1 - mask)]``: full-range strokes
        where the mask is 0, the shortest where it is 1.

    Returns
    -------
    StrokeSet
        One stroke per grid cell on the image's canvas, in random painting order (keys
        ``0 .. n - 1``), on a background of the image's mean colour; then a dab (a one-point
        stroke of radius ``radius_max``) on every spot no stroke covers, painted first (negative
        order keys), so the canvas is always fully painted.

    Notes
    -----
    Deviations from the paper: the orientation of weak-gradient regions is a harmonic
    (Laplace) fill of the doubled-angle field instead of a thin-plate spline; the clipping test
    ignores magnitude crests below ``clip_threshold`` (with 0 it is exactly the paper's "the
    magnitude decreases"), so that the noise of flat regions does not chop strokes; the
    gap-filling dabs are ours (the paper's unjittered 2-pixel grid with radii of at least 1.5
    covers the frame by construction, a jittered or coarser one does not); intensity is Rec. 709
    luma; the defaults are scaled up from the paper's 640x480 frames to megapixel photos (the
    preset ``litwinowicz:paper`` restores the paper's values).

    The intermediate fields are offered as debug views: ``gradient-orientation``,
    ``strong-edges``, ``orientation`` and ``edge-magnitude``.
    """
    p = LitwinowiczParams.from_call(params, overrides)
    img = check_image(image)
    rng = as_generator(seed)
    h, w = img.shape[:2]
    rgb = to_rgb(img)
    fields = stroke_fields(img, p, orientation=orientation, emphasis=emphasis)
    emph = fields.emphasis

    cx, cy = seed_grid((h, w), p.spacing, p.jitter, rng)
    n = cx.size
    order = rng.permutation(n).astype(np.float64)
    u_len = rng.uniform(0.0, 1.0, n)
    if emph is not None:
        u_len *= 1.0 - nearest_sample(emph, cx, cy)
    half = 0.5 * (p.length_min + (p.length_max - p.length_min) * u_len)
    radius = rng.uniform(p.radius_min, p.radius_max, n)
    turn = np.radians(rng.uniform(-p.angle_jitter, p.angle_jitter, n))
    dx, dy = stroke_directions(fields, cx, cy, turn)
    points, offsets = grow_strokes(p, fields, cx, cy, dx, dy, turn, half)

    # Holes left by the jitter and by strokes clipped short get a dab each, painted first.
    dabs, dab_radius = hole_dabs(points, offsets, radius, np.full((h, w), p.radius_max, np.float32))
    m = len(dabs)
    if m:
        points = np.concatenate([points, np.repeat(dabs, 2, axis=0)])
        offsets = np.concatenate([offsets, offsets[-1] + 2 * np.arange(1, m + 1)])
        cx, cy = np.concatenate([cx, dabs[:, 0]]), np.concatenate([cy, dabs[:, 1]])
        radius = np.concatenate([radius, dab_radius])
        order = np.concatenate([order, rng.permutation(m) - float(m)])
    k = n + m
    dcol = rng.uniform(-p.color_jitter, p.color_jitter, (k, 3))
    dint = rng.uniform(1.0 - p.intensity_jitter, 1.0 + p.intensity_jitter, k)
    color = stroke_colors(fields, cx, cy, dcol, dint)
    meta = {"technique": "litwinowicz", "seed": int(seed) if isinstance(seed, (int, np.integer)) else None}
    return StrokeSet(points, offsets, radius, color, p.opacity, shape=(h, w), order=order,
                     curve=np.full(k, CURVES.index("catmull-rom" if p.curved else "polyline"), np.uint8),
                     background=tuple(float(v) for v in rgb.reshape(-1, 3).mean(axis=0)), meta=meta)


def hole_dabs(points, offsets, radius, dab_radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dabs that cover every pixel no stroke paints (all but) fully: centres ``(m, 2)`` and radii.

    *dab_radius* is the ``(H, W)`` map of the radius a dab placed on each pixel gets (at least
    1 px); the canvas has its shape.
    """
    from . import _litwinowicz_kernels as K

    reach = np.maximum(np.asarray(dab_radius, dtype=np.float32) - np.float32(_COVER_MARGIN), np.float32(0.5))
    mask = np.zeros(reach.shape, np.uint8)
    K.coverage(np.ascontiguousarray(points, dtype=np.float32), offsets, np.asarray(radius, dtype=np.float32),
               _COVER_MARGIN, mask)
    out = np.empty((int(mask.size - np.count_nonzero(mask)), 3), np.float32)
    dabs = out[:K.hole_dabs(mask, np.ascontiguousarray(reach), out)].astype(np.float64)
    return dabs[:, :2], dabs[:, 2] + _COVER_MARGIN


class StrokeFields(NamedTuple):
    """What strokes are grown and coloured from, computed once per image (or video frame)."""

    gx: np.ndarray          #: ``(H, W)`` Sobel x derivative of the blurred intensity
    gy: np.ndarray          #: ``(H, W)`` Sobel y derivative
    magnitude: np.ndarray   #: ``(H, W)`` Sobel magnitude
    tangent: np.ndarray     #: ``(H, W, 2)`` unit stroke direction (interpolated where weak)
    clip: np.ndarray        #: ``(H, W)`` magnitude the clipping test reads (times the emphasis)
    emphasis: np.ndarray | None  #: the user's emphasis mask, if any
    source: np.ndarray      #: ``(H, W, 3)`` image the colours are sampled from


def edge_gradients(image: np.ndarray, params: LitwinowiczParams):
    """``(gx, gy, magnitude)``: the Sobel gradient of the blurred intensity of *image* and
    its magnitude (float32), as :func:`stroke_fields` has them."""
    gx, gy = sobel_gradients(blurred_intensity(check_image(image), params.blur_sigma))
    return gx, gy, np.hypot(gx, gy).astype(np.float32)


def stroke_fields(image: np.ndarray, params: LitwinowiczParams, *, orientation=None,
                  emphasis=None, gradients=None) -> StrokeFields:
    """The fields of steps 3-4 for a contract *image* (see the module): gradient, orientation,
    clipping magnitude, colour source (*gradients*: :func:`edge_gradients` of the image, if
    already made).  Debug views ``edge-magnitude`` and those of
    :func:`~brushwork.fields.orientation.stroke_orientation`."""
    p = params
    img = check_image(image)
    h, w = img.shape[:2]
    rgb = to_rgb(img)
    gx, gy, mag = edge_gradients(img, p) if gradients is None else gradients
    debug.view("edge-magnitude", mag, "scalar")
    tangent, _ = stroke_orientation(gx, gy, threshold=p.orientation_threshold,
                                    interpolate=p.interpolate, orientation=orientation)
    clip_mag, emph = mag, None
    if emphasis is not None:
        emph = check_mask(emphasis, (h, w))
        clip_mag = np.ascontiguousarray(mag * emph)
    src = rgb
    if p.color_source == "blurred" and p.blur_sigma > 0:
        src = np.ascontiguousarray(np.stack([gaussian_blur(np.ascontiguousarray(rgb[..., c]), p.blur_sigma)
                                             for c in range(3)], axis=-1))
    return StrokeFields(gx, gy, mag, tangent, clip_mag, emph, src)


def stroke_directions(fields: StrokeFields, cx, cy, turn) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions ``(dx, dy)`` of strokes centred at ``(cx, cy)``: the tangent at the nearest
    pixel turned by *turn* radians (the angle perturbation)."""
    t = nearest_sample(fields.tangent, np.asarray(cx), np.asarray(cy)).astype(np.float64)
    cos_t, sin_t = np.cos(turn), np.sin(turn)
    return t[:, 0] * cos_t - t[:, 1] * sin_t, t[:, 0] * sin_t + t[:, 1] * cos_t


def stroke_colors(fields: StrokeFields, cx, cy, dcol, dint) -> np.ndarray:
    """Colours ``(n, 3)`` of strokes centred at ``(cx, cy)``: the colour source sampled
    bilinearly, plus the per-channel change *dcol* ``(n, 3)``, times the intensity factor *dint*
    ``(n,)``, clipped to [0, 1]."""
    color = bilinear_colors(fields.source, np.asarray(cx, np.float32), np.asarray(cy, np.float32))
    return np.clip((color + dcol) * np.asarray(dint)[:, None], 0.0, 1.0)


def grow_strokes(p: LitwinowiczParams, fields: StrokeFields, cx, cy, dx, dy, turn, half):
    """Grow strokes from given centres (step 4; kernels in :mod:`._litwinowicz_kernels`).

    Parameters
    ----------
    p : LitwinowiczParams
        ``clip``, ``clip_threshold`` and ``curved`` are read.
    fields : StrokeFields
        Of the image the strokes are painted on (:func:`stroke_fields`).
    cx, cy, dx, dy, turn, half : array_like ``(n,)``
        Centres, unit directions (:func:`stroke_directions`), angle perturbations (radians;
        curved strokes keep turning by it along the field) and half of the unclipped length.

    Returns
    -------
    points : numpy.ndarray
        ``(P, 2)`` float32 control points of all strokes.
    offsets : numpy.ndarray
        ``(n + 1,)`` int64 stroke starts (straight strokes: two points each).
    """
    cx, cy, dx, dy, turn, half = (np.asarray(a, dtype=np.float64) for a in (cx, cy, dx, dy, turn, half))
    mag, tangent = fields.clip, fields.tangent
    from . import _litwinowicz_kernels as K

    n = cx.size
    f32 = np.float32
    args = (cx.astype(f32), cy.astype(f32), dx.astype(f32), dy.astype(f32))
    if not p.curved:
        t_neg, t_pos = grow_lengths(p, fields, *args, half)
        pts = np.empty((n, 2, 2), f32)
        pts[:, 0, 0] = cx - t_neg * dx
        pts[:, 0, 1] = cy - t_neg * dy
        pts[:, 1, 0] = cx + t_pos * dx
        pts[:, 1, 1] = cy + t_pos * dy
        return pts.reshape(-1, 2), np.arange(0, 2 * n + 1, 2, dtype=np.int64)
    k = int(math.ceil(float(half.max(initial=0.0)) / _STEP / _EVERY)) + 2
    fwd, bwd = np.empty((n, k, 2), f32), np.empty((n, k, 2), f32)
    n_fwd, n_bwd = np.empty(n, np.int64), np.empty(n, np.int64)
    K.trace_curved(*args, turn.astype(f32), half.astype(f32), mag, tangent, p.clip, f32(p.clip_threshold),
                   _STEP, _EVERY, fwd, n_fwd, bwd, n_bwd)
    counts = np.maximum(n_fwd + n_bwd + 1, 2)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    points = np.empty((int(offsets[-1]), 2), f32)
    K.assemble_curved(args[0], args[1], fwd, n_fwd, bwd, n_bwd, offsets, points)
    return points, offsets


def grow_lengths(p: LitwinowiczParams, fields: StrokeFields, cx, cy, dx, dy, half) -> tuple[np.ndarray, np.ndarray]:
    """How far straight strokes grow from their centres backwards and forwards along
    ``(dx, dy)``: float32 ``(n,)`` each, at most *half*, clipped at edges as ``p.clip`` says."""
    from . import _litwinowicz_kernels as K

    f32 = np.float32
    cx, cy, dx, dy, half = (np.ascontiguousarray(a, dtype=f32) for a in (cx, cy, dx, dy, half))
    t_neg, t_pos = np.empty(cx.size, f32), np.empty(cx.size, f32)
    K.grow_straight(cx, cy, dx, dy, half, fields.clip, p.clip, f32(p.clip_threshold), _STEP, t_neg, t_pos)
    return t_neg, t_pos
