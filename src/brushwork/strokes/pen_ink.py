"""Pen-and-ink hatching after Salisbury, Wong, Hughes & Salesin (1997), "Orientable textures".

Technique ``pen-and-ink`` (kind ``strokes``): black ink lines on white paper whose density
reproduces the photo's tone, laid along an orientation field.  The paper's ingredients and how
they are made here:

1. **Target tone.**  The image's Rec. 709 luma, Gaussian blurred (``tone_sigma``); the ink
   must cover ``D = 1 - tone`` of the paper (optionally remapped by ``white_level`` and
   ``tone_gamma``).
2. **Direction field.**  The tangent of the smoothed structure tensor (strokes run along the
   isophotes, wrapping around forms), kept where the tensor is strong and interpolated into
   flat regions from there (:func:`~brushwork.fields.orientation.fill_orientation`); or a
   fixed hatching angle; or the user's ``orientation=`` guide, which replaces it (the paper's
   interactively edited direction field).
3. **Stroke textures of known darkness.**  A family of parallel lines of width ``w`` at
   spacing ``d`` covers ``w / d`` of the paper, so the local spacing is set to ``d = w / c``
   for the coverage ``c`` a layer must give.  Dark tones add a second and a third direction
   (cross-hatching, Winkenbach & Salesin's prioritized textures): lines of independent
   directions overlap in proportion to their coverages, so the darkness multiplies,
   ``1 - D = prod_k (1 - c_k)``; the optical density ``-log(1 - D)`` is shared between the
   directions that are active at that tone (``cross_start``, ``third_start``).
4. **Placing strokes until the tone is met.**  Each direction is filled with evenly spaced
   streamlines (Jobard & Lefer 1997) at the separation map of step 3: a line starts only where
   no line of its direction is nearer than ``0.75 d``, grows both ways from its seed along the
   field and stops near another line (``0.6 d`` across it, a pixel end to end), at the crest of
   a strong edge (clipping, as the paper's strokes are clipped to the edges of its regions), at
   paper-white tone or after its random length (lines clipped below 0.6 ``length_min`` are
   dropped); new seeds are tried at the separation on either side of every line, and on a
   jittered grid in random order for regions not reached.  Lines of one direction stay at least
   1.35 px apart: a pen finer than that thickens in the darkest tones.
5. **Hand-drawn lines.**  Every line wobbles along its normal (a sine of random phase and
   wavelength, ``waviness``), is turned a little (``angle_jitter``), gets a random length and
   a pressure (width) jitter; the renderer draws it anti-aliased with round ends.
6. **Outlines** (optional): non-maximum-suppressed edge pixels of the blurred luma above
   ``outline_threshold``, linked into chains, drawn as Catmull-Rom strokes over the hatching.

Rendering goes through the shared renderer (no bristle texture by default); the StrokeSet
exports to SVG (:func:`~brushwork.strokes.svg.to_svg`) with a single pen colour.
"""

from __future__ import annotations

import math
from typing import Literal, Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..fields import gaussian_gradients, structure_tensor, tensor_eigen
from ..fields.blur import gaussian_blur
from ..fields.orientation import fill_orientation, guide_field
from ..fields.structure_tensor import TensorSigma
from ..guides import check_mask
from ..image import check_image, luma
from ..jit import for_thread
from ..params import param
from ..registry import register
from ..rng import as_generator
from .curves import CURVES
from .model import StrokeSet
from .render import RenderParams, render_strokes

__all__ = ["PenInkParams", "pen_and_ink", "render_ink", "layer_coverage", "INKS"]

INKS = {"black": (0.0, 0.0, 0.0), "sepia": (0.27, 0.16, 0.08), "indigo": (0.09, 0.11, 0.27)}
_MAX_COVER = 0.85   # one direction never covers more than this (line spacing >= 1.18 widths)
_MAX_SEP = 64.0     # px: lighter tones than width / 64 stay paper white
_TRAIL = 0.1       # px taken off the spacing for the width of a line's trail in the occupancy grid
                    # (calibrated on flat tones, widths 0.5-2 px: coverage within 5% of w / d)
