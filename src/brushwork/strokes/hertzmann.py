"""Painterly rendering with curved brush strokes of multiple sizes (Hertzmann 1998): ``hertzmann``.

The painting is built in layers, coarse to fine, as in the paper:

1. the canvas starts as a constant colour (``canvas``); where nothing is painted yet the error is
   "infinite", so the first layer covers everything;
2. for each brush radius ``R_1 > ... > R_n``, a reference image: the photo blurred by a Gaussian
   of ``sigma = f_sigma R_i`` (or, the tutorial's tip, Perona-Malik diffusion of the same scale);
3. a grid of spacing ``f_g R_i``; in every cell whose area error (mean 8-bit RGB distance between
   canvas and reference) exceeds ``T``, a stroke starts at the cell's worst pixel;
4. each stroke, coloured by the reference at its start, hops ``R_i`` at a time along the normal
   of the reference's luminance gradient (Sobel), taking the sign that turns least, low-passed
   by the curvature filter ``f_c``; it stops after ``minLength`` hops where the reference is
   nearer the canvas than the stroke's colour, and always after ``maxLength`` hops;
5. the layer's strokes (cubic B-splines through the control points, opacity ``alpha``, colour
   jittered in HSV and RGB) are painted in random order; the next layer sees that canvas.

The paper's four styles are the presets ``impressionist``, ``expressionist``, ``colorist-wash``
and ``pointillist``.  User guidance (issue 4, item 6): ``orientation=`` (an angle image or a
vector field) replaces the gradient normals; ``emphasis=`` (a grey mask) scales the threshold
per cell, so bright parts get more and finer strokes and dark parts keep the coarse ones.

The layer loop itself is :func:`paint_layers`: it paints over any canvas and can gate the cells
by a change map, which paint-over video (Hertzmann & Perlin 2000, ``brushwork.video.paint_over``)
uses to repaint only where the footage changed.

Debug views per layer: ``reference-r<R>``, ``error-r<R>`` (the difference map ``D``),
``starts-r<R>`` (where strokes start: the stroke count), ``direction-r<R>`` and ``canvas-r<R>``.
``StrokeSet.meta["layers"]`` lists, per layer, the radius, the number of strokes and the mean
error of the canvas to the source.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple, Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..fields.blur import gaussian_blur
from ..fields.orientation import guide_tangent
from ..filters.diffusion import DiffusionContrast, perona_malik
from ..guides import check_mask
from ..jit import for_thread
from ..image import check_image, luma, to_rgb
from ..params import param
from ..progress import report
from ..registry import register
from ..rng import as_generator
from .model import StrokeSet
from .render import RenderParams, rasterize, render_strokes

__all__ = ["HertzmannParams", "hertzmann", "paint_hertzmann", "Painting", "render_painting",
           "layer_radii", "paint_layers", "Layers", "cell_means", "reference", "gradient_normals",
           "orientation_field", "render_seed", "VANISH", "CANVAS_COLOURS"]

CANVAS_COLOURS = {"white": (1.0, 1.0, 1.0), "gray": (0.5, 0.5, 0.5), "black": (0.0, 0.0, 0.0)}
"""The bare canvas of each ``canvas`` choice but ``mean`` (paint-over video starts from it too)."""
_MAX_DIFFUSION_STEPS = 200  # the Perona-Malik prefilter's scale stops growing at sigma = 10 px
VANISH = np.float32(1e-6)  # gradient magnitude (intensity per pixel) below which it "vanishes"


class HertzmannParams(RenderParams):
    """Parameters of Hertzmann's painter (defaults: the paper's impressionist style)."""

    threshold: float = param(100.0, "Approximation threshold: area error (8-bit RGB distance) that a cell "
                             "must exceed to get a stroke.", symbol="T", ge=0.0, le=450.0)
    max_radius: float = param(8.0, "Largest brush radius, painted first.", symbol="R_1", ge=0.5, le=64.0,
                              unit="px")
    min_radius: float = param(2.0, "Smallest brush radius, painted last.", symbol="R_n", ge=0.5, le=64.0,
                              unit="px")
    layers: int = param(0, "Number of brush sizes, spaced evenly in log scale from the largest to the "
                        "smallest; 0 spaces them an octave apart (R_1, R_1 / 2, ...).", ge=0, le=8)
    blur_factor: float = param(0.5, "Blur of each layer's reference image, in brush radii (sigma = f_sigma R).",
                               symbol="f_sigma", ge=0.0, le=4.0)
    grid_factor: float = param(1.0, "Spacing of the grid of stroke starts, in brush radii.", symbol="f_g",
                               ge=0.25, le=4.0)
    curvature_filter: float = param(1.0, "Curvature filter: weight of the new direction at each hop "
                                    "(1 follows the image, lower values keep strokes straighter).",
                                    symbol="f_c", ge=0.0, le=1.0)
    opacity: float = param(1.0, "Paint opacity of every stroke.", symbol="alpha", ge=0.01, le=1.0)
    min_length: int = param(4, "Hops before a stroke may stop where its colour no longer fits.",
                            symbol="minLength", ge=0, le=64)
    max_length: int = param(16, "Largest number of hops (control points after the first) of a stroke.",
                            symbol="maxLength", ge=0, le=64)
    hue_jitter: float = param(0.0, "Random hue change of stroke colours (full range, in turns).",
                              symbol="j_h", ge=0.0, le=1.0)
    saturation_jitter: float = param(0.0, "Random saturation change of stroke colours (full range).",
                                     symbol="j_s", ge=0.0, le=1.0)
    value_jitter: float = param(0.0, "Random value (brightness) change of stroke colours (full range).",
                                symbol="j_v", ge=0.0, le=1.0)
    red_jitter: float = param(0.0, "Random change of the red component of stroke colours (full range).",
                              symbol="j_r", ge=0.0, le=1.0)
    green_jitter: float = param(0.0, "Random change of the green component of stroke colours (full range).",
                                symbol="j_g", ge=0.0, le=1.0)
    blue_jitter: float = param(0.0, "Random change of the blue component of stroke colours (full range).",
                               symbol="j_b", ge=0.0, le=1.0)
    canvas: Literal["white", "gray", "black", "mean"] = param(
        "white", "Colour of the bare canvas (mean: the photo's mean colour).")
    prefilter: Literal["gaussian", "perona-malik"] = param(
        "gaussian", "Filter making the reference images: Gaussian blur, or edge-preserving Perona-Malik "
        "diffusion of the same scale.")
    diffusion_contrast: DiffusionContrast  # the Perona-Malik prefilter
    direction_smoothing: float = param(0.0, "Low-pass filter of the hop direction: smoothing of the gradient's "
                                       "structure tensor, in brush radii (0: raw Sobel gradient).",
                                       ge=0.0, le=4.0)
    emphasis_strength: float = param(1.0, "Effect of an emphasis mask: the threshold is divided by "
                                     "2^(s (2 e - 1)) for mask value e.", symbol="s", ge=0.0, le=4.0)

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        if self.min_radius > self.max_radius:
            raise ValueError(f"min_radius ({self.min_radius:g}) must not exceed max_radius "
                             f"({self.max_radius:g})")
        if self.min_length > self.max_length:
            raise ValueError(f"min_length ({self.min_length}) must not exceed max_length ({self.max_length})")
        return self


def layer_radii(p: HertzmannParams) -> list[float]:
    """The brush radii ``R_1 > ... > R_n`` of parameters *p*."""
    r1, rn = p.max_radius, p.min_radius
    if p.layers == 0:
        radii = [r1]
        while radii[-1] / 2.0 >= rn * (1.0 - 1e-6):
            radii.append(radii[-1] / 2.0)
        return radii
    if p.layers == 1 or r1 == rn:
        return [r1]
    return [float(r1 * (rn / r1) ** (i / (p.layers - 1))) for i in range(p.layers)]


def reference(rgb: np.ndarray, sigma: float, p: HertzmannParams) -> np.ndarray:
    """A layer's reference image: *rgb* blurred by ``sigma`` (Gaussian or Perona-Malik, ``p.prefilter``)."""
    if sigma < 0.3:
        return rgb
    if p.prefilter == "perona-malik":
        # linear diffusion for time t blurs by sigma = sqrt(2 t): 2 sigma^2 steps of 0.25
        steps = min(max(1, round(2.0 * sigma * sigma)), _MAX_DIFFUSION_STEPS)
        return perona_malik(rgb, iterations=steps, time_step=0.25, contrast=p.diffusion_contrast)
    return np.ascontiguousarray(gaussian_blur(rgb, sigma))


