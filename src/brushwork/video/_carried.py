"""The generic way any stroke technique goes through a video (used by the ``litwinowicz`` and
``hays-essa`` temporal methods for painters without their own video growth: Hertzmann,
Haeberli, moments, relaxation, pen and ink).

The first frame of a shot is painted by the technique; every stroke's control points are then
carried by the flow and its colour resampled from the frame; strokes that became occluded, left
the frame or crowd their layer die (ink lines crowd only the lines of about their course: pen
and ink cross-hatches, :func:`_courses`); new strokes come from fresh paintings of the frame
where content appeared or a hole opened (see :mod:`._stroke_video`).

Occlusion
    By default (``hays-essa``, which fades such strokes out instead) a stroke dies when its
    anchor's content fails the flow's forward-backward check.  With ``occlusion_frames``
    (the ``litwinowicz`` method) a stroke is occluded when fewer than half of its control
    points stay visible (paint-over's rule; points leaving the frame are not occluded), is
    carried and drawn on meanwhile with the colour it had (its anchor shows something else),
    and dies after more than ``occlusion_frames`` occluded frames in a row: the check fails
    on fast motion far more often than content is really hidden.  With ``line_births`` the
    lines of ink painters are born where a quarter of their control points lie on what needs
    paint, as well as where their anchor does (see :meth:`CarriedPopulation._births`), and
    appeared content is opened for them as for the other painters (:func:`_appeared`).

Fidelity
    Carrying keeps a stroke's place and shape, which is right only while the content under it
    is what the stroke was painted for.  Each frame, every carried stroke's colour (resampled
    from the frame at its anchor, low-passed over time by ``color_smoothing`` where the method
    has it) is compared with the frame along its whole path, low-passed by its brush
    (:func:`~._stroke_video.path_errors`).  A stroke whose error has grown by more than
    ``stale_threshold`` beyond its error at birth no longer depicts the frame -- an occluder's
    stroke left over the background, a stroke stretched across a new edge -- and is retired
    like an occluded one (at once, or fading out with fades); the hole it leaves is repainted
    by the births.  Comparing with the error at birth makes the test fair to every painter:
    a hatching line is far from the photo's colour from the start, a Hertzmann stroke close.
    The gaps carried strokes open between them, too small to be holes, are filled each
    frame with dabs of the frame's colour under every stroke (:func:`~._stroke_video.
    gap_dabs`): the bare canvas never shows.

Cost
    Carrying must cost less than painting each frame anew (issue 9).  A fresh painting is
    made only in boxes around the places that need it (appeared content, holes, stale
    paint), each blob's box grown by twice the largest brush and 4 px (one brush painted a
    quarter less, but a Hertzmann stroke born there, cut at the box, was too short to
    repaint the synthetic occlusion of tests/video), boxes merged only where their union
    costs no more than both; at most ``repaint_budget`` of the frame is painted per frame
    (or a square six growths wide, if larger: small frames), the blobs with the most need
    first, large boxes cut into tiles.  What does not fit waits: appeared content and holes are
    remembered (``pending``, carried by the flow), and stale paint not repainted stays worse
    than its reference, so it comes back by itself.  Stale paint is no reason to paint where
    it is a speck (a 2 x 2 opening on the half-size grid: a box around each speck had a
    fifth of Big Buck Bunny's frame painted every frame for 0.4 % of its pixels; a
    fifteenth without them).  Stale paint that a fresh painting of this frame shows no
    better (by the margin) rests for ``_REST`` frames (a map carried by the flow): it calls
    for no fresh painting meanwhile, and is judged again after that.  About half of
    Hertzmann's stale places on Big Buck Bunny are of that kind (the flow carries the
    reference a little off an edge), and a box grown by two brushes around each, merged,
    had the whole frame repainted on most frames of the clip's second half (boxes 0.67 of
    the frame on average, the mosaic 0.75; resting, 0.45 and 0.59).  Settling them for
    good (the fresh painting's error as their reference) cut it to 0.40 but kept an
    occluder's strokes that a fresh painting did not beat on one frame for the rest of the
    shot (tests/video's occlusion under litwinowicz: stale share 0.085 against the bar
    0.069).  Not for ink painters (not measured alone: with it and smaller boxes the carried
    hatching's stale share after the occlusion clip's occluder rose from 0.176 to 0.205,
    bar 0.183).
    All boxes of a frame are painted in one call of the painter, packed side by side
    (:mod:`._mosaic`: painted one call a box, 12-27 boxes a frame cost a whole painting in
    the painters' setup), ink painters' too (their hatching's tone is local: the painter
    blurs the luma by a few pixels).  A painter declared ``paints_beside`` (pen and ink,
    Hertzmann) paints them in two such calls at once, half of the boxes by area on a thread
    beside with serial kernels (:func:`_halves`, :func:`~._pipeline.serially_beside`; the
    same seed, the same bits where the stages run in turn).  Pen and ink's painting is mostly
    serial (its streamlines): the fresh hatching was two fifths of the main thread's frame,
    and the second core, which the render and the flow leave half idle, now takes half of it
    (pen and ink under ``hays-essa`` 0.80-0.84 of per-frame painting's speed end to end ->
    0.98-1.10).  Hertzmann's painter too, although its layers run parallel kernels: beside
    the frame's render (a thread of serial kernels) a parallel kernel is no faster than one
    thread (its pool splits the work in two fixed halves and one of them shares a core with
    the render), so the main thread's fresh painting, half of its frame, ran as if serial
    while the second core waited for it (under ``hays-essa`` 1.08-1.29 times as fast in
    one process with the halves off and on in turn, four rounds; 0.89-0.95 of per-frame
    painting's speed in the benchmark's tables, 0.78 before; Big Buck Bunny's stale share
    over seeds 1-7 0.103 -> 0.108 on average, per-frame 0.095, bar 0.14).  The fresh
    paintings are made with flat layer renders (the strokes are rendered textured in the
    frame) and their error maps from the painter's own picture where it has one.  Strokes covered twice over by
    later ones are dropped (paint-over's depth peeling, on the half-size canvas) whenever
    the set has grown by half: the set stays about a painting's size and the render does
    not pay for buried paint.  The maps behind the decisions (errors, coverage) are made on
    the half-size grid, and the blurs by brush size once per frame, sampled at a reduced
    size.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ..image import check_image, to_rgb
from ..fields.colour_difference import error_map, lowpass
from ..strokes.model import StrokeSet
from ._mosaic import MOSAIC_PAD, boxes_picture, unpack_strokes_to_boxes
from ._paint_over_strokes import is_ink
from ._stroke_video import (StrokeMotionParams, age_and_fade, anchored_near, anchors,
                            beside_safe, carry_strokes, fade_factor, flat_half_raster,
                            fresh_keys, gap_dabs, half_size, join_columns, median_spacing,
                            near_points, pack_strokes, paint_boxes, path_errors, path_lengths,
                            render_technique, sample_colors, share_on, take_columns, thin_out,
                            underpainting, unpack_strokes, without_specks)

__all__ = ["CarriedPopulation"]

_SIGMA = 2.0  # px: the low-pass under the fidelity tests (a brush's footprint, not its bristles)
_PRUNE_GROWTH = 1.5   # covered strokes are dropped whenever the set has grown by this factor
_KEEP_DEPTH = 2       # ... covered this many times over (as paint-over's keep_depth)
_VISIBLE_SHARE = 0.5  # occlusion grace: occluded below this share of visible control points
_LINE_SHARE = 0.25    # line births: a fresh line on need at more than this share of its points
_REST = 5             # frames stale paint rests after a fresh painting showed it no better
_COURSES = 4          # ink lines crowd lines whose chord lies in their quarter of the half-turn


class CarriedPopulation:
    """The generic strategy for any stroke technique (see the module): the technique's own
    strokes carried by the flow, recoloured, thinned out and renewed from fresh paintings."""

    def __init__(self, technique, params, options: StrokeMotionParams, fade_frames: int = 0,
                 color_smoothing: float = 0.0, occlusion_frames: int = 0,
                 line_births: bool = False):
        self.technique, self.params, self.options = technique, params, options
        self.fade_frames = int(fade_frames)
        self.color_smoothing = float(color_smoothing)
        self.occlusion_frames = int(occlusion_frames)
        self.line_births = bool(line_births)
        self.deferrable = beside_safe(technique)  # its render may run beside (render_job)
        self.base = None
        self.shape = None

    def _paint(self, frame, seed, flat: bool = False) -> StrokeSet:
        """The technique's painting of *frame*; *flat*: ``(strokes, picture or None)``, its
        own layer renders (the canvas it paints each layer against) without bristle texture,
        a third cheaper -- fresh strokes are rendered with the texture in the frame, like
        every carried one -- and the picture its *painting* function composited, if any."""
        p = self.params
        if not flat:
            return self._strokes(self.technique.paint(frame, p, seed=seed))
        if getattr(p, "brush_texture", False):
            p = p.replace(brush_texture=False)
        if self.technique.painting is not None:  # its own picture comes with it (Hertzmann)
            s, canvas = self.technique.painting(frame, p, seed=seed)
            return self._strokes(s), canvas
        return self._strokes(self.technique.paint(frame, p, seed=seed)), None

    def _strokes(self, s) -> StrokeSet:
        if not isinstance(s, StrokeSet):
            raise InputError(f"technique '{self.technique.name}' returned "
                             f"{type(s).__name__}, not a StrokeSet")
        return s

    @staticmethod
    def _groups(radius) -> np.ndarray:
        return np.rint(np.log2(np.maximum(radius, 0.25))).astype(np.int64)

    def _layer(self, g: int, xy, order) -> int:
        """Row of layer *g* in the layer table, added from *xy*/*order* when new."""
        hit = np.flatnonzero(self.layers["group"] == g)
        if len(hit):
            return int(hit[0])
        row = {"group": np.array([g]), "spacing": np.array([median_spacing(xy)]),
               "lo": np.array([order.min(initial=0.0)]), "hi": np.array([order.max(initial=0.0)])}
        self.layers = join_columns(self.layers, row)
        return len(self.layers["group"]) - 1

    def _courses_of(self, strokes: StrokeSet) -> np.ndarray | None:
        """Of ink painters, each line's course (:func:`_courses`): lines crowd only lines of
        about their own course; None for the others (strokes of one layer crowd each other
        whatever their direction)."""
        return _courses(strokes) if self.ink else None

    def start(self, frame, rng, seed) -> None:
        self._blurs = {}
        s = self._paint(frame, seed)
        self.shape = s.shape
        xy = anchors(s)
        group = self._groups(s.radius)
        self.layers = {"group": np.zeros(0, np.int64), "spacing": np.zeros(0),
                       "lo": np.zeros(0), "hi": np.zeros(0)}
        # ink painters (pen and ink) draw every stroke in one colour that is not the image's:
        # their strokes keep it instead of following the frame
        self.ink = is_ink(s)
        keep = np.ones(len(s), bool)
        course = self._courses_of(s)
        for g in np.unique(group).tolist():
            sel = np.flatnonzero(group == g)
            row = self._layer(g, xy[sel], s.order[sel])
            d = self.options.min_distance * self.layers["spacing"][row]
            for part in _by_course(sel, course):
                keep[part] = thin_out(xy[part], d, rng)
        s, xy, group = s.select(keep), xy[keep], group[keep]
        n = len(s)
        self.base = s
        self.cols = {"offset": s.color - self._samples(frame, xy, group), "group": group,
                     "age": np.full(n, max(self.fade_frames, 1), np.int64),
                     "fade": np.full(n, -1, np.int64), "err0": self._errors(frame, s, group),
                     "extent0": self._extent(s), "occluded": np.zeros(n, np.int64)}
        self.next_id = int(s.id.max(initial=-1)) + 1
        self._recolor(frame, xy)
        self.pruned = 0
        self._prune()
        first = self._raster(self.base)
        self.alpha_ref = first.alpha
        self.err_ref = error_map(_half_image(frame), first.image, sigma=0.5 * _SIGMA)
        self.pending = np.zeros(first.alpha.shape, bool)
        self.resting = np.zeros(first.alpha.shape, np.float32)
        self.gaps = None if self.ink else self._gap_dabs(frame, first.alpha)  # thinned out

    def _blurred(self, frame, sigma: float, xy) -> np.ndarray:
        """Colours ``(n, 3)`` at *xy* of the frame blurred by *sigma* (:func:`_fast_blur`,
        made once per frame and sigma: :meth:`start` and :meth:`advance` empty the cache):
        recolouring, the drift test and the births all sample the same blurs."""
        key = max(float(sigma), 0.5)  # underpainting blurs by half a pixel at least
        if key not in self._blurs:
            self._blurs[key] = _fast_blur(frame, key)
        return _sample_blur(self._blurs[key], xy)

    def _samples(self, frame, xy, group) -> np.ndarray:
        """Colours of the frame at *xy*, blurred by each stroke's brush radius (its layer's
        octave): a stroke's colour does not hinge on the pixel under its anchor."""
        out = np.empty((len(xy), 3), np.float32)
        for g in np.unique(group).tolist():
            sel = group == g
            out[sel] = self._blurred(frame, 2.0 ** g, xy[sel])
        return out

    def _errors(self, frame, strokes: StrokeSet, group) -> np.ndarray:
        """Each stroke's colour against the frame along its path, low-passed by half its
        brush (a stroke's own footprint, not its neighbourhood)."""
        if not len(strokes):
            return np.zeros(0)
        per_point = np.repeat(group, np.diff(strokes.offsets))
        c = np.empty((len(per_point), 3), np.float32)
        for g in np.unique(group).tolist():
            sel = per_point == g
            c[sel] = self._blurred(frame, 0.5 * 2.0 ** g, strokes.points[sel])
        return path_errors(None, strokes, samples=c)

    @staticmethod
    def _extent(strokes: StrokeSet) -> np.ndarray:
        """Path length plus radius: what the stretch test compares with the birth's."""
        return path_lengths(strokes) + strokes.radius

    def _retired(self, frame) -> np.ndarray:
        """Strokes that no longer depict the frame: colour drifted from the frame along the
        path, or the path deformed by the flow (see the module's Fidelity)."""
        o, c = self.options, self.cols
        drift = self._errors(frame, self.base, c["group"]) - c["err0"] > o.stale_threshold
        ratio = self._extent(self.base) / c["extent0"]
        return drift | (ratio > o.max_stretch) | (ratio < 1.0 / o.max_stretch)

    def _recolor(self, frame, xy, smooth: bool = False) -> None:
        """Colours from the frame at the anchors *xy* (plus each stroke's offset at birth);
        *smooth*: low-passed over time by ``color_smoothing``."""
        if self.ink:
            return
        c = np.clip(self._samples(frame, xy, self.cols["group"]) + self.cols["offset"], 0, 1)
        if smooth and self.color_smoothing > 0:
            k = np.float32(1.0 - self.color_smoothing)
            c = self.base.color + k * (c - self.base.color)
        self.base = self.base.replace(color=c.astype(np.float32))

    @staticmethod
    def _thinner(alpha: np.ndarray, before: np.ndarray) -> np.ndarray:
        """Where the carried paint now covers less than half of what it covered on the last
        frame (carried here), both low-passed: a hole in a painting, or hatching gone sparse
        (line art never covers every pixel, so bare paper between lines is no hole)."""
        b = lowpass(before, 0.5 * _SIGMA)  # on the half-size grid
        return (lowpass(alpha, 0.5 * _SIGMA) < 0.5 * b) & (b > 0.05)

    def _raster(self, s: StrokeSet):
        """The strokes' flat colours and coverage (no paint texture), rasterized at half the
        resolution (:func:`~._stroke_video.flat_half_raster`): both only feed low-passed
        comparisons (error maps at ``_SIGMA``, coverage), made on the half-size grid, and
        the rasterizer's cost is its area (a quarter).  Not for ink painters: a pen line is
        about a pixel wide, and drawn at half size it cannot be thinner than half a pixel
        there, so hatching came out twice as dark as it is, every decision judged it against
        the wrong picture, and the carried pen-and-ink painting faded to paper (stale share
        0.80 on the occlusion clip against 0.15 with the lines rasterized at full size and
        reduced; per-frame 0.12).  Drawn at half size with their exact widths (half a pixel,
        as paint-over's line art is), the judgement at the 2 px of these maps was too noisy:
        stale share after the occlusion 0.23 against 0.18 (bar 0.18), carphone 0.33 against
        0.31 (bar 0.32)."""
        from ..strokes.render import Raster, rasterize

        if self.ink:
            r = rasterize(s, brush_texture=False, alpha=True)
            return Raster(_half_image(r.image), _half_image(r.alpha), None)
        return flat_half_raster(s)

    def advance(self, frame, motion, rng, seed) -> None:
        from .motion import warp

        self._blurs = {}
        # with occlusion_frames, occluded where most of the stroke is, not only its anchor
        # (paint-over's rule)
        grace = self.occlusion_frames > 0
        s, xy, vis = carry_strokes(self.base, motion, seen=grace)
        if grace:
            vis = vis >= _VISIBLE_SHARE
        h, w = self.shape
        inside = (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
        cols = self.cols
        # occluded: the anchor's content fails the flow's forward-backward check (a real
        # occluder, or -- far more often on fast motion -- the flow failing there); with
        # occlusion_frames such a stroke is carried and drawn on, with the colour it had,
        # and retired only after that many occluded frames in a row (or by the fidelity
        # tests, when it does not depict the frame: carried onto an occluder, torn)
        occluded = ~vis & inside
        cols["occluded"] = np.where(occluded, cols["occluded"] + 1, 0)
        before = self.base.color
        self.base = s
        self._recolor(frame, xy, smooth=True)  # the colour follows the frame under the stroke
        if self.occlusion_frames > 0 and occluded.any():
            self.base = self.base.replace(color=np.where(occluded[:, None], before,
                                                         self.base.color))
        gone = occluded & (cols["occluded"] > self.occlusion_frames)
        dying = gone | ~inside | self._retired(frame)  # occluded, or no longer depicting it
        course = self._courses_of(self.base)
        for row, g in enumerate(self.layers["group"].tolist()):
            sel = np.flatnonzero((cols["group"] == g) & (cols["fade"] < 0) & ~dying)
            d = self.options.min_distance * self.layers["spacing"][row]
            for part in _by_course(sel, course):
                dying[part[~thin_out(xy[part], d, rng)]] = True
        # Where the carried painting shows the frame worse than it did when it was painted
        # (its error map, carried by the flow like the strokes) and a fresh painting of this
        # frame shows it better -- detail of content that was occluded, hatching that piled
        # up -- the carried strokes are replaced by the fresh ones.  Where coverage fell
        # (holes, retired strokes) and where content appeared, fresh strokes are added.
        # Judging against the painting's own past keeps a static shot static: a fresh
        # painting is always different, never better where nothing changed.
        # (the maps on the half-size grid: they are low-passed, and it costs a quarter)
        alive = (cols["fade"] < 0) & ~dying
        now = self._raster(self.base.select(alive))
        half = _half_image(frame)
        err_now = error_map(half, now.image, sigma=0.5 * _SIGMA)
        back = np.ascontiguousarray(motion.backward[::2, ::2] * np.float32(0.5))
        valid = motion.valid[::2, ::2]
        err_then = warp(self.err_ref, back)
        margin = self.options.stale_threshold
        worse = (err_now - err_then > margin) & valid
        holes = self._thinner(now.alpha, warp(self.alpha_ref, back))
        # what an earlier frame could not repaint within its budget, carried by the flow
        pending = warp(self.pending.astype(np.float32), back) > 0.5
        # stale paint a fresh painting showed no better rests a few frames (see Cost)
        resting = warp(self.resting, back, interpolation="nearest")
        worse &= resting <= 0
        # the fresh painting is made only around what needs it, most needed first, and no
        # more than the budget's share of the frame (painting costs its area; a pan needs a
        # strip at a border)
        appeared = _appeared(valid)
        # (stale paint: its specks left out, see the module's Cost)
        urgent = appeared | holes | pending
        fresh, err_fresh, painted = self._fresh(frame, seed, urgent | without_specks(worse),
                                                urgent)
        replace = worse & (err_now - err_fresh > margin)
        dying |= alive & (share_on(self.base, _full_size(replace, self.shape)) > 0.25)
        drop = age_and_fade(cols, dying, self.fade_frames) | ~inside
        keep = ~drop
        self.base, xy, self.cols = self.base.select(keep), xy[keep], take_columns(cols, keep)
        due = appeared | holes | pending
        need = (due & painted) | replace
        # a stale place not painted stays worse than its reference and comes back by itself;
        # appeared content and holes are remembered
        self.pending = due & ~painted
        # stale paint a fresh painting shows no better rests (see the module's Cost)
        rest = 0 if self.ink else _REST
        self.resting = np.where(worse & painted & ~replace, np.float32(rest),
                                np.maximum(resting - 1, 0)).astype(np.float32)
        self.err_ref = np.where(need, np.minimum(err_fresh, err_now),
                                np.minimum(err_then, err_now)).astype(np.float32)
        self.alpha_ref = now.alpha
        if need.any():
            self._births(frame, rng, fresh, _full_size(need, self.shape), xy,
                         self.cols["fade"] < 0)
        self._prune()
        self.gaps = None if self.ink else self._gap_dabs(frame, now.alpha)

    def _gap_dabs(self, frame, alpha: np.ndarray) -> StrokeSet | None:
        """:func:`~._stroke_video.gap_dabs` of the carried painting (*alpha*: the living
        strokes' coverage on the half-size grid), with the frame low-passed by ``_SIGMA``.
        A stroke fading in or out shows what is under it too (``hays-essa``): those fading
        in, and those that began to fade out after *alpha* was made (the others are not in
        it: where they lie alone, the cells are bare already), fade over the frame's colour,
        not over the bare canvas.  The fidelity table of BENCHMARKS.md gained with them: on
        carphone the carried Haeberli painting's stale share fell from 0.038 to 0.011
        (per-frame 0.021), the occlusion clip's Hertzmann warping error under ``hays-essa``
        from 0.24 to 0.11 of per-frame's."""
        fading = None
        if self.fade_frames > 1:
            c = self.cols
            fading = ((c["fade"] < 0) & (c["age"] + 1 < self.fade_frames)) | \
                (c["fade"] == self.fade_frames - 1)
        return gap_dabs(self.base, alpha, lambda xy: self._blurred(frame, _SIGMA, xy), fading)

    def _prune(self) -> None:
        """Strokes covered twice over everywhere by later ones show nowhere: dropped
        (paint-over's depth peeling, :func:`~.paint_over.hidden_strokes`, on the half-size
        canvas), whenever the set has grown by half since the last time (and on the
        first frame), so the set stays about a fresh painting's size and the render does not
        pay for buried paint.  The frame is the render of what is kept: nothing pops.  Not
        for ink painters: their lines cross, and peeled on the half-size canvas (lines two
        pixels wide there) hatching loses lines it shows (stale share on Big Buck Bunny 0.58
        per-frame, 0.91 with pruning, 0.77 without)."""
        from .paint_over import hidden_strokes

        if self.ink or len(self.base) <= _PRUNE_GROWTH * self.pruned:
            return
        keep = ~hidden_strokes(half_size(self.base), depth=_KEEP_DEPTH)
        if not keep.all():
            self.base, self.cols = self.base.select(keep), take_columns(self.cols, keep)
        self.pruned = len(self.base)

    def _fresh(self, frame, seed, where: np.ndarray, urgent: np.ndarray):
        """A fresh painting of the frame around *where* (on the half-size grid;
        :func:`~._stroke_video.paint_boxes`: boxes around its blobs, grown by twice the
        largest brush, merged, the largest blobs first up to ``repaint_budget`` of the
        frame's area; *urgent* places first: holes, appeared content, what waits), its
        error map there (infinite elsewhere) and the mask of the boxes painted, both on the
        half-size grid: ``(StrokeSet on the full canvas, (h, w), (h, w))``."""
        h, w = self.shape
        err = np.full((h, w), np.inf, np.float32)
        painted = np.zeros((h, w), bool)
        grow = int(2 * 2.0 ** max(self.layers["group"].max(initial=0), 0)) + 4
        boxes = [(2 * y0, 2 * x0, min(2 * y1, h), min(2 * x1, w)) for y0, x0, y1, x1 in
                 paint_boxes(where, -(-grow // 2), budget=self.options.repaint_budget,
                             urgent=urgent)]
        for y0, x0, y1, x1 in boxes:
            painted[y0:y1, x0:x1] = True
        if not boxes:
            return None, err[::2, ::2], painted[::2, ::2]
        halves = _halves(boxes, (h, w)) if self.technique.paints_beside else None
        if halves is None:
            parts = [self._paint_boxes(frame, seed, boxes)]
        else:  # two halves at once, one on a thread beside (see the module's Cost)
            import functools

            from ._pipeline import serially_beside

            other = serially_beside(functools.partial(self._paint_boxes, frame, seed,
                                                      halves[1]))
            parts = [self._paint_boxes(frame, seed, halves[0]), other.result()]
        found = []
        for strokes, crops in parts:
            for (y0, x0, y1, x1), crop in crops:
                err[y0:y1, x0:x1] = crop
            if strokes is not None and len(strokes):
                found.append(strokes.replace(id=strokes.id + sum(len(f) for f in found)))
        fresh = None if not found else found[0] if len(found) == 1 else \
            StrokeSet.concatenate(found)
        return fresh, err[::2, ::2], painted[::2, ::2]

    def _paint_boxes(self, frame, seed, boxes):
        """A fresh painting of *boxes* of the frame in one call, packed side by side
        (:mod:`._mosaic`: a painter's setup is paid once, not once a box): its strokes on
        the full canvas (or None) and its error map in each box, ``(strokes, [(box, error
        crop)])``.  It reads nothing that changes while it runs: it may run on a thread
        beside (:meth:`_fresh`)."""
        h, w = self.shape
        img, places = boxes_picture(frame, boxes, MOSAIC_PAD)
        s, canvas = self._paint(img, seed, flat=True)
        if not len(s):
            return None, []
        if canvas is None:
            canvas = _full_image(self._raster(s).image, img.shape[:2])
        e = error_map(img, canvas, sigma=_SIGMA)
        crops = [((y0, x0, y1, x1), e[r:r + y1 - y0, c:c + x1 - x0])
                 for (y0, x0, y1, x1), (r, c) in zip(boxes, places)]
        fresh = unpack_strokes_to_boxes(s, boxes, places, (h, w))
        return (fresh if len(fresh) else None), crops

    def _births(self, frame, rng, fresh, need, xy, alive) -> None:
        """Strokes of the *fresh* painting anchored in (within their radius of) *need* and
        with no living stroke of their layer nearby join the painting; with ``line_births``,
        ink lines also where a quarter of their control points lie on *need* (a line about a
        pixel wide: its anchor alone on the place is a point test, and the lines killed
        there, by the same quarter, left a repainted place too light)."""
        if fresh is None or not len(fresh):
            return
        fxy = anchors(fresh)
        cand = anchored_near(fresh, need)
        if self.line_births and self.ink:  # a line, not only its middle, on what needs it
            cand |= share_on(fresh, need) > _LINE_SHARE
        fgroup = self._groups(fresh.radius)
        course, fcourse = self._courses_of(self.base), self._courses_of(fresh)
        order = np.zeros(len(fresh))
        for g in np.unique(fgroup[cand]).tolist():
            sel = np.flatnonzero(cand & (fgroup == g))
            row = self._layer(g, fxy[fgroup == g], fresh.order[fgroup == g])
            mine = alive & (self.cols["group"] == g)
            if mine.any():
                d = self.options.min_distance * self.layers["spacing"][row]
                for part in _by_course(sel, fcourse):
                    near = mine if course is None else mine & (course == fcourse[part[0]])
                    cand[part[near_points(xy[near], fxy[part], d)]] = False
            sel = sel[cand[sel]]
            order[sel] = fresh_keys(rng, len(sel), self.layers["lo"][row],
                                    self.layers["hi"][row])
        idx = np.flatnonzero(cand)
        if not len(idx):
            return
        born = fresh.select(idx)
        m = len(idx)
        born = born.replace(id=self.next_id + np.arange(m), order=order[idx])
        self.next_id += m
        self.base = StrokeSet.concatenate([self.base, born])
        new = {"offset": born.color - self._samples(frame, fxy[idx], fgroup[idx]),
               "group": fgroup[idx], "age": np.zeros(m, np.int64),
               "fade": np.full(m, -1, np.int64), "err0": self._errors(frame, born, fgroup[idx]),
               "extent0": self._extent(born), "occluded": np.zeros(m, np.int64)}
        self.cols = join_columns(self.cols, new)

    def current(self) -> StrokeSet:
        f = fade_factor(self.cols["age"], self.cols["fade"], self.fade_frames)
        s = self.base.replace(opacity=self.base.opacity * f)
        return s if self.gaps is None else StrokeSet.concatenate([self.gaps, s])

    def centres(self):
        alive = self.cols["fade"] < 0
        return self.base.id[alive], anchors(self.base)[alive]

    def render_job(self, frame, seed):
        """The frame's render as a call (see :class:`~._stroke_video.StrokeVideo`)."""
        import functools

        return functools.partial(render_technique, self.technique, self.params,
                                 self.current(), frame, seed)

    def pack(self) -> dict[str, Any]:
        return {"strokes": pack_strokes(self.base), "cols": dict(self.cols), "ink": self.ink,
                "err_ref": self.err_ref, "alpha_ref": self.alpha_ref,
                "layers": dict(self.layers), "next_id": self.next_id,
                "pending": self.pending, "pruned": self.pruned, "resting": self.resting}

    def unpack(self, d) -> None:
        self.base = unpack_strokes(d["strokes"])
        self.shape = self.base.shape
        self.cols = {k: np.array(v) for k, v in d["cols"].items()}
        self.layers = {k: np.array(v) for k, v in d["layers"].items()}
        self.next_id, self.ink = int(d["next_id"]), bool(d["ink"])
        self.err_ref, self.alpha_ref = np.array(d["err_ref"]), np.array(d["alpha_ref"])
        self.pending, self.pruned = np.array(d["pending"], bool), int(d["pruned"])
        self.resting = np.array(d.get("resting", np.zeros(self.pending.shape)), np.float32)
        self.gaps = None  # made by the next advance, before its frame is rendered


_SPLIT_SHARE = 0.05  # a fresh painting of less than this share of the frame: in one call


def _courses(strokes: StrokeSet) -> np.ndarray:
    """``(n,)`` int: the quarter of the half-turn (0-3, 45 degrees each) in which the chord
    of each stroke (its first control point to its last) lies.  Pen and ink cross-hatches
    (a second direction at 80 degrees, a third between them): its lines of one direction
    are spaced evenly, but lines of different directions cross, their middles as close as
    the painter puts them.  Thinned out by distance alone, a carried painting lost the
    crossing lines wherever two directions overlap, at its very first frame (the dark tones
    went lighter: stale share at a shot's start 0.20 against per-frame's 0.12 on the
    occlusion clip, 0.23 against 0.10 after its cut) and the births refused them after."""
    p = strokes.points.astype(np.float64)
    a, b = p[strokes.offsets[:-1]], p[strokes.offsets[1:] - 1]
    angle = np.mod(np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0]), np.pi)
    return np.minimum((angle * (_COURSES / np.pi)).astype(np.int64), _COURSES - 1)


def _by_course(sel: np.ndarray, course) -> list[np.ndarray]:
    """*sel* (indices) split by *course* (None: not split)."""
    if course is None or not len(sel):
        return [sel]
    c = course[sel]
    return [sel[c == k] for k in np.unique(c).tolist()]


def _halves(boxes, shape):
    """The *boxes* of a fresh painting of a frame of *shape* in two groups of about the same
    area (the largest first, each to the group with less), to paint at once on two threads;
    None for one box, or for boxes under ``_SPLIT_SHARE`` of the frame (not worth a
    thread).  Boxes are not cut: cut in two (the largest, where it was most of the area),
    the two paintings left a seam in hatching, lines placed evenly on each side and
    unevenly across it (the occlusion clip's carried pen-and-ink stale share 0.176 -> 0.197
    under ``hays-essa``, bar 0.183; whole, 0.180)."""
    area = [(b[2] - b[0]) * (b[3] - b[1]) for b in boxes]
    if len(boxes) < 2 or sum(area) < _SPLIT_SHARE * shape[0] * shape[1]:
        return None
    groups, load = ([], []), [0, 0]
    for i in sorted(range(len(boxes)), key=lambda i: (-area[i], i)):
        k = int(load[1] < load[0])
        groups[k].append(boxes[i])
        load[k] += area[i]
    return groups


def _appeared(valid: np.ndarray) -> np.ndarray:
    """Content that appeared (the motion's invalid pixels, on the half-size grid), less what a
    3 x 3 opening removes: specks and the strips a pixel or two wide that come in across a
    border each frame of a slow pan are no place for a fresh painting (the carried strokes'
    paint reaches over them; once they are bare, they are holes and painted as such), and
    painted for their own sake they cost a box each, grown by twice the largest brush (a
    third to all of the frame painted every frame for 2-5 % of invalid pixels, Big Buck
    Bunny at 640 x 272).  For ink painters too: under ``hays-essa`` their specks' births
    kept the carried hatching's tone a little better (the occlusion clip's stale share 0.15
    with them, 0.18 without, bar 0.18, when the fresh hatching covered the whole frame), but
    the specks of a pan all over the frame cost a fresh hatching of all of it every frame,
    1.7 times per-frame painting's cost; with the fresh hatching made in boxes and the
    specks opened, 0.18 (carphone 0.28, bar 0.32).  Under ``litwinowicz`` (``line_births``),
    whose lines join where a quarter of them lies on what needs paint, the specks of a pan
    whose flow fails (30-45 % of the occlusion clip's frames) piled lines up: opened, the
    stale share after the occlusion is 0.16-0.17 over three seeds (0.17-0.19 without), the
    warping error 0.32 of per-frame's."""
    import cv2

    return cv2.morphologyEx((~valid).astype(np.uint8), cv2.MORPH_OPEN,
                            np.ones((3, 3), np.uint8)).astype(bool)


def _half_image(img: np.ndarray) -> np.ndarray:
    """*img* on the half-size grid (``ceil(h / 2) x ceil(w / 2)``, area average)."""
    import cv2

    h, w = img.shape[:2]
    return cv2.resize(img, ((w + 1) // 2, (h + 1) // 2), interpolation=cv2.INTER_AREA)


def _full_image(img: np.ndarray, shape) -> np.ndarray:
    """A half-size image enlarged (bilinear) to *shape*."""
    import cv2

    return cv2.resize(img, (shape[1], shape[0]), interpolation=cv2.INTER_LINEAR)


def _full_size(mask: np.ndarray, shape) -> np.ndarray:
    """A mask on the half-size grid enlarged (nearest: each cell to its 2 x 2 pixels)."""
    return mask.repeat(2, axis=0).repeat(2, axis=1)[:shape[0], :shape[1]]


def _fast_blur(frame: np.ndarray, sigma: float) -> tuple[np.ndarray, float, float]:
    """:func:`~._stroke_video.underpainting` (the frame blurred by *sigma*, replicated
    borders, clipped) for sampling at points (:func:`_sample_blur`): made at a half or a
    quarter of the resolution for sigma from 2 or 4 px and sampled there, bilinearly; the
    area reduction and the interpolation blur too, so the blur at the small size is what makes
    the variances add up to sigma squared.  The samples differ from the full-size blur's by a
    few thousandths; it costs a tenth (and the enlargement to full size, which cost as much
    again, is not made).  Returns the image and its scale in x and y (1 at full size)."""
    import cv2

    if sigma < 2.0:
        return underpainting(frame, sigma), 1.0, 1.0
    k = 2 if sigma < 4.0 else 4
    h, w = frame.shape[:2]
    sw, sh = -(-w // k), -(-h // k)
    small = cv2.resize(frame, (sw, sh), interpolation=cv2.INTER_AREA)
    # variances in full-size pixels: box of k (area), triangle of 2k (bilinear interpolation)
    rest = max(sigma * sigma - (k * k - 1) / 12.0 - k * k / 6.0, 0.25 * k * k)
    small = cv2.GaussianBlur(small, (0, 0), np.sqrt(rest) / k, borderType=cv2.BORDER_REPLICATE)
    return np.clip(small, 0.0, 1.0), sw / w, sh / h


def _sample_blur(blur, xy) -> np.ndarray:
    """Bilinear colours ``(n, 3)`` of a :func:`_fast_blur` at full-size points *xy*."""
    img, sx, sy = blur
    if sx == 1.0 and sy == 1.0:
        return sample_colors(img, xy)
    # the points as stored (float32), as sample_colors takes them at full size: a carried
    # anchor and the same anchor computed anew must sample the same colour
    xy = np.asarray(xy, np.float32).reshape(-1, 2).astype(np.float64)
    return sample_colors(img, (xy + 0.5) * (sx, sy) - 0.5)
