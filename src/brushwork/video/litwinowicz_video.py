"""Litwinowicz (1997): impressionist strokes carried through video by the optical flow.

Temporal method ``litwinowicz`` (stroke techniques).  For the ``litwinowicz`` painter, the
paper's bookkeeping, on every frame of a shot:

1. the stroke *centres* of the previous frame move by the forward flow (``Motion.move_points``);
   a centre whose content became occluded or that left the frame dies;
2. **death**: centres closer than ``min_distance`` (times the painter's ``spacing``) to another
   one die, tested in random order;
3. **birth**: the Delaunay triangulation of the centres and the four frame corners; every
   triangle larger than ``max_area`` (times ``spacing^2``) gets a new centre at its centroid
   (repeated ``birth_passes`` times, none closer than ``min_distance`` to another); a new
   stroke draws its length, radius, angle and colour perturbations like the painter's and is
   inserted at a random place in the painting order;
4. every stroke is grown again from its centre on the new frame (orientation field and edge
   clipping of the new frame: clipping is re-evaluated per frame) and takes its colour from the
   new frame with its own, fixed perturbations.

The first frame of a shot is seeded as the painter seeds a picture (a jittered grid in random
order), followed by the same death and birth, so that a still shot stays still.

Other stroke techniques are carried generically (:class:`~._carried.CarriedPopulation`):
their own strokes, painted on the shot's first frame, move control point by control point,
and new ones come from a fresh painting of the frame where content appears.  A stroke whose
content the flow marks occluded at more than half of its control points is not retired at
once: it is carried and drawn on, with the colour it had, for up to ``occlusion_frames``
frames in a row, and retired if it is still occluded after that (or earlier by the fidelity
tests, when it no longer depicts the frame).  The paper's bookkeeping kills strokes only
where they crowd; the occlusion mask of the flow's forward-backward check is noisy: on the
benchmark's occlusion clip (bikes behind a sliding photo, 192 x 144) it marks 30-45 % of
the frame while the camera pans, before the occluder has even entered, and strokes retired
there at once, a Hertzmann stroke up to 16 radii long, popped out and back in (warping
error 0.38 of per-frame painting's, bar 1/3; 0.29 now).  Hatching lines (ink painters) are
born where a quarter of their control points lie on what needs paint, not only where their
middle does (a line is thin, so the anchor test alone left the hatching of a repainted
place too light, and lines churned), and not on the specks of appeared content (warping
error 0.45 of per-frame's, now 0.32; stale share after the occlusion 0.19, now 0.16,
per-frame 0.12, bar 0.18).

Notes
-----
Deviations: the paper has no occlusion test (a stroke occluded beyond ``occlusion_frames``
is retired, and the generic painters' line births: ours, see above); the painter fills the
gaps a jittered grid leaves with dabs painted first; on video those dabs, placed by a raster
scan of the holes, would jump from frame to frame, so the strokes are painted instead over
the frame blurred by the spacing (``underpaint``; the paper's 2-pixel grid needs neither).
Delaunay triangulation by OpenCV (see :mod:`._stroke_video`).
The paper's frame-to-frame colour is sampled anew, as here.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from ..params import param
from ..references import cite
from ..strokes.curves import CURVES
from ..strokes.litwinowicz import (LitwinowiczParams, edge_gradients, grow_strokes,
                                   seed_grid, stroke_colors, stroke_directions, stroke_fields)
from ..strokes.model import StrokeSet
from ._carried import CarriedPopulation
from ._paint_over_strokes import move_points
from ._stroke_video import (StrokeMotionParams, StrokeVideo, age_and_fade, fade_factor, fill_in,
                            fresh_keys, half_size, join_columns, take_columns, thin_out,
                            underpainting)
from .temporal import register_temporal

__all__ = ["LitwinowiczVideo", "LitwinowiczVideoParams", "GrownPopulation"]

_LAYER_KEYS = 1.0e7  # painting-order keys of layer l lie in [l * 1e7, l * 1e7 + n)


class LitwinowiczVideoParams(StrokeMotionParams):
    """Parameters of Litwinowicz's stroke video bookkeeping."""

    occlusion_frames: int = param(
        3, "Painters carried generically (all but litwinowicz's own): a stroke the flow "
        "marks occluded (forward-backward check) at more than half of its control points is "
        "carried and drawn on with the colour it had for up to this many frames in a row "
        "before it is retired (0: at once); one that does not depict the frame meanwhile is "
        "retired by the fidelity tests.", ge=0, le=100, unit="frames")


