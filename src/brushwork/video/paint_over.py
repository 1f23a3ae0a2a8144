"""Paint-over (Hertzmann & Perlin 2000): repaint only where the video changes.

The first frame of a shot is painted normally.  Each next frame is painted *over* the previous
painting P, with strokes only where the footage changed (S: what the painting depicts)::

    P   = carry(P)                    control points moved by the forward flow (``warp``)
    S   = warp(S)                     by the backward flow, bicubic (``warp``)
    D_V = 255 |I_t - S|               per pixel, Euclidean RGB, 8-bit units (as T)
    C   = render(P)                   the canvas the new strokes go onto
    for each layer R_1 > ... > R_n:   a stroke in every grid cell M where (hertzmann)
        mean |C - ref_R| over M > T   (Hertzmann 1998's area error against the canvas)
        and mean D_V over M > T_V     (the paper's difference masking)
    P  += the new strokes;  S = I_t in every cell, of any layer, that passed the T_V test

The test is the tutorial's ``1/|M| sum ||I_{t+1} - I_t|| > T_V`` with the previous frame
replaced by S, the frame each region was last checked against: static regions and video noise
get no strokes, nor do regions the flow explains; a slow change (a fade) adds up until it
passes ``T_V``; and where carried strokes drift from the content (flow errors) the frame
disagrees with the carried S and the region is repainted (on Big Buck Bunny, comparing with
the previous frame left the dark strokes of the burrow on the rising rabbit's belly).  Where
the motion is not valid ``D_V`` is the largest difference ``255 sqrt(3)``; where the carried
strokes leave the canvas bare (hertzmann: coverage below half the opacity) it is infinite,
so holes are always filled.  ``T_V = 0`` repaints every cell that changed at all (plain
paint-over, gated by ``T`` alone); ``T_V`` above ``255 sqrt(3)`` freezes the painting.

Other stroke techniques (``litwinowicz``, ``haeberli``, ``moments``, ``pen-and-ink``...)
cannot paint over a canvas, so they are driven from the outside, with the same two tests: the
video changed (``T_V``) AND the painting no longer shows the frame (the part Hertzmann's area
error ``T`` plays above).  A generic painting has no reference to compare its canvas with
(hatching is far from the photo's colours by design), so it is compared with *itself*: the
error map ``E`` of the painting (its flat colours against the frame, both low-passed by 2 px,
largest channel difference; on the half-size grid) is kept where each place was painted and
carried by the flow like S.  Each frame::

    P = carry(P);  S, E_ref, A_ref = warp(S, E_ref, A_ref)      (half size)
    E = error(render_flat(P), I_t);  worse = E - E_ref;  A = coverage(P)
    hole = A < 1/2 where A_ref >= 1/2                             (carrying opened it)
    fresh = technique(I_t) in boxes around hole | specks_out(D_V > T_V and worse > margin)
    keep a fresh stroke if some place along it is a hole, or if more than a quarter of the
        places along it (boxes of side 2 max(r, 1), every max(r, 1) px: the region M is the
        stroke's footprint) pass both D_V > T_V and worse > repaint_margin on average,
        and if its colour is no farther from the low-passed frame along it than E there
        plus repaint_margin (a long stroke of new content does not reach over paint that
        shows its place right)
    P += kept (on top);  S, E_ref, A_ref renewed under them

The boxes go around places at least 3 half-size pixels wide (``specks_out``, a 3 x 3
opening; holes are never left out), and around the specks too while all the boxes cover at
most a quarter of the frame: flow and codec noise scatter specks of change over the whole
frame, and a box grown by two brushes around each had the boxes cover 0.81 of Big Buck
Bunny's frame at 640 x 272 on average with ``haeberli`` (the whole frame on 44 of 60 frames),
0.86 with ``moments``; without the specks, 0.16 and 0.41.  A speck left out stays worse than
its reference, so it is painted on a quieter frame or once it grows into a place (left out
always, the remnants of the synthetic occluder of tests/video kept the stale share of
``haeberli`` at 0.037 against the bar 0.036).  The carried population of the other methods
keeps the 2 x 2 opening: at 3 x 3, carphone's haeberli under ``hays-essa`` went stale (0.049
against the bar 0.041).

A place whose carried paint shows the frame as well as when it was painted keeps its paint,
however noisy the flow and the codec (on Big Buck Bunny, 24 frames, the warping error of
``haeberli`` fell from 0.31 to 0.06 of per-frame's): comparing the painting with its own past
is fair to every painter and freezes nothing -- paint that went stale (an occluder's strokes
left behind, a slow fade) is worse than its reference and is repainted.

Line art (every stroke in one ink: ``pen-and-ink``) is a texture whose density is the tone,
so it is decided at the tone's scale (4 px) on a full-size raster (at half size its lines
would be painted twice their width and dark hatching read as solid ink) and repainted region
by region: the region is where the hatching thinned out to half its coverage at painting
(a hole of a texture: bare paper between lines is none) or where ``D_V`` and the tone got
worse; the carried lines are cut to the outside of the region and the fresh ones to its
inside (:func:`~._paint_over_strokes.clip_strokes`: laid over one another, hatching piles up
until it is black), and lines the flow stretched or squeezed by more than ``frame_stretch`` in
one frame (torn at a motion boundary, smeared by motion blur) are dropped.  The technique's
own renderer draws the whole set.

Carrying strokes
    Strokes bend and travel with the content and keep their bristle texture (the render seed
    is the base seed, and each stroke keeps its id); occluded ones go (:func:`carry_strokes`).
    The canvas is rendered from the carried strokes, not resampled: OpenCV's bicubic
    resampling at half a pixel zeroes the period-2 px detail (bristles) in one frame.  Without
    ``warp`` strokes stay where they were painted (the paper's "paint on glass") and the
    driver estimates no flow.
Bounded stroke set
    Whenever the set has grown by ``prune_growth`` since the last pruning (and at each
    reset), strokes covered ``keep_depth`` times over are dropped: depth peeling of the
    painting order with flat renders that colour each stroke by a code (the strokes on top
    somewhere, then those on top somewhere among the rest, ...).  Codes are scattered, so
    anti-aliased edges blend into no stroke's code; a hidden stroke stays if the pixels it
    helps cover would turn bare without it.  Thin strokes count at least 1 px wide.  A frame
    is always the render of the set that is kept, so dropping never pops.
Reproducibility
    The state (:meth:`PaintOver.get_state`) holds the stroke arrays, S, the frame index (the
    randomness of frame i is ``frame_seed(seed, i)``), the generic painters' references
    (``E_ref``, ``A_ref``, and S at half size) and the counters; every frame is rendered from
    it, so a resumed render equals an uninterrupted one.

Deviations from the paper: it compares consecutive frames (S above) and does not say what
happens to occluded strokes or how the stroke list is bounded; the masking region M is the
layer's grid cell (for the generic painters, the new stroke's footprint); the treatment of
other painters -- the painting compared with its own error where it was painted, since they
have no canvas test of their own -- is ours.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import debug
from ..errors import InputError
from ..image import check_image, to_rgb
from ..params import Params, param
from ..references import cite
from ._paint_over_strokes import (MAX_DIFFERENCE, UNPAINTED, carry_strokes, change_map,
                                  clip_strokes, half_flow, half_image, hidden_strokes, is_ink,
                                  numbered, stroke_fit, stroke_samples, stroke_tests)
from ._stroke_video import beside_safe, gap_dabs, sample_colors
from .temporal import frame_seed, register_temporal

__all__ = ["PaintOver", "PaintOverParams", "change_map", "carry_strokes", "hidden_strokes",
           "MAX_DIFFERENCE", "UNPAINTED"]



def _colors_of(half: np.ndarray, shape):
    """``colors_at(xy)`` of :func:`~._stroke_video.gap_dabs`: the frame's colours at
    full-size points, from its half-size picture *half* low-passed by a pixel there (2 px
    of the frame, as the carried population's dabs); blurred only when a dab asks."""
    scale = np.array([half.shape[1] / shape[1], half.shape[0] / shape[0]], np.float32)

    def colors_at(xy):
        import cv2

        soft = cv2.GaussianBlur(half, (0, 0), 1.0, borderType=cv2.BORDER_REPLICATE)
        return np.clip(sample_colors(soft, (xy + 0.5) * scale - 0.5), 0.0, 1.0)

    return colors_at


def _sigma(ink: bool) -> float:
    """The low-pass of the generic painters' error maps, in half-size pixels: 2 px of the
    frame (a brush's footprint), 4 px for line art (its tone)."""
    return 2.0 if ink else 1.0


class PaintOverParams(Params):
    """Parameters of paint-over video (Hertzmann & Perlin 2000)."""

    change_threshold: float = param(
        16.0, "Difference masking: a region is repainted only where the new frame differs from "
        "what the (flow-carried) painting depicts by more than this on average (8-bit RGB "
        "distance, as the painter's T).", symbol="T_V", ge=0.0, le=450.0)
    repaint_margin: float = param(
        0.05, "Generic painters (all but Hertzmann's, whose own threshold T does this): a place "
        "that passed the difference masking is repainted only where the carried painting "
        "shows the frame worse than when it was painted there by more than this (largest "
        "channel difference, both low-passed by 2 px, averaged over boxes along the new "
        "stroke; 0.05 is about 13 of 255 levels), and a new stroke must show the frame under "
        "it no worse than the paint there plus this.", ge=0.0, le=1.0)
    frame_stretch: float = param(
        2.0, "Line art (pen and ink): a carried line whose extent (path length plus radius) one "
        "frame's flow stretched or squeezed by more than this factor is dropped and its place "
        "repainted (the flow tore it: a motion boundary, motion blur).", ge=1.01, le=100.0)
    warp: bool = param(True, "Carry the strokes' control points along the optical flow "
                       "before painting over them (off: strokes stay put, no flow needed).")
    visible_fraction: float = param(
        0.5, "A carried stroke is dropped when its content stays visible (not occluded) at "
        "fewer than this share of its control points.", ge=0.0, le=1.0)
    keep_depth: int = param(2, "Strokes covered this many times over by later strokes are "
                            "dropped (depth peeling; higher keeps more paint showing through "
                            "thin or translucent strokes).", ge=1, le=8)
    prune_growth: float = param(1.5, "Drop covered strokes whenever the stroke set has grown "
                                "by this factor since the last time.", ge=1.0, le=100.0)


@register_temporal("paint-over", params=PaintOverParams, kinds=("strokes",), rank=10,
                   references=cite("hertzmann2000"))
class PaintOver:
    """Paint over the previous painting only where the video changes (Hertzmann & Perlin
    2000), strokes carried by the optical flow."""

    def __init__(self, technique, params, options: PaintOverParams | None = None, *,
                 seed: int = 0, first_index: int = 0):
        from ..strokes.hertzmann import HertzmannParams

        self.technique, self.params, self.seed = technique, params, int(seed)
        self.options = options if options is not None else PaintOverParams()
        self.index = int(first_index)
        self.uses_motion = self.options.warp
        self._layered = isinstance(params, HertzmannParams)
        self._ink = False  # every stroke in one ink (line art): set by the first painting
        self.strokes = None   # the painting: a StrokeSet
        self.shown = None     # the strokes of the last frame as rendered (gap dabs and all)
        self.depicted = None  # S: what the painting depicts (generic painters: half size)
        self.err_ref = None   # generic painters: the painting's error where it was painted
        self.alpha_ref = None  # ... and its coverage (both half size, carried by the flow)
        self.new_strokes = 0  # strokes added at the last frame
        #: set by the driver: reset and step may return a future of the frame, rendered
        #: beside the next frame's work (:func:`~._pipeline.render_beside`)
        self.defer_render = False
        self._deferrable = self._layered or beside_safe(technique)  # (render_beside)
        self._next_id = self._next_order = self._baseline = 0

    # ------------------------------------------------------------------ Hertzmann's layers
    def _bare(self, strokes):
        """Where *strokes* leave the canvas bare (coverage below half the opacity) and the
        unlit raster."""
        from ..strokes.render import rasterize

        r = rasterize(strokes, self.params, seed=self.seed, alpha=True)
        return r.alpha < 0.5 * self.params.opacity, r

    def _paint_layers(self, rgb, live, change):
        """Hertzmann's layers over *live* for *rgb*, gated by *change* unless None: the new
        strokes, the canvas, where it is bare and the pixels checked against *rgb*."""
        from ..strokes.hertzmann import paint_layers

        rng = np.random.default_rng(frame_seed(self.seed, self.index))
        bare, raster = self._bare(live)
        if change is not None:
            change[bare] = UNPAINTED
        layers = paint_layers(rgb, self.params, raster.image, raster.alpha, rng=rng,
                              texture_seed=self.seed, background=tuple(live.background),
                              change=change, change_threshold=self.options.change_threshold,
                              first_id=self._next_id, first_order=self._next_order)
        return (layers.strokes, layers.canvas, layers.alpha < 0.5 * self.params.opacity,
                layers.checked)

    # ------------------------------------------------------------------ generic painters
    def _raster(self, strokes):
        """Flat colours and coverage of *strokes* on the half-size grid (no texture): the
        decision maps are low-passed (:func:`~._stroke_video.flat_half_raster`).  Line art
        keeps its lines' exact widths there: raised to a half-size pixel they were painted
        twice their width, and dark hatching read as solid ink whatever its density, so
        they were painted at full size and reduced, at four times the cost, for the same
        decisions (its maps are low-passed by the tone's 4 px: stale share after the
        occlusion clip's occluder 0.173 against 0.166, Big Buck Bunny 0.602 against 0.608,
        carphone 0.235 against 0.231, bars 0.183, 0.864, 0.317)."""
        from ._stroke_video import flat_half_raster

        return flat_half_raster(strokes, thin_lines=self._ink)

    def _paint_where(self, rgb, where, rng, specks=None):
        """The technique's painting of *rgb* in boxes around *where* (half size; and its
        *specks* too while all the boxes cover at most a quarter of the frame:
        :func:`~._stroke_video.boxes_with_specks`), grown by
        twice the largest brush so that the strokes there see their surroundings
        (:func:`~._stroke_video.paint_boxes`: merged where their union costs no more than
        both, the whole frame when they cover most of it), all painted in one call
        (:mod:`._mosaic`: a painter's setup, its orientation field, costs as much as a
        sixteenth of the frame, and painted box by box the boxes had to be merged freely):
        a slow shot costs a fraction of a painting.

        Line art keeps its boxes merged freely and painted one by one: they are few, so the
        mosaic saves little, and it changed which hatching a region gets for no better
        (stale share after the occlusion clip's occluder, seeds 1-3: 0.188, 0.146, 0.144
        with it, 0.166, 0.152, 0.157 without; bar 0.18)."""
        from ..strokes.model import StrokeSet
        from ._mosaic import MOSAIC_PAD, boxes_picture, unpack_strokes_to_boxes
        from ._stroke_video import BOX_COST, boxes_with_specks

        h, w = rgb.shape[:2]
        radius = float(self.strokes.radius.max()) if len(self.strokes) else 8.0
        grow = int(2 * radius) + 4
        boxes = [(2 * y0, 2 * x0, min(2 * y1, h), min(2 * x1, w)) for y0, x0, y1, x1 in
                 boxes_with_specks(where, specks, -(-grow // 2),
                                   cost=h * w // 64 if self._ink else BOX_COST)]
        if not boxes:
            return StrokeSet.empty((h, w))
        if self._ink:
            parts = []
            for y0, x0, y1, x1 in boxes:
                s = self.technique.paint(np.ascontiguousarray(rgb[y0:y1, x0:x1]), self.params,
                                         seed=rng)
                if len(s):
                    parts.append(StrokeSet(s.points + np.float32((x0, y0)), s.offsets,
                                           s.radius, s.color, s.opacity, shape=(h, w),
                                           order=s.order, id=s.id, curve=s.curve,
                                           background=s.background))
            return StrokeSet.concatenate(parts, renumber=True) if parts else \
                StrokeSet.empty((h, w))
        # the boxes painted in one call, packed side by side (:mod:`._mosaic`): the
        # painter's setup is paid once, not once a box
        img, places = boxes_picture(rgb, boxes, MOSAIC_PAD)
        s = self.technique.paint(img, self.params, seed=rng)
        return unpack_strokes_to_boxes(s, boxes, places, (h, w))

    def _step_generic(self, rgb, motion):
        """One frame of a generic painter (see the module): the new strokes kept, the set."""
        from ..fields.colour_difference import error_map, lowpass
        from ..strokes.model import StrokeSet
        from ._stroke_video import half_size, without_specks
        from .motion import warp

        o = self.options
        live, half = self.strokes, half_image(rgb)
        if o.warp:
            live = carry_strokes(live, motion, o.visible_fraction,
                                 o.frame_stretch if self._ink else None)
            back, valid = half_flow(motion)
            change, depicted = change_map(half, self.depicted, flow=back, valid=valid)
            err_then, alpha_then = warp(self.err_ref, back), warp(self.alpha_ref, back)
        else:
            change, depicted = change_map(half, self.depicted, warp=False)
            err_then, alpha_then = self.err_ref, self.alpha_ref
        now, ink = self._raster(live), self._ink
        err_now = error_map(half, now.image, sigma=_sigma(ink))
        worse = err_now - err_then
        tv, margin = o.change_threshold, o.repaint_margin
        if ink:
            return self._step_ink(rgb, live, now, half, change, depicted, worse,
                                  (err_then, alpha_then))
        hole = (now.alpha < 0.5) & (alpha_then >= 0.5)  # carrying opened it
        # candidates, per pixel, less the specks of flow and codec noise (see the module);
        # each new stroke is judged over its own footprint below
        stale = (change > tv) & (worse > margin)
        where = hole | without_specks(stale, 3)
        debug.view("paint-over-change", np.minimum(change, MAX_DIFFERENCE), "scalar")
        new = StrokeSet.empty(rgb.shape[:2])
        if stale.any() or hole.any():
            rng = np.random.default_rng(frame_seed(self.seed, self.index))
            new = self._paint_where(rgb, where, rng, specks=stale & ~where)
        if len(new):
            small = half_size(new)
            along = stroke_samples(small)  # the places along each stroke, for both tests
            keep = stroke_tests(small, [hole.astype(np.float32)], [0.0], along=along) | \
                stroke_tests(small, [np.minimum(change, MAX_DIFFERENCE), worse], [tv, margin],
                             0.25, along=along)
            # and it must show the frame under it about as well as the paint there does (a
            # long stroke of the new content must not reach over what is painted right)
            own, there = stroke_fit(small, lowpass(half, _sigma(False)), err_now, along)
            keep &= own <= there + margin
            new = numbered(new.select(keep), self._next_id, self._next_order)
        return live, new, now, half, depicted, (err_then, alpha_then), None

    def _step_ink(self, rgb, live, now, half, change, depicted, worse, refs):
        """Line art (every stroke in one ink, pen and ink): the hatching of a region is one
        texture whose density is the tone, so a place is repainted as a whole -- its lines
        replaced by a fresh hatching's, new lines not laid over old ones (hatching would pile
        up until it is black) -- and decided at the tone's scale, where the carried lines
        thinned out (a hole in a texture: bare paper between lines is none) or where the
        video changed and the tone is worse than it was."""
        import cv2

        from ..fields.colour_difference import lowpass
        from ..strokes.model import StrokeSet

        o = self.options
        sigma = _sigma(True)
        before = lowpass(refs[1], sigma)
        cover = lowpass(now.alpha, sigma)
        thinner = (cover < 0.5 * before) & (before > 0.05)
        k = int(2 * sigma) + 1
        dv = cv2.blur(np.minimum(change, MAX_DIFFERENCE), (k, k))
        region = thinner | ((dv > o.change_threshold) &
                            (cv2.blur(worse, (k, k)) > o.repaint_margin))
        # no specks (opened), and grown by a pixel of the half-size grid
        cross = np.ones((3, 3), np.uint8)
        region = cv2.dilate(cv2.morphologyEx(region.astype(np.uint8), cv2.MORPH_OPEN, cross),
                            cross).astype(bool)
        debug.view("paint-over-change", np.minimum(change, MAX_DIFFERENCE), "scalar")
        new = StrokeSet.empty(rgb.shape[:2])
        if not region.any():
            return live, new, now, half, depicted, refs, region
        rng = np.random.default_rng(frame_seed(self.seed, self.index))
        new = self._paint_where(rgb, region, rng)
        h, w = rgb.shape[:2]
        full = region.repeat(2, axis=0).repeat(2, axis=1)[:h, :w]
        new = numbered(new, self._next_id, self._next_order)
        new, next_id = clip_strokes(new, full, self._next_id + len(new))
        kept, next_id = clip_strokes(live, ~full, next_id, reach=False)
        self._next_id = next_id
        return kept, new, now, half, depicted, refs, region

    # ------------------------------------------------------------------ shared
    def _prune(self, live, bare):
        """*live* without its strokes hidden ``keep_depth`` times over, and whether any went.
        Hidden strokes whose box holds a pixel that their going would leave bare stay."""
        from ._stroke_video import half_size

        # the generic painters' sets peeled on the half-size canvas (a quarter of the cost; a
        # stroke whose going would leave a pixel bare stays, below); Hertzmann's fine layers
        # (2 px brushes) need the full size
        ink = not self._layered and self._ink
        hidden = hidden_strokes(live if self._layered or ink else half_size(live),
                                self.options.keep_depth)
        if not hidden.any():
            return live, False
        if self._layered:
            if bare is None:
                bare = self._bare(live)[0]
            lost = self._bare(live.select(~hidden))[0] & ~bare
        else:
            lost = (self._raster(live.select(~hidden)).alpha < 0.5) & ~bare
            lost = lost.repeat(2, axis=0).repeat(2, axis=1)[:live.shape[0], :live.shape[1]]
        if lost.any():
            import cv2

            # a hidden stroke stays if its box (x0 <= x + 1/2, x1 >= x - 1/2, the same in y)
            # holds a lost pixel: the lost pixels counted in each box by an integral image
            # (the pixels against every box cost half a second a prune on 20 000 strokes)
            idx = np.flatnonzero(hidden)
            box = live.bounds()[idx].astype(np.float64)
            h, w = lost.shape
            x0 = np.clip(np.ceil(box[:, 0] - 0.5), 0, w).astype(np.intp)
            x1 = np.clip(np.floor(box[:, 2] + 0.5) + 1, x0, w).astype(np.intp)
            y0 = np.clip(np.ceil(box[:, 1] - 0.5), 0, h).astype(np.intp)
            y1 = np.clip(np.floor(box[:, 3] + 0.5) + 1, y0, h).astype(np.intp)
            ii = cv2.integral(lost.astype(np.uint8))
            back = (ii[y1, x1] - ii[y0, x1] - ii[y1, x0] + ii[y0, x0]) > 0
            hidden[idx[back]] = False
        return live.select(~hidden), True

    def _grow(self, live, new):
        """*live* with the *new* strokes on top; drops covered strokes when it has grown."""
        from ..strokes.model import StrokeSet

        self.new_strokes = len(new)
        if len(new):
            live = StrokeSet.concatenate([live, new]) if len(live) else new.replace(
                background=live.background)
            self._next_id = max(self._next_id, int(new.id.max()) + 1)
            self._next_order = float(new.order.max()) + 1.0
        return live

    def _render(self, live, frame):
        """The frame of *live*: rendered now, or a future of it with ``defer_render``
        (:func:`~._pipeline.render_beside`: *live* is not changed after, each step makes a
        new set)."""
        import functools

        from ..strokes.render import render_strokes
        from ._pipeline import render_beside
        from ._stroke_video import render_technique

        self.shown = live
        job = functools.partial(render_strokes, live, self.params, seed=self.seed) \
            if self._layered else functools.partial(render_technique, self.technique,
                                                    self.params, live, frame, self.seed)
        return render_beside(job, defer=self.defer_render and self._deferrable)

    def _finish_layers(self, rgb, live, new, canvas, bare, depicted, checked) -> np.ndarray:
        live = self._grow(live, new)
        if len(live) > self.options.prune_growth * self._baseline or not self._baseline:
            live, pruned = self._prune(live, bare)
            if pruned:
                canvas = None
            self._baseline = max(len(live), 1)
        self.depicted = rgb.copy() if checked is None else \
            np.where(checked[..., None], rgb, depicted)
        self.strokes = live
        self.index += 1
        if canvas is None or getattr(self.params, "paint_texture", False):
            return self._render(live, rgb)
        return canvas

    def _patched(self, live, now, region):
        """:meth:`_raster` of *live* where it differs from *now* (the raster of the set before
        the lines of *region* were replaced): painted in the window around *region* only."""
        from ..strokes.render import Raster, rasterize
        from ._stroke_video import half_size

        ys, xs = np.nonzero(region)
        hh, hw = region.shape
        y0, x0 = max(int(ys.min()) - 2, 0), max(int(xs.min()) - 2, 0)
        y1, x1 = min(int(ys.max()) + 3, hh), min(int(xs.max()) + 3, hw)
        r = rasterize(half_size(live, thin=self._ink), brush_texture=False, alpha=True,
                      window=(y0, x0, y1, x1))
        image, alpha = now.image.copy(), now.alpha.copy()
        image[y0:y1, x0:x1] = r.image
        alpha[y0:y1, x0:x1] = r.alpha
        return Raster(image, alpha, None)

    def _finish_generic(self, rgb, live, new, now, half, depicted, refs,
                        region=None) -> np.ndarray:
        """The generic painters' set, S, the error and coverage references, the frame (with
        :func:`~._stroke_video.gap_dabs` under it: the carried strokes' gaps)."""
        from ..fields.colour_difference import error_map
        from ..strokes.model import StrokeSet
        from ..strokes.render import rasterize
        from ._stroke_video import half_size

        live = self._grow(live, new)
        covered = region
        if now is None:  # the first frame
            flat = self._raster(live)
            covered = np.ones(flat.alpha.shape, bool)
        elif region is not None:  # line art: its lines replaced in the region
            flat = self._patched(live, now, region) if region.any() else now
        elif len(new):  # the new strokes on top of the carried ones
            top = rasterize(half_size(new), brush_texture=False, canvas=now.image, alpha=True)
            covered = top.alpha >= 0.5
            flat = type(top)(top.image, 1.0 - (1.0 - now.alpha) * (1.0 - top.alpha), None)
        else:
            flat, covered = now, np.zeros(now.alpha.shape, bool)
        cover = flat.alpha  # of the set shown, for its gap dabs
        if len(live) > self.options.prune_growth * self._baseline or not self._baseline:
            live, pruned = self._prune(live, flat.alpha < 0.5)
            self._baseline = max(len(live), 1)
            if pruned and not self._ink:  # buried strokes' edges are gone: a static shot
                cover = self._raster(live).alpha  # keeps the same dabs next frame
        err = error_map(half, flat.image, sigma=_sigma(self._ink))
        if refs is None:
            self.err_ref, self.depicted, self.alpha_ref = err, half, flat.alpha
        else:
            self.err_ref = np.where(covered, err, refs[0]).astype(np.float32)
            self.depicted = np.where(covered[..., None], half, depicted)
            self.alpha_ref = np.where(covered, flat.alpha, refs[1]).astype(np.float32)
        self.strokes = live
        self.index += 1
        gaps = None if self._ink else gap_dabs(live, cover, _colors_of(half, rgb.shape))
        return self._render(live if gaps is None else StrokeSet.concatenate([gaps, live]), rgb)

    # ------------------------------------------------------------------ protocol
    def reset(self, frame) -> np.ndarray:
        """Paint the first frame of a shot anew."""
        from ..strokes.model import StrokeSet

        rgb = to_rgb(check_image(frame, name="frame"))
        h, w = rgb.shape[:2]
        self._next_id = self._next_order = self._baseline = 0
        if self._layered:
            from ..strokes.hertzmann import CANVAS_COLOURS

            canvas = self.params.canvas
            bg = tuple(float(v) for v in rgb.reshape(-1, 3).mean(axis=0)) if canvas == "mean" \
                else CANVAS_COLOURS[canvas]
            new, canvas, bare, _ = self._paint_layers(
                rgb, StrokeSet.empty((h, w), background=bg), None)
            return self._finish_layers(rgb, StrokeSet.empty((h, w), background=bg), new,
                                       canvas, bare, None, None)
        rng = np.random.default_rng(frame_seed(self.seed, self.index))
        new = numbered(self.technique.paint(rgb, self.params, seed=rng), 0, 0.0)
        self._ink = is_ink(new)
        empty = StrokeSet.empty((h, w), background=tuple(float(v) for v in new.background))
        return self._finish_generic(rgb, empty, new, None, half_image(rgb), None, None)

    def step(self, frame, motion) -> np.ndarray:
        """Paint the next frame over the carried painting where the video changed."""
        rgb = to_rgb(check_image(frame, name="frame"))
        if self.strokes is None:
            return self.reset(rgb)
        shape = rgb.shape[:2]
        if tuple(self.strokes.shape) != shape or (self.options.warp and (
                motion is None or motion.shape != shape)):
            raise InputError(f"paint-over: frame {shape[1]} x {shape[0]} does not match the "
                             "previous frame or the motion")
        if not self._layered:
            return self._finish_generic(rgb, *self._step_generic(rgb, motion))
        live = self.strokes
        if self.options.warp:
            live = carry_strokes(live, motion, self.options.visible_fraction)
        change, depicted = change_map(rgb, self.depicted, motion, warp=self.options.warp)
        new, canvas, bare, checked = self._paint_layers(rgb, live, change)
        debug.view("paint-over-change", np.minimum(change, MAX_DIFFERENCE), "scalar")
        return self._finish_layers(rgb, live, new, canvas, bare, depicted, checked)

    _STATE_MAPS = ("depicted", "err_ref", "alpha_ref")

    def get_state(self) -> dict[str, Any]:
        """The painting (stroke arrays), what it depicts, the references and the counters."""
        state: dict[str, Any] = {"index": self.index, "next_id": self._next_id,
                                 "next_order": self._next_order, "baseline": self._baseline}
        if self.strokes is not None:
            s = self.strokes
            state.update({k: getattr(self, k) for k in self._STATE_MAPS
                          if getattr(self, k) is not None})
            state.update(shape=list(s.shape), background=s.background.tolist(),
                         strokes={k: getattr(s, k) for k in ("points", "offsets", "radius",
                                                              "color", "opacity", "order", "id",
                                                              "curve")})
        return state

    def set_state(self, state) -> None:
        """Continue from :meth:`get_state`'s state."""
        from ..strokes.model import StrokeSet

        self.index, self._next_id = int(state["index"]), int(state["next_id"])
        self._next_order, self._baseline = float(state["next_order"]), int(state["baseline"])
        for k in self._STATE_MAPS:
            setattr(self, k, np.ascontiguousarray(state[k], dtype=np.float32)
                    if k in state else None)
        if "strokes" not in state:
            self.strokes = None
            return
        a = state["strokes"]
        self.strokes = StrokeSet(a["points"], a["offsets"], a["radius"], a["color"], a["opacity"],
                                 shape=tuple(state["shape"]), order=a["order"], id=a["id"],
                                 curve=np.asarray(a["curve"]), background=state["background"])
        self._ink = not self._layered and is_ink(self.strokes)