_MIN_SEP = 1.35     # px: lines of one direction are at least this far apart (finer pens thicken)
_KAPPA = 0.6        # a line stops when another one is nearer than 0.6 d across it
_SEED_RATIO = 0.75  # a seed needs 0.75 d of free paper across its direction
_EVERY = 3          # px between control points of a hatching line
_CAND = 4.0         # px: spacing of the fallback seed grid
_MIN_SHARE = 0.6    # lines clipped shorter than 0.6 length_min are dropped


class PenInkParams(RenderParams):
    """Parameters of pen-and-ink hatching (lengths in pixels of the input image)."""

    brush_texture: bool = param(False, "Paint bristle streaks along every stroke (off: clean ink lines).")
    line_width: float = param(1.0, "Width of the pen's hatching lines, in pixels.", symbol="w",
                              ge=0.3, le=8.0, unit="px")
    width_jitter: float = param(0.15, "Random change of each line's width (pen pressure), as a fraction.",
                                ge=0.0, le=0.5)
    ink: Literal["black", "sepia", "indigo"] = param("black", "Colour of the ink (the paper is white).")
    tone_sigma: float = param(1.0, "Standard deviation of the Gaussian blur of the target tone image "
                                   "(0: none).", ge=0.0, le=16.0, unit="px")
    tone_gamma: float = param(1.0, "Exponent applied to the darkness 1 - tone (below 1: darker "
                                   "drawing, 1: faithful).", ge=0.2, le=5.0)
    white_level: float = param(0.0, "Darkness below which the paper stays white; darker tones are "
                                    "stretched to fill the range.", ge=0.0, le=0.9)
    directions: int = param(3, "Number of hatching directions: 1 hatching only, 2 cross-hatching, 3 with "
                               "a diagonal third.", ge=1, le=3)
    cross_start: float = param(0.35, "Darkness from which the second direction is added.", ge=0.02, le=0.98)
    third_start: float = param(0.65, "Darkness from which the third direction is added.", ge=0.02, le=0.99)
    cross_angle: float = param(80.0, "Angle between the first and the second hatching direction "
                                     "(the third bisects the other angle).", ge=10.0, le=90.0, unit="deg")
    field: Literal["tensor", "fixed"] = param("tensor", "Direction of the first hatching: along the "
                                              "structure tensor's tangent, or a fixed angle.")
    tensor_sigma: TensorSigma = 5.0  # field = tensor
    orientation_threshold: float = param(0.03, "Gradient strength (square root of the tensor's major "
                                               "eigenvalue) from which the tensor keeps its own "
                                               "direction; weaker pixels are interpolated.",
                                         ge=0.0, le=1.0)
    hatch_angle: float = param(45.0, "Hatching angle with field = fixed, counter-clockwise from the right.",
                               ge=-180.0, le=180.0, unit="deg")
    length_min: float = param(8.0, "Shortest hatching line (before clipping), in pixels.", ge=0.0,
                              le=256.0, unit="px")
    length_max: float = param(40.0, "Longest hatching line (before clipping), in pixels.", ge=0.0,
                              le=512.0, unit="px")
    spacing_jitter: float = param(0.2, "Random change of the spacing between neighbouring lines, as a "
                                       "fraction.", ge=0.0, le=0.25)
    angle_jitter: float = param(4.0, "Random turn of each line against the field, uniform in +- this.",
                                symbol="Delta theta", ge=0.0, le=90.0, unit="deg")
    waviness: float = param(0.35, "Amplitude of the hand-drawn wobble of each line, in pixels.",
                            ge=0.0, le=4.0, unit="px")
    wave_length: float = param(24.0, "Mean wavelength of the wobble, in pixels.", ge=4.0, le=256.0, unit="px")
    clip: bool = param(True, "Stop lines at strong edges (the crest of the blurred luma's gradient "
                             "magnitude).")
    clip_threshold: float = param(0.04, "Gradient magnitude of an edge that stops lines (intensity per "
                                        "pixel).", ge=0.0, le=1.0)
    derivative_sigma: float = param(1.5, "Scale of the Gaussian derivative for clipping and outlines, in "
                                         "pixels.", ge=0.5, le=8.0, unit="px")
    outline: bool = param(True, "Draw outline strokes along strong edges.")
    outline_threshold: float = param(0.08, "Gradient magnitude of an edge that gets an outline (intensity "
                                           "per pixel).", ge=0.0, le=1.0)
    outline_width: float = param(1.2, "Width of the outline strokes, in pixels.", ge=0.3, le=8.0, unit="px")
    outline_min_length: float = param(12.0, "Shortest outline kept, in pixels.", ge=2.0, le=512.0, unit="px")

    @model_validator(mode="after")
    def _ranges(self) -> Self:
        if self.length_min > self.length_max:
            raise ValueError(f"length_min ({self.length_min}) must not exceed length_max ({self.length_max})")
        if self.directions == 3 and self.cross_start >= self.third_start:
            raise ValueError(f"cross_start ({self.cross_start}) must be below third_start "
                             f"({self.third_start})")
        return self