def gradient_normals(ref: np.ndarray, smooth: float) -> tuple[np.ndarray, np.ndarray]:
    """Stroke directions: the normals ``(-g_y, g_x)`` of the luminance gradient (or the smoothed
    structure tensor's minor eigenvector, scaled by ``sqrt(lambda_1)``)."""
    from ..fields import sobel_gradients, structure_tensor, tensor_eigen

    y = luma(ref)
    if smooth > 0:
        eig = tensor_eigen(structure_tensor(y, sigma_smooth=smooth))
        m = np.sqrt(eig.lambda1)
        return (np.ascontiguousarray(eig.tangent[..., 0] * m, dtype=np.float32),
                np.ascontiguousarray(eig.tangent[..., 1] * m, dtype=np.float32))
    gx, gy = sobel_gradients(y)
    return np.ascontiguousarray(-gy), gx


def orientation_field(orientation, shape) -> tuple[np.ndarray, np.ndarray]:
    """The user's guide (:func:`brushwork.fields.orientation.guide_tangent`, unknown pixels interpolated) as
    the ``(x, y)`` component planes the stroke kernel reads."""
    t, _ = guide_tangent(orientation, shape)
    return np.ascontiguousarray(t[..., 0]), np.ascontiguousarray(t[..., 1])


def _emphasis_map(emphasis, shape) -> np.ndarray:
    return np.full(shape, 0.5, np.float32) if emphasis is None else check_mask(emphasis, shape)


