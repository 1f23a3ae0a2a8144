"""The strokes of a rotoscoped shot (:mod:`.rotoscope`, passes 3 and 4): every stroke's life,
its mean-value coordinates in its region's boundary, its deaths and births, its fades.

:class:`StrokeLives` paints the first frame, advances frame by frame (hand-overs, deaths by
the fidelity rule, births where coverage fell or a fresh painting shows the frame better),
and then places any stroke in any frame of its life for the render.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..strokes.model import StrokeSet
from ._rotoscope_kernels import map_points, mvc_weights
from ._stroke_video import (anchored_near, anchors, fresh_keys, half_size, median_spacing,
                            near_points, path_errors, path_lengths, sample_colors, share_on,
                            thin_out, underpainting)
from .boundary_tracks import BoundaryTracks

__all__ = ["StrokeLives"]

_SIGMA = 2.0     # px: the low-pass of the coverage and error tests (a brush's footprint)


def _groups(radius) -> np.ndarray:
    """Layer of each stroke: its brush radius binned by octave (as :mod:`._carried`)."""
    return np.rint(np.log2(np.maximum(radius, 0.25))).astype(np.int64)


def _coverage(s: StrokeSet, image: bool = False):
    """``(H, W)`` coverage of the strokes (with *image*: and ``(H, W, 3)`` their flat
    colours), rasterized at half the resolution (both only feed low-passed tests) and
    enlarged."""
    import cv2

    from ..strokes.render import rasterize

    h, w = s.shape
    if not len(s):
        a = np.zeros((h, w), np.float32)
        return (a, np.broadcast_to(np.float32(s.background), (h, w, 3)).copy()) if image else a
    small = half_size(s)
    r = rasterize(small, brush_texture=False, alpha=True)
    a = cv2.resize(r.alpha, (w, h), interpolation=cv2.INTER_LINEAR)
    return (a, cv2.resize(r.image, (w, h), interpolation=cv2.INTER_LINEAR)) if image else a


def _box(mask: np.ndarray, grow: int, whole: float = 0.6) -> tuple[int, int, int, int]:
    """``(y0, x0, y1, x1)``: the bounding box of *mask* grown by *grow* pixels (the whole
    frame when it covers more than *whole* of it)."""
    h, w = mask.shape
    ys, xs = np.nonzero(mask)
    y0, y1 = max(ys.min() - grow, 0), min(ys.max() + 1 + grow, h)
    x0, x1 = max(xs.min() - grow, 0), min(xs.max() + 1 + grow, w)
    if (y1 - y0) * (x1 - x0) > whole * h * w:
        return 0, 0, h, w
    return int(y0), int(x0), int(y1), int(x1)


class StrokeLives:
    """Every stroke of the shot, as painted at its birth, with its mean-value coordinates,
    region, layer and life ``[birth, death)`` (see the module)."""

    def __init__(self, technique, params, options, tracks: BoundaryTracks,
                 t_n: int):
        self.technique, self.params, self.o, self.tracks = technique, params, options, tracks
        self.end = t_n
        self.base: StrokeSet | None = None
        self.cols: dict[str, np.ndarray] = {}
        self.lam = np.zeros((0, options.boundary_points), np.float32)
        self.spacing: dict[int, float] = {}
        self.ink = False
        self.deaths: dict[str, int] = {}  # how many strokes died of what (a diagnostic)
        self._blur: dict = {}

    # -- frame helpers
    def _under(self, frame, t: int, sigma: float) -> np.ndarray:
        key = (t, sigma)
        if key not in self._blur:
            if len(self._blur) > 16:
                self._blur.clear()
            self._blur[key] = underpainting(frame, sigma)
        return self._blur[key]

    def samples(self, frame, t, xy, group) -> np.ndarray:
        """Colours of the frame at *xy*, blurred by each stroke's brush (its layer)."""
        out = np.empty((len(xy), 3), np.float32)
        for g in np.unique(group).tolist():
            sel = group == g
            out[sel] = sample_colors(self._under(frame, t, 2.0 ** g), xy[sel])
        return out

    def errors(self, frame, t, s: StrokeSet, group) -> np.ndarray:
        """Each stroke's colour against the frame along its path (low-passed by half its
        brush)."""
        out = np.zeros(len(s))
        for g in np.unique(group).tolist():
            sel = np.flatnonzero(group == g)
            out[sel] = path_errors(self._under(frame, t, 0.5 * 2.0 ** g), s.select(sel))
        return out

    def place(self, t: int, sel: np.ndarray) -> StrokeSet:
        """The strokes *sel* (sorted indices) placed in frame *t*: each centre by its
        mean-value coordinates over its region's boundary, the control points around it by the
        region's deformation since the stroke was tied to it."""
        c = self.cols
        s = self.base.select(sel)
        region, counts = c["region"][sel], np.diff(s.offsets)
        centre = map_points(self.lam[sel], self.tracks.polys[t], region)
        m = self.tracks.deformation(np.full(len(sel), t), c["ref"][sel], region)
        rel = (s.points - np.repeat(c["anchor0"][sel], counts, axis=0))[:, None, :]
        pts = np.repeat(centre, counts, axis=0) + (rel @ np.repeat(
            np.swapaxes(m, 1, 2), counts, axis=0))[:, 0, :]
        return s.replace(points=pts.astype(np.float32))

    def colours(self, frame, t, sel, s: StrokeSet) -> np.ndarray:
        """Colours of the placed strokes *s* (indices *sel*) from frame *t*."""
        if self.ink:
            return s.color
        c = self.samples(frame, t, anchors(s), self.cols["group"][sel])
        return np.clip(c + self.cols["offset"][sel], 0.0, 1.0).astype(np.float32)

    # -- births
    def paint(self, frame, seed, box=None) -> StrokeSet:
        y0, x0, y1, x1 = box or (0, 0, *frame.shape[:2])
        s = self.technique.paint(np.ascontiguousarray(frame[y0:y1, x0:x1]), self.params,
                                 seed=seed)
        if not isinstance(s, StrokeSet):
            raise InputError(f"technique '{self.technique.name}' returned "
                             f"{type(s).__name__}, not a StrokeSet")
        return StrokeSet(s.points + np.float32((x0, y0)), s.offsets, s.radius, s.color,
                         s.opacity, shape=frame.shape[:2], order=s.order, id=s.id,
                         curve=s.curve, background=s.background)

    def start(self, frame, rng, seed) -> None:
        s = self.paint(frame, seed)
        self.ink = bool(len(s)) and float(np.ptp(s.color, axis=0).max()) < 1e-3
        self.order_range = {}
        group = _groups(s.radius)
        xy = anchors(s)
        keep = np.ones(len(s), bool)
        for g in np.unique(group).tolist():
            sel = np.flatnonzero(group == g)
            self.spacing[g] = median_spacing(xy[sel])
            self.order_range[g] = (float(s.order[sel].min()), float(s.order[sel].max()))
            keep[sel] = thin_out(xy[sel], self.o.min_distance * self.spacing[g], rng)
        self.add(frame, 0, s.select(keep), order=None)
        self.alpha = _coverage(self.base) if self.base is not None else \
            np.zeros(frame.shape[:2], np.float32)
        from ..fields.colour_difference import lowpass

        # how much of the frame a fresh painting covers (1 for a painter, less for line art)
        self.cover = float(np.median(lowpass(self.alpha, _SIGMA)))
        from ..fields.colour_difference import error_map

        img = _coverage(self.base, image=True)[1] if self.base is not None else frame
        self.err_ref = error_map(frame, img, sigma=_SIGMA)

    def add(self, frame, t: int, s: StrokeSet, order) -> None:
        """Strokes *s* born in frame *t*: tied to the tracked region under their centres."""
        xy = anchors(s)
        h, w = s.shape
        ix = np.clip(np.rint(xy[:, 0]).astype(np.intp), 0, w - 1)
        iy = np.clip(np.rint(xy[:, 1]).astype(np.intp), 0, h - 1)
        region = self.tracks.owner[t][iy, ix].astype(np.int64)
        ok = region >= 0
        s, xy, region = s.select(ok), xy[ok], region[ok]
        if not len(s):
            return
        if order is not None:
            s = s.replace(order=order[ok])
        group = _groups(s.radius)
        self._join(s, t, t, region, {
            "group": group, "handed": np.zeros(len(s), bool), "taken": np.zeros(len(s), bool),
            "offset": s.color - self.samples(frame, t, xy, group),
            "err0": self.errors(frame, t, s, group), "extent0": path_lengths(s) + s.radius})

    def _join(self, s: StrokeSet, t: int, ref: int, region, cols, sid=None) -> None:
        """Add the records of strokes *s* drawn from frame *t* on, tied to *region* as they
        lie in frame *ref* (*cols*: their other columns; *sid*: the ids they are drawn with,
        default their own)."""
        m = len(s)
        start = 0 if self.base is None else int(self.base.id.max(initial=-1)) + 1
        s = s.replace(id=start + np.arange(m))
        xy = anchors(s)
        new = {"region": region, "birth": np.full(m, t, np.int64),
               "death": np.full(m, self.end, np.int64), "ref": np.full(m, ref, np.int64),
               "anchor0": xy, "sid": s.id.copy() if sid is None else sid, **cols}
        lam = mvc_weights(xy, self.tracks.polys[ref], region)
        if self.base is None:
            self.base, self.cols, self.lam = s, new, lam
        else:
            self.base = StrokeSet.concatenate([self.base, s])
            self.cols = {k: np.concatenate([self.cols[k], new[k]]) for k in new}
            self.lam = np.concatenate([self.lam, lam])

    def hand_over(self, t: int, sel: np.ndarray) -> np.ndarray:
        """Strokes *sel* whose region is not tracked in frame *t* go on with the region that
        holds their place (in frame t-1, else in frame t): their record ends and a new one,
        drawn with the same id and no fades, ties them to that region as they lay in frame
        t-1.  Returns the mask of *sel* that found no region (they die)."""
        tr, c = self.tracks, self.cols
        s = self.place(t - 1, sel)
        xy = anchors(s)
        h, w = s.shape
        ix = np.clip(np.rint(xy[:, 0]).astype(np.intp), 0, w - 1)
        iy = np.clip(np.rint(xy[:, 1]).astype(np.intp), 0, h - 1)
        r = tr.owner[t - 1][iy, ix].astype(np.int64)
        r = np.where((r >= 0) & tr.present[t][np.maximum(r, 0)], r, -1)
        r2 = tr.owner[t][iy, ix].astype(np.int64)
        r2ok = (r2 >= 0) & tr.present[t - 1][np.maximum(r2, 0)]
        r = np.where((r < 0) & r2ok, r2, r)
        ok = r >= 0
        c["death"][sel] = t
        c["handed"][sel[ok]] = True
        if ok.any():
            keep = sel[ok]
            cols = {k: c[k][keep] for k in ("group", "offset", "err0", "extent0", "handed")}
            cols["handed"] = np.zeros(len(keep), bool)
            cols["taken"] = np.ones(len(keep), bool)
            self._join(s.select(ok), t, t - 1, r[ok], cols, sid=c["sid"][keep])
        return ~ok

    def fresh(self, frame, seed, where: np.ndarray):
        """A fresh painting of the frame around *where* and its error map there (infinite
        elsewhere): ``(StrokeSet on the full canvas, (H, W))``."""
        from ..fields.colour_difference import error_map

        grow = int(4 * 2.0 ** max(max(self.spacing, default=0), 0)) + 4
        y0, x0, y1, x1 = _box(where, grow)
        s = self.paint(frame, seed, (y0, x0, y1, x1))
        err = np.full(where.shape, np.inf, np.float32)
        if len(s):
            img = _coverage(s, image=True)[1]
            err[y0:y1, x0:x1] = error_map(frame[y0:y1, x0:x1], img[y0:y1, x0:x1],
                                          sigma=_SIGMA)
        return s, err

    def births(self, frame, t, rng, fresh: StrokeSet, need, living: StrokeSet,
               living_group) -> None:
        """Strokes of the *fresh* painting whose paint reaches *need* and that have no living
        stroke of their layer near."""
        if not len(fresh):
            return
        fxy = anchors(fresh)
        cand = anchored_near(fresh, need)
        fgroup = _groups(fresh.radius)
        order = np.zeros(len(fresh))
        lxy = anchors(living)
        for g in np.unique(fgroup[cand]).tolist():
            sel = np.flatnonzero(cand & (fgroup == g))
            if g not in self.spacing:
                self.spacing[g] = median_spacing(fxy[fgroup == g])
                self.order_range[g] = (float(fresh.order[sel].min()),
                                       float(fresh.order[sel].max()))
            mine = living_group == g
            if mine.any():
                d = self.o.min_distance * self.spacing[g]
                cand[sel[near_points(lxy[mine], fxy[sel], d)]] = False
            sel = sel[cand[sel]]
            order[sel] = fresh_keys(rng, len(sel), *self.order_range[g])
        idx = np.flatnonzero(cand)
        if len(idx):
            self.add(frame, t, fresh.select(idx), order=order[idx])

    # -- one frame
    def advance(self, frame, t: int, motion, rng, seed) -> None:
        """Frame *t*: deaths (region gone, left the frame, crowded, stale, stretched) and
        births where the coverage fell."""
        from ..fields.colour_difference import error_map, lowpass
        from .motion import warp

        live = np.flatnonzero(self.cols["death"] == self.end)
        gone = ~self.tracks.present[t][self.cols["region"][live]]
        lost = self.hand_over(t, live[gone]) if gone.any() else np.zeros(0, bool)
        self.deaths["handed over"] = self.deaths.get("handed over", 0) + int((~lost).sum())
        self.deaths["region gone"] = self.deaths.get("region gone", 0) + int(lost.sum())
        c = self.cols
        live = np.flatnonzero(c["death"] == self.end)
        s = self.place(t, live)
        xy = anchors(s)
        h, w = s.shape
        inside = (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
        s = s.replace(color=self.colours(frame, t, live, s))
        group = c["group"][live]
        stale = self.errors(frame, t, s, group) - c["err0"][live] > self.o.stale_threshold
        ratio = (path_lengths(s) + s.radius) / c["extent0"][live]
        stretched = (ratio > self.o.max_stretch) | (ratio < 1.0 / self.o.max_stretch)
        dying = ~inside | stale | stretched
        crowded = np.zeros_like(dying)
        for g in np.unique(group).tolist():
            sel = np.flatnonzero((group == g) & ~dying)
            d = self.o.min_distance * self.spacing.get(g, 1.0)
            crowded[sel[~thin_out(xy[sel], d, rng)]] = True
        dying |= crowded
        for cause, m in (("left the frame", ~inside),
                         ("stale", stale), ("stretched", stretched), ("crowded", crowded)):
            self.deaths[cause] = self.deaths.get(cause, 0) + int(m.sum())
        alive = s.select(~dying)
        now, image = _coverage(alive, image=True)
        before = self.alpha if motion is None else warp(self.alpha, motion.backward)
        b, lo = lowpass(before, _SIGMA), lowpass(now, _SIGMA)
        # a hole: coverage fell by a fifth of the whole since the last frame, or by half where
        # the painting never covered much (line art: bare paper between lines is no hole); or
        # it wore away, frame by frame, below what a fresh painting covers
        fell = (lo < np.maximum(0.5 * b, b - 0.2)) & (b > 0.05)
        holes = fell | (lo < max(0.5 * self.cover, self.cover - 0.2))
        # where the painting shows the frame worse than it did (its error map carried along)
        # and a fresh painting shows it better -- a region that changed shape or content
        # under its strokes -- the strokes there are replaced (as :mod:`._carried`)
        margin = self.o.stale_threshold
        err_now = error_map(frame, image, sigma=_SIGMA)
        err_then = self.err_ref if motion is None else warp(self.err_ref, motion.backward)
        worse = err_now - err_then > margin
        if motion is not None:
            worse &= motion.valid
        need = holes | worse
        fresh, err_fresh = (self.fresh(frame, seed, need) if need.any() else
                            (None, np.full(need.shape, np.inf, np.float32)))
        replace = worse & (err_now - err_fresh > margin)
        swapped = np.zeros_like(dying)
        swapped[~dying] = share_on(alive, replace) > 0.25
        self.deaths["replaced"] = self.deaths.get("replaced", 0) + int(swapped.sum())
        dying |= swapped
        c["death"][live[dying]] = t
        need = holes | replace
        self.err_ref = np.where(need, np.minimum(err_fresh, err_now),
                                np.minimum(err_then, err_now)).astype(np.float32)
        if fresh is not None and need.any():
            self.births(frame, t, rng, fresh, need, s.select(~dying), group[~dying])
        self.alpha = _coverage(self.place(t, np.flatnonzero(c["death"] == self.end)))

    # -- the render (pass 4)
    def windows(self) -> tuple[np.ndarray, np.ndarray]:
        """First and last-plus-one frame each stroke is drawn in: from its birth, or up to
        ``fade_frames`` before it where its region was already tracked (its fade-in), to its
        death."""
        c, k = self.cols, self.o.fade_frames
        first = c["birth"].copy()
        for _ in range(k):
            back = (first > 0) & (first > c["birth"] - k) & ~c["taken"]
            ok = back & self.tracks.present[np.maximum(first - 1, 0), c["region"]]
            if not ok.any():
                break
            first[ok] -= 1
        return first, c["death"]

    def opacity(self, t: int, sel, first, last) -> np.ndarray:
        """The fades of the strokes *sel* in frame *t*."""
        k = self.o.fade_frames
        b = self.cols["birth"][sel]
        f_in = np.minimum((t - first[sel] + 1) / (b - first[sel] + 1), 1.0)
        fades = (last[sel] < self.end) & ~self.cols["handed"][sel]
        f_out = np.where(fades, np.minimum((last[sel] - t) / (k + 1), 1.0), 1.0)
        return (self.base.opacity[sel] * f_in * f_out).astype(np.float32)
