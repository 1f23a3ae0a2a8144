"""The generic way any stroke technique goes through a video (used by the ``litwinowicz`` and
``hays-essa`` temporal methods for painters without their own video growth: Hertzmann,
Haeberli, moments, relaxation, pen and ink).

The first frame of a shot is painted by the technique; every stroke's control points are then
carried by the flow and its colour resampled from the frame; strokes that became occluded, left
the frame or crowd their layer die; new strokes come from fresh paintings of the frame where
content appeared or a hole opened (see :mod:`._stroke_video`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ..image import check_image, to_rgb
from ..strokes.model import StrokeSet
from ._stroke_video import (StrokeMotionParams, age_and_fade, anchors, carry_strokes, fade_factor,
                            fresh_keys, join_columns, median_spacing, pack_strokes, sample_colors,
                            take_columns, thin_out, underpainting, unpack_strokes)

__all__ = ["CarriedPopulation"]


class CarriedPopulation:
    """The generic strategy for any stroke technique (see the module): the technique's own
    strokes carried by the flow, recoloured, thinned out and renewed from fresh paintings."""

    def __init__(self, technique, params, options: StrokeMotionParams, fade_frames: int = 0):
        self.technique, self.params, self.options = technique, params, options
        self.fade_frames = int(fade_frames)
        self.base = None
        self.shape = None

    def _paint(self, frame, seed) -> StrokeSet:
        s = self.technique.paint(frame, self.params, seed=seed)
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

    def start(self, frame, rng, seed) -> None:
        s = self._paint(frame, seed)
        self.shape = s.shape
        xy = anchors(s)
        group = self._groups(s.radius)
        self.layers = {"group": np.zeros(0, np.int64), "spacing": np.zeros(0),
                       "lo": np.zeros(0), "hi": np.zeros(0)}
        keep = np.ones(len(s), bool)
        for g in np.unique(group).tolist():
            sel = np.flatnonzero(group == g)
            row = self._layer(g, xy[sel], s.order[sel])
            d = self.options.min_distance * self.layers["spacing"][row]
            keep[sel] = thin_out(xy[sel], d, rng)
        s, xy, group = s.select(keep), xy[keep], group[keep]
        n = len(s)
        self.base = s
        self.cols = {"offset": s.color - self._samples(frame, xy, group), "group": group,
                     "age": np.full(n, max(self.fade_frames, 1), np.int64),
                     "fade": np.full(n, -1, np.int64)}
        self.next_id = int(s.id.max(initial=-1)) + 1
        self._recolor(frame, xy)

    @staticmethod
    def _samples(frame, xy, group) -> np.ndarray:
        """Colours of the frame at *xy*, blurred by each stroke's brush radius (its layer's
        octave): a stroke's colour does not hinge on the pixel under its anchor."""
        out = np.empty((len(xy), 3), np.float32)
        for g in np.unique(group).tolist():
            sel = group == g
            out[sel] = sample_colors(underpainting(frame, 2.0 ** g), xy[sel])
        return out

    def _recolor(self, frame, xy) -> None:
        c = self._samples(frame, xy, self.cols["group"]) + self.cols["offset"]
        self.base = self.base.replace(color=np.clip(c, 0.0, 1.0))
        self.alpha = self._coverage(self.base.select(self.cols["fade"] < 0))

    def _coverage(self, s: StrokeSet) -> np.ndarray:
        from ..strokes.render import rasterize

        return rasterize(s, brush_texture=False, alpha=True).alpha

    def advance(self, frame, motion, rng, seed) -> None:
        from .motion import warp

        s, xy, vis = carry_strokes(self.base, motion)
        h, w = self.shape
        inside = (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
        cols = self.cols
        dying = ~vis
        for row, g in enumerate(self.layers["group"].tolist()):
            sel = np.flatnonzero((cols["group"] == g) & (cols["fade"] < 0) & vis)
            d = self.options.min_distance * self.layers["spacing"][row]
            dying[sel[~thin_out(xy[sel], d, rng)]] = True
        drop = age_and_fade(cols, dying, self.fade_frames) | ~inside
        keep = ~drop
        self.base, xy, self.cols = s.select(keep), xy[keep], take_columns(cols, keep)
        alive = self.cols["fade"] < 0
        now = self._coverage(self.base.select(alive))
        before = warp(self.alpha, motion.backward)
        need = ~motion.valid | ((before >= 0.5) & (now < 0.5))
        if need.any():
            self._births(frame, rng, seed, need, xy, alive)
            xy = anchors(self.base)
        self._recolor(frame, xy)

    def _births(self, frame, rng, seed, need, xy, alive) -> None:
        import cv2
        from scipy.spatial import cKDTree

        fresh = self._paint(frame, seed)
        if not len(fresh):
            return
        dist = cv2.distanceTransform((~need).astype(np.uint8), cv2.DIST_L2, 3)
        fxy = anchors(fresh)
        h, w = self.shape
        ix = np.clip(np.rint(fxy[:, 0]).astype(np.intp), 0, w - 1)
        iy = np.clip(np.rint(fxy[:, 1]).astype(np.intp), 0, h - 1)
        cand = dist[iy, ix] <= fresh.radius
        fgroup = self._groups(fresh.radius)
        order = np.zeros(len(fresh))
        for g in np.unique(fgroup[cand]).tolist():
            sel = np.flatnonzero(cand & (fgroup == g))
            row = self._layer(g, fxy[fgroup == g], fresh.order[fgroup == g])
            mine = alive & (self.cols["group"] == g)
            if mine.any():
                near = cKDTree(xy[mine]).query(fxy[sel], k=1)[0]
                cand[sel[near < self.options.min_distance * self.layers["spacing"][row]]] = False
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
        new = {"offset": born.color - self._samples(frame, fxy[idx], fgroup[idx]), "group": fgroup[idx],
               "age": np.zeros(m, np.int64), "fade": np.full(m, -1, np.int64)}
        self.cols = join_columns(self.cols, new)

    def current(self) -> StrokeSet:
        f = fade_factor(self.cols["age"], self.cols["fade"], self.fade_frames)
        return self.base.replace(opacity=self.base.opacity * f)

    def centres(self):
        alive = self.cols["fade"] < 0
        return self.base.id[alive], anchors(self.base)[alive]

    def render(self, frame, seed) -> np.ndarray:
        out = self.technique.render(self.current(), self.params, seed=seed, source=frame)
        return to_rgb(check_image(out, name=f"render of '{self.technique.name}'"))

    def pack(self) -> dict[str, Any]:
        return {"strokes": pack_strokes(self.base), "cols": dict(self.cols),
                "layers": dict(self.layers), "next_id": self.next_id, "alpha": self.alpha}

    def unpack(self, d) -> None:
        self.base = unpack_strokes(d["strokes"])
        self.shape = self.base.shape
        self.cols = {k: np.array(v) for k, v in d["cols"].items()}
        self.layers = {k: np.array(v) for k, v in d["layers"].items()}
        self.next_id, self.alpha = int(d["next_id"]), np.array(d["alpha"])
