"""Paint by relaxation (Hertzmann 2001): ``relaxation``.

A painting ``P`` of a photo ``G`` is scored by the energy

``E(P) = E_app + E_area + E_nstr + E_cov``, with

* ``E_app = sum_(x, y) w_app(x, y) |P(x, y) - G(x, y)|`` (sRGB in [0, 1], Euclidean), where
  ``w_app(x, y) = w_app (f + (1 - f) M(x, y))``: ``M`` is the Sobel magnitude of the lightly
  blurred photo's luma over ``edge_contrast`` (clipped to 1), or the user's ``emphasis`` mask;
  ``f`` (``flat_weight``) keeps some weight where the photo is flat;
* ``E_area = w_area sum_S Area(S)`` (paint used), ``E_nstr = w_nstr`` times the number of
  strokes and ``E_cov = w_cov`` times the number of pixels no stroke covers;

and relaxation searches for a painting of low energy.  It starts from a Hertzmann (1998)
painting (:func:`~brushwork.strokes.hertzmann.hertzmann` with the inherited parameters) and
repeats single steps, each accepted only if ``E`` decreases:

1. a stroke picked at random (each iteration visits every stroke once, in random order) is
   deleted if that lowers ``E``; otherwise its control points are moved as a snake, by dynamic
   programming over ``(2 k + 1)^2`` moves of each (``k = search_radius``, 5x5 by default; the
   recurrence of the tutorial, see ``_relaxation_kernels.snake_dp``), it takes the source's mean
   colour under its new shape, and the result replaces it if ``E`` falls;
2. new strokes are proposed (``add_rate`` per stroke visit): a start pixel drawn with probability
   proportional to the current per-pixel energy, a brush radius drawn from the painting's
   radii, and a stroke grown from there on the current painting by the 1998 rule; it goes on top.

Every trial is evaluated locally and exactly: the kernels keep each stroke's coverage mask, so the
window around a stroke is recomposed from masks (no distances) and ``E`` changes only there.
``StrokeSet.meta["energy"]`` lists ``E`` at the start and after every iteration (it never
increases); :func:`painting_energy` evaluates ``E`` of any stroke set from scratch.

The iteration budget (``iterations``) is the default stop; ``time_budget`` adds a wall-clock
limit, checked every few hundred steps, with which the result depends on the machine's speed
(and on its load), so seeds reproduce a picture only without it.

Debug views: ``appearance-weight`` (``w_app``), ``energy-start`` and ``energy`` (per-pixel
``E_app + E_cov``), ``model-start`` and ``model`` (the painting the energy sees).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import debug
from ..guides import check_mask
from ..image import check_image, to_rgb
from ..params import param
from ..progress import report
from ..registry import register
from ..rng import as_generator
from .curves import flattening_tolerance
from .hertzmann import (VANISH, HertzmannParams, gradient_normals, hertzmann, layer_radii,
                        orientation_field, reference, render_seed)
from .litwinowicz import blurred_intensity, render_painting
from .model import StrokeSet

__all__ = ["RelaxationParams", "relaxation", "render_painting", "appearance_weights", "painting_energy"]

_CHUNK = 256  # relaxation steps per kernel call (time budget and pool checks in between)


class RelaxationParams(HertzmannParams):
    """Parameters of paint by relaxation; the inherited ones make the Hertzmann (1998) start."""

    iterations: int = param(4, "Relaxation iterations; each visits every stroke once in random order.",
                            ge=0, le=1000)
    time_budget: float = param(0.0, "Wall-clock limit of the relaxation (0: none); with a limit the result "
                               "depends on the machine's speed.", ge=0.0, le=86400.0, unit="s")
    appearance_weight: float = param(1.0, "Weight of the colour difference to the photo at edges.",
                                     symbol="w_app", ge=0.0, le=100.0)
    flat_weight: float = param(0.1, "Share of the appearance weight kept where the photo is flat (edges "
                               "or the emphasis mask add the rest).", ge=0.0, le=1.0)
    edge_contrast: float = param(0.08, "Sobel magnitude (intensity per pixel) at which the appearance weight "
                                 "reaches its maximum.", ge=0.001, le=1.0)
    weight_blur: float = param(1.0, "Gaussian blur of the photo before its Sobel magnitude is taken.",
                               ge=0.0, le=8.0, unit="px")
    area_weight: float = param(0.002, "Cost of every painted pixel of every stroke (paint used).",
                               symbol="w_area", ge=0.0, le=10.0)
    stroke_weight: float = param(0.5, "Cost of every stroke.", symbol="w_nstr", ge=0.0, le=10000.0)
    coverage_weight: float = param(1.0, "Cost of every pixel that no stroke covers.", symbol="w_cov",
                                   ge=0.0, le=100.0)
    search_radius: int = param(2, "Moves tried per control point: a (2k + 1) x (2k + 1) grid (2: 5x5).",
                               symbol="k", ge=1, le=4)
    search_step: float = param(1.0, "Spacing of the moves tried per control point.", ge=0.25, le=8.0, unit="px")
    add_rate: float = param(0.25, "New-stroke proposals per stroke visit.", ge=0.0, le=4.0)


def _start_params(p: RelaxationParams) -> HertzmannParams:
    return HertzmannParams(**{k: getattr(p, k) for k in HertzmannParams.model_fields})


def appearance_weights(image: np.ndarray, params: RelaxationParams | None = None, /, *, emphasis=None,
                       **overrides) -> np.ndarray:
    """The appearance weight ``w_app(x, y)`` ``(H, W)`` float32 of *image* (see module doc)."""
    from ..fields import sobel_gradients

    p = RelaxationParams.from_call(params, overrides)
    img = check_image(image)
    if emphasis is not None:
        m = check_mask(emphasis, img.shape[:2])
    else:
        gx, gy = sobel_gradients(np.ascontiguousarray(blurred_intensity(img, p.weight_blur)))
        m = np.minimum(np.hypot(gx, gy) / np.float32(p.edge_contrast), 1.0)
    w = p.appearance_weight * (p.flat_weight + (1.0 - p.flat_weight) * m)
    return np.ascontiguousarray(w, dtype=np.float32)


class _State:
    """The stroke arrays the kernels edit in place (slot = painting order), with mask pool."""

    def __init__(self, strokes: StrokeSet, capacity: int, max_points: int):
        from . import _relaxation_kernels as K

        s = strokes.sorted()
        n = len(s)
        cap = max(capacity, n, 1)
        counts = np.diff(s.offsets)
        self.max_points = mp = max(max_points, int(counts.max()) if n else 1)
        self.ctrl = np.zeros((cap, mp, 2), np.float32)
        self.ctrl[np.repeat(np.arange(n), counts), np.arange(len(s.points)) - np.repeat(s.offsets[:-1], counts)] \
            = s.points
        self.npts = np.ones(cap, np.int64)
        self.npts[:n] = counts
        self.kind = np.full(cap, 2, np.uint8)
        self.kind[:n] = s.curve
        self.radius = np.ones(cap, np.float32)
        self.radius[:n] = s.radius
        self.tol = np.full(cap, 0.05)
        self.tol[:n] = flattening_tolerance(s.radius)
        self.color = np.zeros((cap, 3), np.float32)
        self.color[:n] = s.color
        self.opacity = np.ones(cap, np.float32)
        self.opacity[:n] = s.opacity
        self.alive = np.zeros(cap, np.uint8)
        self.alive[:n] = 1
        self.ids = np.full(cap, -1, np.int64)
        self.ids[:n] = s.id
        self.bbox = np.zeros((cap, 4), np.int64)
        self.moff = np.zeros(cap, np.int64)
        self.area = np.zeros(cap, np.int64)
        h, w = s.shape
        if n:
            K.stroke_boxes(self.ctrl[:n], self.npts[:n], self.kind[:n], self.radius[:n], self.tol[:n], h, w,
                           self.bbox[:n])
        sizes = (self.bbox[:n, 2] - self.bbox[:n, 0]) * (self.bbox[:n, 3] - self.bbox[:n, 1])
        self.moff[:n] = np.concatenate([[0], np.cumsum(sizes)[:-1]]) if n else []
        used = int(sizes.sum())
        self.mpool = np.zeros(2 * used + h * w + 4096, np.uint8)
        if n:
            K.stroke_masks(self.ctrl[:n], self.npts[:n], self.kind[:n], self.radius[:n], self.tol[:n],
                           self.bbox[:n], self.moff[:n], self.mpool, self.area[:n])
        self.counters = np.array([n, used], np.int64)
        self.background = s.background.astype(np.float32)
        self.shape = (h, w)

    _GROWN = ("ctrl", "npts", "kind", "radius", "tol", "color", "opacity", "alive", "ids", "bbox", "moff", "area")

    def reserve(self, extra: int) -> None:
        """Room for *extra* more strokes."""
        need = int(self.counters[0]) + extra
        if need <= len(self.npts):
            return
        cap = max(need, 2 * len(self.npts))
        for name in self._GROWN:
            old = getattr(self, name)
            new = np.full((cap,) + old.shape[1:], -1 if name == "ids" else 0, old.dtype)
            new[:len(old)] = old
            setattr(self, name, new)

    def compact(self) -> None:
        """Drop the masks of deleted and replaced strokes; leave room for as much again."""
        from . import _relaxation_kernels as K

        n = int(self.counters[0])
        live = self.alive[:n] != 0
        sizes = (self.bbox[:n, 2] - self.bbox[:n, 0]) * (self.bbox[:n, 3] - self.bbox[:n, 1])
        h, w = self.shape
        out = np.zeros(2 * int(sizes[live].sum()) + h * w + 4096, np.uint8)
        self.counters[1] = K.compact(n, self.alive, self.bbox, self.moff, self.mpool, out)
        self.mpool = out

    def kernel_args(self) -> tuple:
        return (self.ctrl, self.npts, self.kind, self.radius, self.tol, self.color, self.opacity, self.alive,
                self.bbox, self.moff, self.mpool, self.area, self.counters)

    def painting(self) -> tuple[np.ndarray, np.ndarray]:
        """The model painting ``(H, W, 3)`` and its coverage ``(H, W)`` uint8, from scratch."""
        from . import _relaxation_kernels as K

        h, w = self.shape
        maps = K.window_maps(0, 0, w, h, -1, int(self.counters[0]), self.alive, self.bbox, self.moff, self.mpool,
                             self.color, self.opacity, self.background)
        paint = np.ascontiguousarray(maps[..., K.TR, None] * self.background + maps[..., K.A0:K.A2 + 1])
        return paint, np.ascontiguousarray(maps[..., K.COV] > 0).astype(np.uint8)

    def strokes(self, meta: dict) -> StrokeSet:
        live = np.flatnonzero(self.alive[:int(self.counters[0])])
        counts = self.npts[live]
        keep = np.arange(self.max_points)[None, :] < counts[:, None]
        ids = self.ids[live].copy()
        fresh = ids < 0
        ids[fresh] = max(int(self.ids.max()), -1) + 1 + np.arange(int(fresh.sum()))
        return StrokeSet(self.ctrl[live][keep], np.concatenate([[0], np.cumsum(counts)]), self.radius[live],
                         self.color[live], self.opacity[live], shape=self.shape,
                         order=np.arange(live.size, dtype=np.float64), id=ids, curve=self.kind[live],
                         background=self.background, meta=meta)


def _energy(st: _State, paint, cov, rgb, wmap, p: RelaxationParams) -> tuple[dict, np.ndarray]:
    from . import _relaxation_kernels as K

    emap = np.empty(st.shape, np.float32)
    app, empty = K.pixel_energy(paint, cov, rgb, wmap, np.float32(p.coverage_weight), emap)
    live = st.alive[:int(st.counters[0])] != 0
    terms = {"appearance": float(app), "area": p.area_weight * float(st.area[:live.size][live].sum()),
             "strokes": p.stroke_weight * int(live.sum()), "coverage": p.coverage_weight * int(empty)}
    return terms, emap


def painting_energy(strokes: StrokeSet, image: np.ndarray, params: RelaxationParams | None = None, /, *,
                    emphasis=None, **overrides) -> dict:
    """``E(P)`` of *strokes* painting *image*, computed from scratch.

    Returns a dict with the terms ``appearance``, ``area``, ``strokes``, ``coverage`` and their
    sum ``total`` (the value :func:`relaxation` records in ``meta["energy"]``).
    """
    p = RelaxationParams.from_call(params, overrides)
    rgb = to_rgb(check_image(image))
    st = _State(strokes, len(strokes), 1)
    paint, cov = st.painting()
    terms, _ = _energy(st, paint, cov, rgb, appearance_weights(rgb, p, emphasis=emphasis), p)
    terms["total"] = sum(terms.values())
    return terms


def _proposals(st, paint, emap, rgb, hp, fields, radii, count, rng):
    """*count* new strokes grown by the 1998 rule from energy-weighted random pixels."""
    from . import _hertzmann_kernels as HK

    h, w = st.shape
    mp = st.max_points
    pts = np.zeros((count, mp, 2), np.float32)
    n = np.zeros(count, np.int64)
    rad = np.zeros(count, np.float32)
    if count == 0:
        return pts, n, rad
    prob = emap.ravel().astype(np.float64)
    prob /= prob.sum() if prob.sum() > 0 else 1.0
    where = rng.choice(h * w, size=count, p=prob) if prob.sum() > 0 else rng.integers(0, h * w, count)
    which = rng.integers(0, len(radii), count)
    signs = np.where(rng.random(count) < 0.5, -1.0, 1.0).astype(np.float32)
    for i, radius in enumerate(radii):
        sel = np.flatnonzero(which == i)
        if not sel.size:
            continue
        ref, tx, ty = fields(i)
        out = np.empty((sel.size, hp.max_length + 1, 2), np.float32)
        cnt = np.empty(sel.size, np.int64)
        HK.grow_strokes(where[sel] % w, where[sel] // w, signs[sel], ref, paint, tx, ty, np.float32(radius),
                        np.float32(hp.curvature_filter), hp.min_length, hp.max_length, VANISH, out, cnt)
        pts[sel, :out.shape[1]] = out
        n[sel] = cnt
        rad[sel] = radius
    return pts, n, rad


@register("relaxation", params=RelaxationParams, kind="strokes", references=["hertzmann2001", "hertzmann1998"],
          render=render_painting)
def relaxation(image: np.ndarray, params: RelaxationParams | None = None, /, *, seed=None, orientation=None,
               emphasis=None, **overrides) -> StrokeSet:
    """Painting by energy minimisation: a Hertzmann (1998) painting relaxed stroke by stroke (Hertzmann 2001).

    Parameters
    ----------
    image : numpy.ndarray
        Contract image, ``(H, W)`` or ``(H, W, 3)`` float in [0, 1]; not modified.
    params : RelaxationParams, mapping or None
        Parameters (the Hertzmann ones make the start); keyword *overrides* are applied on top.
    seed : int, numpy.random.Generator or None
        Randomness of the start painting, of the visiting order and of the proposals; the same
        seed gives the same painting (unless ``time_budget`` cuts the relaxation short).
    orientation : numpy.ndarray, optional
        Stroke directions for the start painting and the new strokes (as in
        :func:`~brushwork.strokes.hertzmann.hertzmann`): an angle image or a vector field.
    emphasis : numpy.ndarray, optional
        Grey mask ``(H, W)`` in [0, 1] replacing the Sobel magnitude in ``w_app``: bright parts
        are painted closely (smaller, more strokes), dark parts economically.

    Returns
    -------
    StrokeSet
        The relaxed strokes in painting order; ``meta["energy"]`` holds ``E`` at the start and
        after each iteration, ``meta["terms"]`` the final terms, ``meta["accepted"]`` the numbers
        of moved, deleted and added strokes, ``meta["start"]`` the Hertzmann layers.

    Notes
    -----
    Deviations from the paper: the energy sees each stroke as hard-edged (a pixel is covered when
    its centre lies within the radius of the curve), composited with its opacity, without brush
    texture; the renderer then anti-aliases and textures the same strokes.  The snake DP measures
    each segment as a straight capsule between the control points (the B-spline through them is
    what the exact test of the step uses), with the joints' discs counted once.  A stroke's colour
    is the source's mean under it weighted by ``w_app`` and visibility (the paper's colour rule is
    not spelled out in the tutorial).  Of the paper's proposal types this implements delete, snake
    move with recolouring and add; new strokes start at pixels drawn by their energy.  The first
    iteration begins by deleting, at once, every stroke of which no pixel shows under opaque
    strokes: each such deletion lowers only ``E_area`` and ``E_nstr`` and changes no pixel, so
    the order of these steps does not matter (the 1998 start paints each pixel about 30 times).
    """
    from . import _relaxation_kernels as K

    p = RelaxationParams.from_call(params, overrides)
    img = check_image(image)
    rgb = to_rgb(img)
    h, w = rgb.shape[:2]
    wmap = appearance_weights(rgb, p, emphasis=emphasis)
    hp = _start_params(p)
    start = hertzmann(rgb, hp, seed=seed, orientation=orientation)
    rng = as_generator(seed)
    radii = layer_radii(hp)
    user = None if orientation is None else orientation_field(orientation, (h, w))
    cache: dict[int, tuple] = {}

    def fields(i):
        if i not in cache:
            ref = reference(rgb, hp.blur_factor * radii[i], hp)
            tx, ty = user or gradient_normals(ref, hp.direction_smoothing * radii[i])
            cache[i] = (ref, tx, ty)
        return cache[i]

    st = _State(start, len(start), hp.max_length + 1)
    paint, cov = st.painting()
    terms, emap = _energy(st, paint, cov, rgb, wmap, p)
    debug.view("appearance-weight", wmap, "scalar")
    debug.view("model-start", paint, "image")
    debug.view("energy-start", emap, "scalar")
    energy = np.array([sum(terms.values())], np.float64)
    energies = [float(energy[0])]
    stats = np.zeros(4, np.int64)
    f32 = np.float32
    t0 = time.perf_counter()
    done_iterations = 0
    out_of_time = False
    for it in range(p.iterations):
        if it == 0:  # deleting a stroke nothing of which shows only lowers E_area and E_nstr
            hidden = K.hidden_strokes(int(st.counters[0]), st.alive, st.bbox, st.moff, st.mpool, st.opacity, h, w)
            gone = np.flatnonzero(hidden)
            st.alive[gone] = 0
            energy[0] -= p.area_weight * float(st.area[gone].sum()) + p.stroke_weight * gone.size
            stats[1] += gone.size
        live = np.flatnonzero(st.alive[:int(st.counters[0])])
        n_add = int(math.floor(p.add_rate * live.size + rng.random()))
        add_pts, add_n, add_r = _proposals(st, paint, emap, rgb, hp, fields, radii, n_add, rng)
        st.reserve(n_add)
        ops = np.concatenate([live, -1 - np.arange(n_add)])[rng.permutation(live.size + n_add)]
        pos = 0
        while pos < ops.size:
            chunk = ops[pos:pos + _CHUNK]
            done = K.sweep(chunk, st.kernel_args(), add_pts, add_n, add_r, f32(p.opacity), paint, cov, rgb, wmap,
                           st.background, p.area_weight, p.stroke_weight, f32(p.coverage_weight),
                           p.search_radius, p.search_step, energy, stats)
            pos += done
            if done < chunk.size:
                st.compact()
            if p.time_budget > 0 and time.perf_counter() - t0 > p.time_budget:
                out_of_time = True
                break
        energies.append(float(energy[0]))
        done_iterations = it + 1
        _, emap = _energy(st, paint, cov, rgb, wmap, p)
        report(it + 1, p.iterations, "relaxation")
        if out_of_time:
            break
    terms, emap = _energy(st, paint, cov, rgb, wmap, p)
    debug.view("model", paint, "image")
    debug.view("energy", emap, "scalar")
    meta = {"technique": "relaxation", "seed": render_seed(seed) if isinstance(seed, (int, np.integer)) else None,
            "energy": energies, "terms": terms, "iterations": done_iterations,
            "accepted": {"moved": int(stats[0]), "deleted": int(stats[1]), "added": int(stats[2])},
            "trials": int(stats[3]), "start": {"strokes": len(start), "layers": start.meta.get("layers", [])}}
    return st.strokes(meta)