class GrownPopulation:
    """Litwinowicz's strokes as attributes (centre, length, radius, perturbations), grown anew
    from their centres on every frame.

    Parameters
    ----------
    params : LitwinowiczParams
    options : StrokeMotionParams
    scales : sequence of float
        One layer per scale, painted in this order (spacing, length and radius times it).
    fade_frames : int
        Opacity ramps of births and deaths (Hays & Essa); 0 for none.
    """

    deferrable = True  # its render (the project's own) may run beside: render_job

    def __init__(self, params: LitwinowiczParams, options: StrokeMotionParams, scales=(1.0,),
                 fade_frames: int = 0, color_smoothing: float = 0.0):
        self.p, self.options = params, options
        self.scales = tuple(float(s) for s in scales)
        self.fade_frames = int(fade_frames)
        self.color_smoothing = float(color_smoothing)
        self.shape = None
        self.cur = None
        self._under = None  # the underpainting of the frame being advanced, made beside

    # -- hooks of Hays & Essa
    #: whether :meth:`allowed` reads the fields' edge magnitude (and nothing else of them)
    allowed_reads_magnitude = False

    def allowed(self, layer: int, fields, xy, living: bool = False) -> np.ndarray:
        """Where a stroke of *layer* may be born (or, *living*, go on living): everywhere.
        *fields* holds the frame's edge magnitude at least (:attr:`allowed_reads_magnitude`)."""
        return np.ones(len(xy), bool)

    def geometry(self, fields, cols, fresh) -> tuple[np.ndarray, np.ndarray]:
        """Control points and offsets of the strokes of *cols* on this frame (painter's growth);
        *fresh* marks strokes born on this frame."""
        x, y = cols["x"].astype(np.float64), cols["y"].astype(np.float64)
        dx, dy = stroke_directions(fields, x, y, cols["turn"])
        return grow_strokes(self.p, fields, x, y, dx, dy, cols["turn"], cols["half"])

    def extra_columns(self, m: int) -> dict[str, np.ndarray]:
        """Columns a subclass keeps per stroke (new strokes' initial values)."""
        return {}

    # -- attributes
    def _spacing(self, layer: int) -> float:
        return self.p.spacing * self.scales[layer]

    def _draw(self, rng, xy, layer: int, order) -> dict[str, np.ndarray]:
        p, f, m = self.p, self.scales[layer], len(xy)
        u = rng.uniform(0.0, 1.0, m)
        cols = {"x": xy[:, 0].astype(np.float32), "y": xy[:, 1].astype(np.float32),
                "half": 0.5 * f * (p.length_min + (p.length_max - p.length_min) * u),
                "radius": f * rng.uniform(p.radius_min, p.radius_max, m),
                "turn": np.radians(rng.uniform(-p.angle_jitter, p.angle_jitter, m)),
                "dcol": rng.uniform(-p.color_jitter, p.color_jitter, (m, 3)),
                "dint": rng.uniform(1.0 - p.intensity_jitter, 1.0 + p.intensity_jitter, m),
                "order": np.asarray(order, np.float64), "id": self.next_id + np.arange(m),
                "layer": np.full(m, layer, np.int64), "age": np.zeros(m, np.int64),
                "fade": np.full(m, -1, np.int64)}
        self.next_id += m
        cols.update(self.extra_columns(m))
        return cols

    def _births(self, rng, fields, xy, layer: int, passes: int) -> np.ndarray:
        o, sp = self.options, self._spacing(layer)
        return fill_in(xy, self.shape, o.max_area * sp * sp, o.min_distance * sp, rng,
                       passes=passes, accept=lambda c: self.allowed(layer, fields, c))

    # -- the population protocol
    def start(self, frame, rng, seed) -> None:
        self.shape = frame.shape[:2]
        self.next_id = 0
        fields = stroke_fields(frame, self.p)
        parts, self.ranges = [], np.zeros((len(self.scales), 2))
        for layer in range(len(self.scales)):
            sp = self._spacing(layer)
            xy = np.stack(seed_grid(self.shape, sp, self.p.jitter, rng), axis=1)
            xy = xy.astype(np.float32).astype(np.float64)
            h, w = self.shape  # a jittered grid may reach past the last pixel: such a centre
            xy = xy[(xy[:, 0] <= w - 1) & (xy[:, 1] <= h - 1) & (xy >= 0).all(axis=1)]  # dies
            xy = xy[self.allowed(layer, fields, xy)]
            xy = xy[thin_out(xy, self.options.min_distance * sp, rng)]
            xy = np.concatenate([xy, self._births(rng, fields, xy, layer, 1000)])
            lo = layer * _LAYER_KEYS
            self.ranges[layer] = lo, lo + max(len(xy) - 1, 0)
            parts.append(self._draw(rng, xy, layer, lo + rng.permutation(len(xy))))
        self.cols = parts[0]
        for part in parts[1:]:
            self.cols = join_columns(self.cols, part)
        self.cols["age"][:] = max(self.fade_frames, 1)
        self._paint(frame, fields, np.ones(len(self.cols["x"]), bool))

    def advance(self, frame, motion, rng, seed) -> None:
        cols = self.cols
        h, w = self.shape
        # (the flow sampled by OpenCV's remap: several times faster on a painting's centres)
        xy, vis = move_points(motion, np.stack([cols["x"], cols["y"]], axis=1))
        cols["x"], cols["y"] = xy[:, 0], xy[:, 1]
        inside = (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
        xy = xy.astype(np.float64)
        # The births and deaths read the centres and at most the edge magnitude (Hays &
        # Essa's strong-edge layers): the rest of the new frame's fields (the orientation
        # fill) is made on another core meanwhile, with the canvas of the render
        # (:func:`_beside`); the randomness is drawn here only.
        grads = edge_gradients(frame, self.p) if self.allowed_reads_magnitude else None
        beside = _beside(frame, self.p, self._under_sigma(), grads)
        fields = stroke_fields(frame, self.p, gradients=grads) if beside is None else \
            None if grads is None else SimpleNamespace(magnitude=grads[2])
        dying = ~vis
        living = vis & (cols["fade"] < 0)
        for layer in range(len(self.scales)):
            sel = np.flatnonzero(living & (cols["layer"] == layer))
            dying[sel[~self.allowed(layer, fields, xy[sel], living=True)]] = True
            sel = sel[~dying[sel]]
            dying[sel[~thin_out(xy[sel], self.options.min_distance * self._spacing(layer), rng)]] = True
        keep = ~(age_and_fade(cols, dying, self.fade_frames) | ~inside)
        self.cols, xy = take_columns(cols, keep), xy[keep]
        n = len(xy)
        for layer in range(len(self.scales)):
            alive = (self.cols["layer"] == layer) & (self.cols["fade"] < 0)
            new = self._births(rng, fields, xy[alive], layer, self.options.birth_passes)
            if len(new):
                keys = fresh_keys(rng, len(new), *self.ranges[layer])
                self.cols = join_columns(self.cols, self._draw(rng, new, layer, keys))
                xy = np.concatenate([xy, new])
        if beside is not None:
            fields, self._under = beside.result()
        self._paint(frame, fields, np.arange(len(xy)) >= n)

    def _under_sigma(self):
        """The blur of the canvas the strokes are painted on (None: the frame's mean)."""
        return self.p.spacing if self.options.underpaint else None

    def _paint(self, frame, fields, fresh) -> None:
        c = self.cols
        points, offsets = self.geometry(fields, c, fresh)
        x, y = c["x"].astype(np.float64), c["y"].astype(np.float64)
        color = stroke_colors(fields, x, y, c["dcol"], c["dint"])
        if "rgb" in c:  # low-passed over time; a new stroke starts on its own colour
            k = np.float32(1.0 - self.color_smoothing)
            color = np.where(fresh[:, None], color, c["rgb"] + k * (color - c["rgb"]))
            c["rgb"] = color = color.astype(np.float32)
        opacity = self.p.opacity * fade_factor(c["age"], c["fade"], self.fade_frames)
        curved = self.p.curved and type(self).geometry is GrownPopulation.geometry
        curve = CURVES.index("catmull-rom" if curved else "polyline")
        self.cur = StrokeSet(points, offsets, c["radius"], color, opacity, shape=self.shape,
                             order=c["order"], id=c["id"], curve=curve,
                             meta={"technique": "litwinowicz"})

    def render_job(self, frame, seed):
        """The frame's render as a call (see :class:`~._stroke_video.StrokeVideo`)."""
        import functools

        made, self._under = self._under, None  # (made beside the births, for this frame)
        sigma = self._under_sigma()
        settled = None
        if self.fade_frames > 0:
            c = self.cols
            keep = (c["layer"] == 0) & (c["fade"] < 0) & (c["age"] >= self.fade_frames)
            if keep.any():
                settled = self.cur.select(np.flatnonzero(keep))
        return functools.partial(_paint_frame, self.cur, settled, frame, sigma, made, self.p,
                                 seed)

    def current(self) -> StrokeSet:
        return self.cur

    def centres(self):
        alive = self.cols["fade"] < 0
        return self.cols["id"][alive], np.stack([self.cols["x"], self.cols["y"]], 1)[alive]

    def pack(self) -> dict[str, Any]:
        return {"cols": dict(self.cols), "ranges": self.ranges, "next_id": self.next_id,
                "shape": list(self.shape)}

    def unpack(self, d) -> None:
        self.cols = {k: np.array(v) for k, v in d["cols"].items()}
        self.ranges, self.next_id = np.array(d["ranges"]), int(d["next_id"])
        self.shape = tuple(int(v) for v in d["shape"])


def _paint_frame(strokes, settled, frame, sigma, made, params, seed) -> np.ndarray:
    """The frame of *strokes*: on the frame's mean colour (*sigma* None) or its underpainting
    by *sigma* (*made*, or made here), under a flat base coat of the *settled* strokes, if
    any."""
    from ..strokes.render import rasterize, render_strokes

    canvas = tuple(float(v) for v in frame.reshape(-1, 3).mean(axis=0)) if sigma is None \
        else made if made is not None else underpainting(frame, sigma)
    if settled is not None:
        # Fading strokes fade over paint, not over the blurred underpainting: the settled
        # strokes of the first layer (not fading in or out) are laid first as a flat base
        # coat, so a stroke fading out reveals its neighbours' paint and one fading in
        # appears on it (else every fade washes the frame out towards the blur).
        # The base coat is made on the half-size canvas and enlarged: it shows only
        # through fades and bristle gaps, and costs a quarter.
        import cv2

        h, w = strokes.shape
        small = half_size(settled)
        under = canvas if np.ndim(canvas) < 2 else cv2.resize(
            canvas, small.shape[::-1], interpolation=cv2.INTER_AREA)
        coat = rasterize(small, params, canvas=under, seed=seed, brush_texture=False).image
        canvas = cv2.resize(coat, (w, h), interpolation=cv2.INTER_LINEAR)
    return render_strokes(strokes, params, canvas=canvas, seed=seed)


def _beside(frame, params, sigma, gradients=None):
    """The frame's :func:`~brushwork.strokes.litwinowicz.stroke_fields` (from its
    *gradients*, if made) and its :func:`~._stroke_video.underpainting` by *sigma* (None:
    none), started beside (:func:`~._pipeline.beside`: None where the stages run in turn).
    Litwinowicz's births (a Delaunay triangulation of 19 000 centres at 640 x 272) and
    deaths took 25 ms a frame and the fields 17, one after the other, with a core to spare.
    The births and deaths are serial kernels and NumPy: no parallel kernel meanwhile."""
    from ._pipeline import beside

    def both():
        under = None if sigma is None else underpainting(frame, sigma)
        return stroke_fields(frame, params, gradients=gradients), under

    return beside(both)


@register_temporal("litwinowicz", params=LitwinowiczVideoParams, kinds=("strokes",), rank=20,
                   references=cite("litwinowicz1997"))
class LitwinowiczVideo(StrokeVideo):
    """Strokes carried by the optical flow, with death and birth by Delaunay triangulation
    (Litwinowicz 1997)."""

    def _population(self):
        if isinstance(self.params, LitwinowiczParams):
            return GrownPopulation(self.params, self.options)
        return CarriedPopulation(self.technique, self.params, self.options,
                                 occlusion_frames=self.options.occlusion_frames,
                                 line_births=True)