def _jitter(colors: np.ndarray, p: HertzmannParams, rng) -> np.ndarray:
    from . import _hertzmann_kernels as K

    amount = np.array([p.hue_jitter, p.saturation_jitter, p.value_jitter, p.red_jitter, p.green_jitter,
                       p.blue_jitter], np.float32)
    if not amount.any():
        return colors
    noise = (rng.random((len(colors), 6)) - 0.5).astype(np.float32)
    out = np.empty_like(colors)
    K.jitter_colors(np.ascontiguousarray(colors), noise, amount, out)
    return out


def _join(pieces: list[StrokeSet], shape, bg, meta) -> StrokeSet:
    """The layers as one StrokeSet, built once (``concatenate`` + ``replace`` validate twice)."""
    if not pieces:
        return StrokeSet.empty(shape, background=bg, meta=meta)
    cat = {k: np.concatenate([getattr(q, k) for q in pieces])
           for k in ("points", "radius", "color", "opacity", "order", "id")}
    counts = np.concatenate([np.diff(q.offsets) for q in pieces])
    return StrokeSet(cat["points"], np.concatenate([[0], np.cumsum(counts)]), cat["radius"], cat["color"],
                     cat["opacity"], shape=shape, order=cat["order"], id=cat["id"], curve="bspline",
                     background=bg, meta=meta)


def _bounds(n: int, step: float) -> np.ndarray:
    cells = max(1, math.ceil(n / step - 1e-9))
    b = np.unique(np.minimum(np.floor(np.arange(cells + 1) * step), n).astype(np.int64))
    b[-1] = n
    return b


def render_seed(seed) -> int:
    """The brush-texture seed recorded for a painting: an integer *seed* itself, anything else 0."""
    return int(seed) if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) else 0