def layer_coverage(darkness: np.ndarray, starts) -> list[np.ndarray]:
    """Coverage of each hatching direction so that together they give *darkness*.

    Direction ``k`` is active from darkness ``starts[k]`` (``starts[0] == 0``); over each range
    of darkness the optical density ``-log(1 - D)`` gained is shared equally by the active
    directions, so ``1 - prod_k (1 - c_k) = D`` exactly (up to :data:`_MAX_COVER` per direction).
    """
    u = -np.log1p(-np.minimum(darkness.astype(np.float64), 0.9999))
    knots = [-math.log1p(-s) for s in starts] + [math.inf]
    out = []
    for i in range(len(starts)):
        v = sum(np.clip(np.minimum(u, knots[j + 1]) - knots[j], 0.0, None) / (j + 1)
                for j in range(i, len(starts)))
        out.append(np.minimum(-np.expm1(-v), _MAX_COVER).astype(np.float32))
    return out


def render_ink(strokes: StrokeSet, params: RenderParams, *, seed, source) -> np.ndarray:
    """Render the ink lines on white paper; gray source -> gray picture."""
    out = render_strokes(strokes, params, seed=0 if seed is None else int(seed))
    return luma(out) if np.ndim(source) == 2 else out


def _base_field(p: PenInkParams, img: np.ndarray, orientation) -> np.ndarray:
    h, w = img.shape[:2]
    if orientation is not None:
        raw, known = guide_field(orientation, (h, w))
    elif p.field == "fixed":
        a = math.radians(-p.hatch_angle)  # counter-clockwise on screen, y down
        t = np.empty((h, w, 2), np.float32)
        t[..., 0], t[..., 1] = math.cos(a), math.sin(a)
        return t
    else:
        eig = tensor_eigen(structure_tensor(img, sigma_smooth=p.tensor_sigma))
        raw, known = eig.tangent, np.sqrt(eig.lambda1) >= p.orientation_threshold
        debug.view("tensor-orientation", raw, "orientation")
        debug.view("strong-tensor", known.astype(np.float32), "unit")
    tangent = fill_orientation(raw, known)
    debug.view("orientation", tangent, "orientation")
    return tangent


def _rotated(t: np.ndarray, degrees: float) -> np.ndarray:
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    out = np.empty_like(t)
    out[..., 0] = t[..., 0] * c - t[..., 1] * s
    out[..., 1] = t[..., 0] * s + t[..., 1] * c
    return out


def _grown(fn, n_strokes: int, n_points: int):
    """Call ``fn(pts, off, counts)`` with buffers doubled until they suffice."""
    while True:
        pts = np.empty((n_points, 2), np.float32)
        off = np.zeros(n_strokes + 1, np.int64)
        counts = np.zeros(3, np.int64)
        fn(pts, off, counts)
        if not counts[2]:
            s, k = int(counts[0]), int(counts[1])
            return pts[:k].copy(), off[:s + 1].copy()
        n_strokes, n_points = 2 * n_strokes, 2 * n_points


def _hatch(p, tangent, sep, length_hi, mag, rng, lengths):
    """The lines of one direction: control points, offsets and each line's seed."""
    from . import _pen_ink_kernels as K

    h, w = sep.shape
    ny, nx = max(1, round(h / _CAND)), max(1, round(w / _CAND))
    gy, gx = np.meshgrid((np.arange(ny) + 0.5) * h / ny - 0.5, (np.arange(nx) + 0.5) * w / nx - 0.5,
                         indexing="ij")
    cand = np.stack([gx.ravel(), gy.ravel()], axis=1)
    cand += rng.uniform(-0.5, 0.5, (gx.size, 2)) * (w / nx, h / ny)
    cand = np.ascontiguousarray(cand[rng.permutation(len(cand))])
    rnd = rng.uniform(0.0, 1.0, (4099, 5))
    cfg = np.array([p.length_min, _KAPPA, _SEED_RATIO, math.radians(p.angle_jitter), p.waviness,
                    p.wave_length, _EVERY, _MIN_SHARE * p.length_min, p.clip_threshold], np.float64)
    ink = np.where(sep > 0, p.line_width / np.maximum(sep, 1e-6), 0.0)
    est = float(ink.sum()) / p.line_width  # expected total length of the lines, in px
    seeds = []

    def run(pts, off, counts):
        occ = np.zeros((h * K.FINE, w * K.FINE), np.uint8)
        sd = np.empty((len(off), 2), np.float64)
        K.hatch_layer(tangent, sep, length_hi, mag, occ, cand, rnd, cfg, p.clip, p.spacing_jitter,
                      float(lengths), pts, off, sd, counts)
        seeds[:] = [sd[:int(counts[0])]]

    pts, off = _grown(run, int(est / max(p.length_min, 1.0)) + 64, int(est / _EVERY * 1.3) + 256)
    return pts, off, seeds[0]