def render_painting(strokes: StrokeSet, params: HertzmannParams, *, seed=None, source=None,
                    canvas=None) -> np.ndarray:
    """Render a Hertzmann painting (the registry's renderer); gray *source* gives a gray image.

    *canvas* is the picture :func:`paint_hertzmann` composited while painting these very
    strokes with this *seed* (the painter renders every layer to place the next one, so its
    last canvas already is the picture: painting A then B onto A's image equals painting
    A + B, see :mod:`.render`).  Given, and with ``paint_texture`` off, it is returned instead
    of painting everything a second time; :meth:`brushwork.registry.Technique.run` passes it.
    """
    if canvas is not None and not params.paint_texture:
        out = canvas
    else:
        out = render_strokes(strokes, params, seed=render_seed(seed))
    if source is not None and np.ndim(source) == 2:
        return luma(out)
    return out


class Painting(NamedTuple):
    """What :func:`paint_hertzmann` returns: the strokes and the picture painted with them."""

    strokes: StrokeSet    #: the painting's strokes (what :func:`hertzmann` returns)
    canvas: np.ndarray    #: ``(H, W, 3)`` float32: the strokes composited, without paint texture


def paint_hertzmann(image: np.ndarray, params: HertzmannParams | None = None, /, *, seed=None,
                    orientation=None, emphasis=None, **overrides) -> Painting:
    """:func:`hertzmann`'s painting together with its picture (the last layer's canvas).

    Takes the arguments of :func:`hertzmann`; the registry paints through it so that
    :func:`render_painting` need not composite the strokes a second time.
    """
    p = HertzmannParams.from_call(params, overrides)
    img = check_image(image)
    rgb = to_rgb(img)
    h, w = rgb.shape[:2]
    rng = as_generator(seed)
    tex_seed = render_seed(seed)
    bg = tuple(float(v) for v in rgb.reshape(-1, 3).mean(axis=0)) if p.canvas == "mean" else CANVAS_COLOURS[p.canvas]
    canvas = np.empty_like(rgb)
    canvas[:] = np.asarray(bg, np.float32)
    meta = {"technique": "hertzmann", "seed": tex_seed if isinstance(seed, (int, np.integer)) else None}
    layers = paint_layers(rgb, p, canvas, np.zeros((h, w), np.float32), rng=rng, texture_seed=tex_seed,
                          background=bg, orientation=orientation, emphasis=emphasis, meta=meta)
    return Painting(layers.strokes, layers.canvas)


@register("hertzmann", params=HertzmannParams, kind="strokes", references=["hertzmann1998", "perona1990"],
          render=render_painting, painting=paint_hertzmann, paints_beside=True)
def hertzmann(image: np.ndarray, params: HertzmannParams | None = None, /, *, seed=None, orientation=None,
              emphasis=None, **overrides) -> StrokeSet:
    """Layered painting with curved spline strokes of several sizes (Hertzmann 1998).

    Parameters
    ----------
    image : numpy.ndarray
        Contract image, ``(H, W)`` or ``(H, W, 3)`` float in [0, 1]; not modified.
    params : HertzmannParams, mapping or None
        Parameters; keyword *overrides* are applied on top.
    seed : int, numpy.random.Generator or None
        Randomness of first-hop signs, stroke order and colour jitter (and the bristle texture
        of the layer renders); same seed, same painting.
    orientation : numpy.ndarray, optional
        Stroke directions replacing the gradient normals: an angle image ``(H, W)`` in radians
        (from +x towards +y, i.e. clockwise on screen) or a vector field ``(H, W, 2)`` (x, y);
        strokes stop where a vector field vanishes.
    emphasis : numpy.ndarray, optional
        Grey mask ``(H, W)`` (or RGB, averaged) in [0, 1]: a cell's threshold is
        ``T / 2^(s (2 e - 1))`` with ``e`` its mean mask value (``s``: ``emphasis_strength``),
        so bright parts get more and smaller strokes, dark parts keep the coarse layers.

    Returns
    -------
    StrokeSet
        B-spline strokes in painting order (layer by layer, random within a layer), on a
        canvas of the image's size; ``meta["layers"]`` holds each layer's radius, stroke count
        and mean error to the source (8-bit RGB distance).

    Notes
    -----
    Deviations from the paper: the grid cells tile the image from its corner (the paper centres
    them on multiples of the spacing); the direction is interpolated bilinearly at the hop's
    sub-pixel position and each stroke's first hop takes a random sign (the paper: arbitrary);
    colour jitter is uniform, ``+- j / 2`` on each component (the paper gives no distribution);
    a pixel counts as painted once its accumulated coverage reaches half the opacity.  The
    Perona-Malik prefilter runs ``2 sigma^2`` steps of 0.25 (the time of a Gaussian of the same
    sigma), at most 200.
    """
    return paint_hertzmann(image, params, seed=seed, orientation=orientation, emphasis=emphasis,
                           **overrides).strokes