def _outlines(p, mag, gx, gy):
    from . import _pen_ink_kernels as K

    edge = np.empty(mag.shape, np.uint8)
    for_thread(K.edge_pixels)(mag, gx, gy, np.float32(p.outline_threshold), edge)
    debug.view("outline-pixels", edge.astype(np.float32), "unit")
    n = int(np.count_nonzero(edge))
    pts, off = _grown(lambda pts, off, c: K.edge_chains(edge, int(round(p.outline_min_length)), _EVERY,
                                                          pts, off, c), n // 4 + 16, n + 16)
    return pts, off


@register("pen-and-ink", params=PenInkParams, kind="strokes", references=["salisbury1997", "jobard1997"],
          render=render_ink, paints_beside=True)
def pen_and_ink(image: np.ndarray, params: PenInkParams | None = None, /, *, seed=None,
                orientation=None, emphasis=None, **overrides) -> StrokeSet:
    """Pen-and-ink illustration: hatching along an orientation field whose density gives the tone.

    Parameters
    ----------
    image : numpy.ndarray
        Contract image, ``(H, W)`` or ``(H, W, 3)`` float in [0, 1]; not modified.
    params : PenInkParams, mapping or None
        Parameters; keyword *overrides* are applied on top.
    seed : int, numpy.random.Generator or None
        Randomness of the seeding, lengths, wobble and widths; same seed, same strokes.
    orientation : array_like, optional
        User direction field replacing the image's (the paper's edited direction field):
        ``(H, W)`` angles in radians (from +x towards +y; NaN where unknown) or ``(H, W, 2)``
        vectors (zero where unknown); unknown pixels are interpolated
        (:func:`~brushwork.fields.orientation.guide_field`).  The first direction follows it,
        the cross-hatching is turned from it.
    emphasis : array_like, optional
        ``(H, W)`` grey mask in [0, 1] that moves detail: where it is bright the lines are
        finer (width down to half) and proportionally denser, so the tone stays and its detail
        is drawn finer; they are shorter (lengths drawn from ``[length_min, length_min +
        (length_max - length_min)(1 - mask)]``); and edges clip lines and get outlines only in
        proportion to it (the edge magnitude is multiplied by the mask).

    Returns
    -------
    StrokeSet
        Ink lines (Catmull-Rom curves, one colour, opacity 1) on a white background: the first
        direction, then the second and third, then the outlines (order keys ``0 .. n - 1``).
        ``meta["layers"]`` gives the number of lines of each direction and of the outlines.

    Notes
    -----
    Deviations from the paper.  The paper's direction field and regions are edited by the user,
    and its strokes come from a user-drawn example set placed one by one where the difference
    between the target tone and an adaptively blurred rendering is largest; here the field comes
    from the image (or the ``orientation`` guide), regions are bounded by strong edges, and the
    tone is met by construction instead of by rendering feedback: a line family's coverage is a
    known function of its spacing (width / spacing, measured exact to a few percent on flat
    tones), realised by evenly spaced streamlines (Jobard & Lefer 1997).  Cross-hatching by
    prioritized directions follows Winkenbach & Salesin (1994) rather than the paper's example
    textures.  The stroke model has one width per stroke, so lines are not tapered along their
    length (the renderer's anti-aliasing and round ends soften them; width varies from stroke to
    stroke).  Very dark tones saturate at 85% coverage per direction (99.7% with three).

    The intermediate fields are offered as debug views: ``tensor-orientation``,
    ``strong-tensor``, ``orientation``, ``target-darkness``, ``edge-magnitude`` and
    ``outline-pixels``.
    """
    p = PenInkParams.from_call(params, overrides)
    img = check_image(image)
    rng = as_generator(seed)
    h, w = img.shape[:2]
    gray = luma(img)
    tone = gaussian_blur(gray, p.tone_sigma) if p.tone_sigma > 0 else gray
    dark = np.clip((1.0 - tone - p.white_level) / (1.0 - p.white_level), 0.0, 1.0) ** p.tone_gamma
    debug.view("target-darkness", dark.astype(np.float32), "scalar")
    gx, gy = gaussian_gradients(gray, p.derivative_sigma)
    mag = np.hypot(gx, gy).astype(np.float32)
    width = np.full((h, w), p.line_width, np.float32)
    length_hi = np.full((h, w), p.length_max, np.float32)
    if emphasis is not None:
        emph = check_mask(emphasis, (h, w))
        mag = np.ascontiguousarray(mag * emph)
        width *= 1.0 - 0.5 * emph
        length_hi = (p.length_min + (p.length_max - p.length_min) * (1.0 - emph)).astype(np.float32)
    debug.view("edge-magnitude", mag, "scalar")
    base = _base_field(p, img, orientation)

    starts = [0.0, p.cross_start, p.third_start][:p.directions]
    angles = [0.0, p.cross_angle, 90.0 + 0.5 * p.cross_angle]
    parts = []
    for k, cover in enumerate(layer_coverage(dark, starts)):
        wk = np.maximum(width, cover * _MIN_SEP)  # a fine pen thickens where its lines would touch
        sep = np.where(cover * _MAX_SEP >= wk, wk / np.maximum(cover, 1e-6) - _TRAIL, 0.0).astype(np.float32)
        tangent = base if k == 0 else _rotated(base, angles[k])
        pts, off, seeds = _hatch(p, np.ascontiguousarray(tangent), sep, length_hi, mag, rng, p.length_max)
        sw = wk[np.clip(np.rint(seeds[:, 1]), 0, h - 1).astype(np.int64),
                   np.clip(np.rint(seeds[:, 0]), 0, w - 1).astype(np.int64)]
        parts.append((pts, off, sw * rng.uniform(1.0 - p.width_jitter, 1.0 + p.width_jitter, len(sw))))
    if p.outline:
        pts, off = _outlines(p, mag, gx, gy)
        n = len(off) - 1
        parts.append((pts, off, p.outline_width * rng.uniform(1.0 - p.width_jitter, 1.0 + p.width_jitter, n)))

    counts = [len(o) - 1 for _, o, _ in parts]
    points = np.concatenate([pt for pt, _, _ in parts])
    sizes = np.concatenate([np.diff(o) for _, o, _ in parts])
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    radius = 0.5 * np.concatenate([wd for _, _, wd in parts]).astype(np.float64)
    names = [f"direction-{k + 1}" for k in range(len(starts))] + (["outline"] if p.outline else [])
    meta = {"technique": "pen-and-ink", "seed": int(seed) if isinstance(seed, (int, np.integer)) else None,
            "layers": dict(zip(names, counts))}
    n = int(sizes.size)
    return StrokeSet(points, offsets, radius, INKS[p.ink], 1.0, shape=(h, w),
                     curve=np.full(n, CURVES.index("catmull-rom"), np.uint8), meta=meta)