class Layers(NamedTuple):
    """What :func:`paint_layers` painted."""

    strokes: StrokeSet    #: the new strokes, in painting order after *first_order*
    canvas: np.ndarray    #: ``(H, W, 3)`` float32: the given canvas with the new strokes painted
    alpha: np.ndarray     #: ``(H, W)`` float32 accumulated coverage, the given one included
    info: list            #: per layer: radius, stroke count, mean error to the source
    checked: np.ndarray | None  #: ``(H, W)`` bool: in a cell that passed the *change* gate


def paint_layers(rgb: np.ndarray, p: HertzmannParams, canvas: np.ndarray, alpha: np.ndarray, *, rng,
                 texture_seed: int = 0, background=(1.0, 1.0, 1.0), orientation=None, emphasis=None,
                 change=None, change_threshold: float = 0.0, first_id: int = 0,
                 first_order: float = 0.0, meta=None) -> Layers:
    """Hertzmann's layer loop over an existing *canvas*: the strokes of every brush size.

    :func:`hertzmann` calls it on a bare canvas; paint-over video (Hertzmann & Perlin 2000,
    :mod:`brushwork.video.paint_over`) calls it on the previous frame's painting with a
    per-cell gate.

    Parameters
    ----------
    rgb : numpy.ndarray
        ``(H, W, 3)`` float32 contract image: the source.
    p : HertzmannParams
    canvas : numpy.ndarray
        ``(H, W, 3)`` float32, what is painted so far (not modified).
    alpha : numpy.ndarray
        ``(H, W)`` float32 coverage of *canvas*; a pixel below half the opacity is unpainted
        (infinite error, so the next layer covers it).
    rng : numpy.random.Generator
        First-hop signs, painting order within a layer, colour jitter.
    texture_seed : int
        Seed of the bristle texture of the layer renders.
    background : RGB triple
        The StrokeSet's canvas colour.
    orientation, emphasis : numpy.ndarray, optional
        As :func:`hertzmann`'s.
    change : numpy.ndarray, optional
        ``(H, W)`` float32 per-pixel change (8-bit units); a cell gets a stroke only where its
        mean change also exceeds *change_threshold* (T_V of paint-over).
    first_id, first_order : int, float
        Ids and order keys of the new strokes count up from these.
    meta : dict, optional
        The new StrokeSet's ``meta``; given, ``meta["layers"]`` is added (each layer's radius,
        stroke count and mean error), else the set's meta is empty.

    Returns
    -------
    Layers
        ``checked`` (with *change* only) marks the pixels of the cells, of any layer, whose
        mean change exceeded the threshold: where the canvas was compared with this source.
    """
    from . import _hertzmann_kernels as K

    h, w = rgb.shape[:2]
    user_field = None if orientation is None else orientation_field(orientation, (h, w))
    emph = np.ascontiguousarray(_emphasis_map(emphasis, (h, w)), dtype=np.float32)
    alpha = np.ascontiguousarray(alpha, dtype=np.float32)
    diff = np.empty((h, w), np.float32)
    radii = layer_radii(p)
    pieces, info, n_done = [], [], 0
    checked = None if change is None else np.zeros((h, w), bool)
    for li, radius in enumerate(radii):
        tag = f"r{radius:g}"
        ref = reference(rgb, p.blur_factor * radius, p)
        tx, ty = user_field or gradient_normals(ref, p.direction_smoothing * radius)
        for_thread(K.difference)(canvas, ref, alpha, np.float32(0.5 * p.opacity), diff)
        yb, xb = _bounds(h, p.grid_factor * radius), _bounds(w, p.grid_factor * radius)
        shape = (yb.size - 1, xb.size - 1)
        flag, sx, sy = np.zeros(shape, np.uint8), np.zeros(shape, np.int64), np.zeros(shape, np.int64)
        for_thread(K.cell_starts)(diff, emph, yb, xb, np.float32(p.threshold), np.float32(p.emphasis_strength),
                                  flag, sx, sy)
        if change is not None:
            gate = cell_means(change, yb, xb) > change_threshold
            flag &= gate.astype(np.uint8)
            checked |= np.repeat(np.repeat(gate, np.diff(yb), axis=0), np.diff(xb), axis=1)
        pick = np.flatnonzero(flag.ravel())
        pick = pick[rng.permutation(pick.size)]  # painting order: random within the layer
        n = pick.size
        debug.view(f"reference-{tag}", ref, "image")
        debug.view(f"error-{tag}", np.minimum(diff, np.float32(255 * math.sqrt(3))), "scalar")
        if debug.enabled():
            starts = np.zeros((h, w), np.float32)
            starts[sy.ravel()[pick], sx.ravel()[pick]] = 1.0
            debug.view(f"starts-{tag}", starts, "unit")
            m = np.maximum(np.hypot(tx, ty), 1e-12)
            debug.view(f"direction-{tag}", np.stack([tx / m, ty / m], axis=-1), "orientation")
        if n:
            x0, y0 = sx.ravel()[pick], sy.ravel()[pick]
            sign = np.where(rng.random(n) < 0.5, -1.0, 1.0).astype(np.float32)
            pts = np.empty((n, p.max_length + 1, 2), np.float32)
            count = np.empty(n, np.int64)
            for_thread(K.grow_strokes)(x0, y0, sign, ref, canvas, tx, ty, np.float32(radius),
                                       np.float32(p.curvature_filter), p.min_length, p.max_length, VANISH,
                                       pts, count)
            keep = np.arange(p.max_length + 1)[None, :] < count[:, None]
            colors = _jitter(ref[y0, x0], p, rng)
            seq = n_done + np.arange(n, dtype=np.int64)
            layer = StrokeSet(pts[keep], np.concatenate([[0], np.cumsum(count)]), np.float32(radius), colors,
                              p.opacity, shape=(h, w), order=first_order + seq.astype(np.float64),
                              id=first_id + seq, curve="bspline", background=background)
            raster = rasterize(layer, p, canvas=canvas, seed=texture_seed, alpha=True)
            canvas = raster.image
            alpha = 1.0 - (1.0 - alpha) * (1.0 - raster.alpha)
            pieces.append(layer)
            n_done += n
        debug.view(f"canvas-{tag}", canvas, "image")
        error = float(for_thread(K.mean_distance)(canvas, rgb))
        info.append({"radius": float(radius), "strokes": int(n), "error": round(error, 4)})
        report(li + 1, len(radii), "hertzmann")
    meta = {} if meta is None else {**meta, "layers": info}
    return Layers(_join(pieces, (h, w), background, meta), canvas, alpha, info, checked)


def cell_means(values: np.ndarray, ybounds: np.ndarray, xbounds: np.ndarray) -> np.ndarray:
    """Mean of *values* ``(H, W)`` over every grid cell of :func:`paint_layers` (float64)."""
    sums = np.add.reduceat(np.add.reduceat(values.astype(np.float64), ybounds[:-1], axis=0),
                           xbounds[:-1], axis=1)
    return sums / (np.diff(ybounds)[:, None] * np.diff(xbounds)[None, :])
