"""Stroke video machinery shared by the stroke temporal methods (Litwinowicz 1997, Hays & Essa
2004, and paint-over's warping).

General functions (any :class:`~brushwork.strokes.StrokeSet`, any :class:`Motion`):

- :func:`carry_strokes` moves every control point by the forward flow and tells which strokes
  are still visible; :func:`anchors` are the strokes' centres (mean of their control points);
- :func:`sample_colors` and :func:`recolor` take the colours from the new frame;
- :func:`thin_out` (death: anchors closer than a distance, tested in random order) and
  :func:`fill_in` (birth: Delaunay triangulation of the anchors and the frame corners, new
  anchors at the centroids of triangles larger than an area) keep the density even;
- :func:`gap_dabs`: dabs of the frame's colour under a carried painting where its canvas
  would show between the strokes;
- :func:`underpainting`, :func:`fresh_keys`, :func:`rng_state` / :func:`rng_from_state`,
  :func:`pack_strokes` / :func:`unpack_strokes` (exact state for resume).

:class:`StrokeVideo` is the stylizer plumbing of both methods (seeds per shot, the render, the
state; a population's ``render_job`` is the frame's render as a call that reads nothing its
next ``advance`` changes, which the driver has run beside the next frame's work where the
population is ``deferrable``: :func:`~._pipeline.render_beside`).
:class:`~._carried.CarriedPopulation` is the *generic* strategy for stroke techniques without
their own video growth (Hertzmann, Haeberli, moments, relaxation, pen and ink): the first frame
of a shot is painted by the technique, every stroke's control points are carried by the flow,
its colour is resampled from the frame blurred by its brush radius (keeping its offset from
that colour at birth, so the technique's colour jitter survives), strokes whose anchor became occluded or left the frame
die, as do strokes closer than a distance to another of their layer (layers: brush radii
binned by octave); new strokes come from a fresh painting of the frame by the technique: its
strokes whose paint reaches content that was not visible in the previous frame (the motion's
``valid`` mask: disocclusion, content coming in across a border) or a hole of the carried
painting that the fresh one covers, and that have no stroke of their layer nearby.

Delaunay triangulation is the project's own (:mod:`._delaunay_kernels`: Lawson's flips after
each point inserted, compiled), not ``scipy.spatial.Delaunay`` (Qhull: 0.16-0.22 s for 25 600
anchors at 640 x 360) nor OpenCV's ``Subdiv2D`` (15 ms for 19 000 centres at 640 x 272 and 1.4
ms per triangle list, asked for once per subdivision pass and layer; this 9.6 ms and 0.1 ms),
and it runs on every frame.  Deaths and the births' distance tests look for close points on a
grid of cells (:class:`PointGrid`): a point has a Delaunay neighbour closer than d exactly
when it has any neighbour closer than d (the nearest-neighbour graph is part of the
triangulation).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ..fields.colour_difference import largest_channel
from ..image import check_image, to_rgb
from ..params import Params, param
from ..strokes.model import StrokeSet
from .temporal import frame_seed

__all__ = ["StrokeMotionParams", "StrokeVideo", "anchors", "carry_strokes", "sample_colors",
           "recolor", "path_errors", "half_size", "paint_boxes", "path_lengths", "share_on",
           "thin_out", "fill_in", "PointGrid", "near_points", "big_triangles", "Triangulation",
           "underpainting",
           "fresh_keys", "rng_state", "rng_from_state", "pack_strokes", "unpack_strokes",
           "median_spacing", "take_columns", "flat_half_raster", "join_columns", "gap_dabs",
           "without_specks", "boxes_with_specks", "BOX_COST", "beside_safe",
           "render_technique"]

_FIELDS = ("points", "offsets", "radius", "color", "opacity", "order", "id", "curve")
BOX_COST = 1024  # px: what painting one more box costs beyond its area (the painter's setup)


class StrokeMotionParams(Params):
    """Density control of strokes carried through a video (Litwinowicz 1997)."""

    min_distance: float = param(0.5, "Death: a stroke closer than this to another of its layer "
                                "dies (tested in random order), as a fraction of the stroke "
                                "spacing.", symbol="d_min", ge=0.05, le=2.0)
    max_area: float = param(1.0, "Birth: Delaunay triangles of the stroke centres (and frame "
                            "corners) larger than this get a new stroke at their centroid, in "
                            "units of the spacing squared.", symbol="A_max", ge=0.25, le=16.0)
    birth_passes: int = param(6, "Rounds of subdivision per frame (new centres split large "
                              "triangles further).", ge=1, le=32)
    underpaint: bool = param(True, "Paint over the frame blurred by the stroke spacing (so a "
                             "gap between strokes shows the content, not a flat colour).")
    stale_threshold: float = param(
        0.12, "Fidelity: a carried stroke whose colour has drifted this far from the frame under "
        "its path (largest channel difference of the frame low-passed by the brush, beyond the "
        "stroke's own difference at birth) no longer depicts the frame: it is retired and the "
        "place repainted.", ge=0.02, le=1.0)
    max_stretch: float = param(
        1.5, "Fidelity: a carried stroke whose path the flow has stretched or squeezed by more "
        "than this factor (path length plus radius, against its birth's) is retired and the "
        "place repainted.", ge=1.05, le=10.0)
    repaint_budget: float = param(
        1.0, "Cost bound of the generic carried painters: at most this share of the frame's "
        "area is painted afresh per frame (places that need it most first: the largest "
        "blobs of appeared content, holes and stale paint); the rest waits for the next "
        "frames, carried by the flow.", ge=0.02, le=1.0)


# --------------------------------------------------------------------------- general functions

def anchors(strokes: StrokeSet) -> np.ndarray:
    """``(n, 2)`` float64 centre of each stroke: the mean of its control points."""
    if not len(strokes):
        return np.zeros((0, 2))
    pts = strokes.points.astype(np.float64)
    return np.add.reduceat(pts, strokes.offsets[:-1], axis=0) / np.diff(strokes.offsets)[:, None]


def carry_strokes(strokes: StrokeSet, motion,
                  seen: bool = False) -> tuple[StrokeSet, np.ndarray, np.ndarray]:
    """Move every control point of *strokes* (on frame t-1) into frame t by the forward flow
    (:func:`~._paint_over_strokes.move_points`: the flow sampled by OpenCV's remap, several
    times faster on a painting's tens of thousands of points).

    Returns the moved strokes, their anchors ``(n, 2)`` moved the same way, and ``visible``
    ``(n,)``: the anchor's content is still visible (not occluded) and inside the frame; with
    *seen*, ``visible`` is instead each stroke's share of control points not occluded
    (:func:`~._paint_over_strokes.seen_share`), from the same moved points.
    """
    from ._paint_over_strokes import move_points, seen_share

    a = anchors(strokes)
    moved, vis = move_points(motion, np.concatenate([strokes.points, a]))
    p = len(strokes.points)
    out = strokes.replace(points=moved[:p])
    if seen:
        return out, moved[p:].astype(np.float64), seen_share(moved[:p], vis[:p],
                                                             strokes.offsets, motion.shape)
    return out, moved[p:].astype(np.float64), vis[p:]


def sample_colors(frame: np.ndarray, xy) -> np.ndarray:
    """Bilinear colours ``(n, 3)`` float32 of an RGB contract *frame* at points ``(n, 2)``."""
    from ..strokes.litwinowicz import bilinear_colors

    xy = np.asarray(xy, np.float32).reshape(-1, 2)
    return bilinear_colors(frame, np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]))


def recolor(strokes: StrokeSet, frame: np.ndarray, offset=None, xy=None) -> StrokeSet:
    """*strokes* with colours sampled from *frame* at *xy* (default: their anchors), plus a
    per-stroke *offset* ``(n, 3)`` (the technique's own deviation from the image), clipped."""
    c = sample_colors(frame, anchors(strokes) if xy is None else xy)
    if offset is not None:
        c = c + offset
    return strokes.replace(color=np.clip(c, 0.0, 1.0))


def path_errors(lowpass, strokes: StrokeSet, samples=None) -> np.ndarray:
    """``(n,)`` how far each stroke's colour is from *lowpass* (an RGB frame low-passed at the
    strokes' scale) along its path: the mean over its control points of the largest channel
    difference.  *samples* ``(P, 3)``: the low-passed colours at the control points, if
    already taken (*lowpass* is then not read)."""
    if not len(strokes):
        return np.zeros(0)
    c = sample_colors(lowpass, strokes.points) if samples is None else samples
    counts = np.diff(strokes.offsets)
    err = largest_channel(np.abs(c - np.repeat(strokes.color, counts, axis=0)))
    err = err.astype(np.float64)
    return np.add.reduceat(err, strokes.offsets[:-1]) / counts


def paint_boxes(mask: np.ndarray, grow: int, whole: float = 0.6, budget: float = 1.0,
                cost: int = BOX_COST, urgent=None) -> list[tuple[int, int, int, int]]:
    """``(y0, x0, y1, x1)`` boxes covering the blobs of *mask*, each grown by *grow* pixels,
    overlapping ones merged where their union is not larger than both plus *cost* pixels (a
    box has a cost of its own: the painter's setup); the whole frame when they cover more
    than *whole* of it (and *budget* allows it).  When they cover more than *budget* of the
    frame (or than a square of side ``6 grow``, if larger), boxes larger than that are cut in
    tiles (grown by *grow* again; tiles on none of *mask* left out), the boxes with the most
    pixels of *mask* (those also on *urgent* counting eight times) come first and are kept
    while they fit in the budget (the first one always)."""
    import cv2

    h, w = mask.shape
    if not mask.any():
        return []
    from . import _stroke_video_kernels as K

    n, _, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    x, y, bw, bh = (stats[1:, k].astype(np.int64) for k in range(4))
    grown = np.stack([np.maximum(y - grow, 0), np.maximum(x - grow, 0),
                      np.minimum(y + bh + grow, h), np.minimum(x + bw + grow, w)], axis=1)
    # union of overlapping boxes, where the union costs no more than both
    boxes = grown[:K.merge_boxes(grown, int(cost))].tolist()

    def size(b):
        return (b[2] - b[0]) * (b[3] - b[1])

    area = [size(b) for b in boxes]
    if sum(area) > whole * h * w and budget >= whole:
        return [(0, 0, h, w)]
    if sum(area) <= max(budget * h * w, (6.0 * grow) ** 2):
        return [tuple(b) for b in boxes]
    # need pixels, those of *urgent* (part of the mask: bare canvas, new content) counting 8
    ii = cv2.integral((mask.astype(np.uint8) + (7 * (urgent & mask) if urgent is not None else 0)).astype(np.uint8))

    def pixels(b):
        return int(ii[b[2], b[3]] - ii[b[0], b[3]] - ii[b[2], b[1]] + ii[b[0], b[1]])

    cap = max(budget * h * w, (6.0 * grow) ** 2)  # at least a box a few brushes wide
    tiles = []
    for b in boxes:  # a box over the budget: in tiles (those with some of the mask)
        if size(b) <= cap:
            tiles.append(b)
            continue
        core = [min(b[0] + grow, h - 1), min(b[1] + grow, w - 1), max(b[2] - grow, 1),
                max(b[3] - grow, 1)]
        side = max(int(np.sqrt(cap)) - 2 * grow, grow)
        for y in range(core[0], core[2], side):
            for x in range(core[1], core[3], side):
                c = [y, x, min(y + side, core[2]), min(x + side, core[3])]
                if pixels(c):
                    tiles.append([max(c[0] - grow, 0), max(c[1] - grow, 0),
                                  min(c[2] + grow, h), min(c[3] + grow, w)])
    boxes, area = tiles, [size(b) for b in tiles]
    count = [pixels(b) for b in boxes]
    kept, room = [], cap
    for i in sorted(range(len(boxes)), key=lambda i: (-count[i], i)):
        if not kept or area[i] <= room:
            kept.append(tuple(boxes[i]))
            room -= area[i]
    return kept


def boxes_with_specks(where: np.ndarray, specks, grow: int, share: float = 0.25,
                      **options) -> list[tuple[int, int, int, int]]:
    """:func:`paint_boxes` around *where*, and around its *specks* too (a mask, or None)
    while all those boxes cover at most *share* of the frame: a speck of change is worth a
    fresh painting on a quiet frame, not on one whose noise has them all over (a box grown by
    two brushes around each).  *options* go to :func:`paint_boxes`."""
    boxes = paint_boxes(where, grow, **options)
    if specks is None or not specks.any():
        return boxes
    more = paint_boxes(where | specks, grow, **options)
    h, w = where.shape
    if sum((y1 - y0) * (x1 - x0) for y0, x0, y1, x1 in more) <= share * h * w:
        return more
    return boxes


def without_specks(mask: np.ndarray, size: int = 2) -> np.ndarray:
    """*mask* less its specks (a *size* x *size* opening): on the half-size grid, places
    narrower than *size* pixels (2: of 4 x 4 frame pixels and less), no reason to paint a
    box grown by two brushes around them (the fidelity measures low-pass by 4 px)."""
    import cv2

    return cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN,
                            np.ones((size, size), np.uint8)).astype(bool)


_BARE = 0.999  # gap dabs: half-size cells the strokes cover less than this
_DAB = 3.0     # ... a dab's radius (px): it covers a block of 4 x 4 pixels
_DAB_IDS = 1 << 40  # ... a dab's id: this plus its block's number (no painter's reaches it)


def gap_dabs(strokes: StrokeSet, alpha: np.ndarray, colors_at,
             fading=None) -> StrokeSet | None:
    """Dabs to draw under every stroke of a carried painting *strokes*, where its canvas
    would show: one per block of 2 x 2 cells of the half-size grid (4 x 4 pixels) with a cell
    the strokes do not cover (less than ``_BARE`` of it in *alpha*, their coverage there,
    :func:`flat_half_raster`) or with one of the *fading* strokes (a mask, or None) on it,
    coloured ``colors_at(xy)`` (the frame low-passed, at the dabs' centres ``(n, 2)``) and
    painted before every stroke (None: no dab).  A dab's id is its block's (``_DAB_IDS`` +
    its number): where nothing moves, the same dabs with the same bristle texture.

    A fresh painting covers its canvas; a carried one opens gaps between its strokes as
    they drift apart and thin out, too small to count as holes (coverage halved,
    low-passed) and refilled by no birth (a fresh stroke that close to living ones is not
    born).  The canvas showed there: the first frame's mean colour in flat specks
    (Haeberli, moments), Hertzmann's white canvas as white specks on a dark clip.  The dabs
    are made anew each frame from the frame (not carried): they show only in the gaps.  Big
    Buck Bunny at 640 x 272: 2.0 % of the carried Haeberli painting's pixels bare, 3.5 % of
    the moments painting's, before; 0.003 % and 0.001 % with them (gaps a pixel wide the
    half-size coverage does not see).  A dab a block and not a cell: a quarter of the dabs
    (each costs the render its area and its setup), hidden where covered.  The *fading*
    strokes' blocks are marked along their control polygons (rasterized, they cost as much
    again: curves, not area)."""
    from ._stroke_video_kernels import mark_stroke_blocks

    bare = alpha < _BARE
    # the half-size grid (half_size's scaling) reaches half a pixel short of the frame's
    # bottom and right edges: its last cells may look covered over bare pixels
    bare[-1, :] = bare[:, -1] = True
    hh, hw = bare.shape
    blocks = np.zeros(((hh + 1) // 2 * 2, (hw + 1) // 2 * 2), bool)
    blocks[:hh, :hw] = bare
    blocks = blocks.reshape(blocks.shape[0] // 2, 2, -1, 2).any(axis=(1, 3))
    if fading is not None and fading.any():
        mark_stroke_blocks(strokes.points, strokes.offsets, strokes.radius, fading, 4.0, blocks)
    ys, xs = np.nonzero(blocks)
    n = len(ys)
    if not n:
        return None
    h, w = strokes.shape
    # the block's centre on the frame (the inverse of half_size's scaling)
    xy = np.stack([np.minimum((2 * xs + 0.5) * (w / hw), w - 1),
                   np.minimum((2 * ys + 0.5) * (h / hh), h - 1)], axis=1).astype(np.float32)
    return StrokeSet(xy, np.arange(n + 1), np.full(n, _DAB, np.float32), colors_at(xy), 1.0,
                     shape=strokes.shape, order=np.full(n, strokes.order.min(initial=0.0) - 1.0),
                     id=_DAB_IDS + ys * blocks.shape[1] + xs, curve="polyline",
                     background=strokes.background, meta=strokes.meta)


def half_size(s: StrokeSet, thin: bool = False) -> StrokeSet:
    """*s* on a canvas of half the size (``ceil(h / 2) x ceil(w / 2)``; points and radii
    scaled, radii at least 1/2 px unless *thin*): what low-passed comparisons and base coats
    need, at a quarter of the rasterizer's cost."""
    h, w = s.shape
    hh, hw = (h + 1) // 2, (w + 1) // 2
    sx, sy = hw / w, hh / h
    radius = s.radius * 0.5 * (sx + sy)
    return StrokeSet(s.points * np.float32((sx, sy)), s.offsets,
                     radius if thin else np.maximum(radius, 0.5), s.color, s.opacity,
                     shape=(hh, hw), order=s.order, id=s.id, curve=s.curve,
                     background=s.background)


def flat_half_raster(strokes: StrokeSet, thin_lines: bool = False):
    """The strokes' flat colours and coverage (no paint texture) on the half-size grid
    (:func:`half_size`; the rasterizer's cost is its area: a quarter), what decision maps
    (low-passed error maps, coverage) are made of.  *thin_lines* (line art, lines about a
    pixel wide): the radii are halved exactly, not raised to half a pixel -- the
    rasterizer's coverage across a line is its exact overlap with the pixel, so a line of
    half a pixel covers half of each pixel it crosses and the hatching keeps its tone
    (raised, it came out twice as dark).  Against the lines rasterized at full size and
    reduced (a quarter of the cost: 20 against 84 ms at 640 x 272), the two low-passed by
    the 4 px of the tone differ by 0.012 on average, 0.045 at the 99th percentile; by 2 px,
    0.022 and 0.086."""
    from ..strokes.render import rasterize

    return rasterize(half_size(strokes, thin=thin_lines), brush_texture=False, alpha=True)


def path_lengths(strokes: StrokeSet) -> np.ndarray:
    """``(n,)`` length of each stroke's control polygon, in pixels (0 for a dab)."""
    if not len(strokes):
        return np.zeros(0)
    seg = np.hypot(*np.diff(strokes.points.astype(np.float64), axis=0).T)
    first = np.zeros(len(strokes.points), bool)
    first[strokes.offsets[:-1]] = True
    seg = np.where(first[1:], 0.0, seg)  # no segment from one stroke's end to the next's start
    total = np.concatenate([[0.0], np.cumsum(seg)])
    ends = strokes.offsets[1:] - 1
    return total[ends] - total[strokes.offsets[:-1]]


def anchored_near(strokes: StrokeSet, mask: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: whether each stroke's anchor (:func:`anchors`) lies within its radius of
    a True pixel of *mask* ``(H, W)`` (the strokes of a fresh painting whose paint reaches a
    place that needs it)."""
    import cv2

    if not len(strokes):
        return np.zeros(0, bool)
    dist = cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, 3)
    xy = anchors(strokes)
    h, w = mask.shape
    ix = np.clip(np.rint(xy[:, 0]).astype(np.intp), 0, w - 1)
    iy = np.clip(np.rint(xy[:, 1]).astype(np.intp), 0, h - 1)
    return dist[iy, ix] <= strokes.radius


def share_on(strokes: StrokeSet, mask: np.ndarray) -> np.ndarray:
    """``(n,)`` share of each stroke's control points that lie on *mask* ``(H, W)``."""
    if not len(strokes):
        return np.zeros(0)
    h, w = mask.shape
    p = strokes.points
    ix = np.clip(np.rint(p[:, 0]).astype(np.intp), 0, w - 1)
    iy = np.clip(np.rint(p[:, 1]).astype(np.intp), 0, h - 1)
    on = mask[iy, ix].astype(np.float64)
    return np.add.reduceat(on, strokes.offsets[:-1]) / np.diff(strokes.offsets)


def median_spacing(xy: np.ndarray) -> float:
    """Median distance from each point to its nearest neighbour (1 for fewer than 2 points)."""
    from scipy.spatial import cKDTree

    if len(xy) < 2:
        return 1.0
    d, _ = cKDTree(xy).query(xy, k=2)
    return float(max(np.median(d[:, 1]), 0.5))


def thin_out(xy: np.ndarray, distance: float, rng) -> np.ndarray:
    """Death by density: ``keep`` mask ``(n,)``.  Points are tested in random order; one that
    still has a living neighbour closer than *distance* dies."""
    keep = np.ones(len(xy), bool)
    if len(xy) < 2:
        return keep
    # a hair under the distance: positions stored as float32 must not turn a birth placed at
    # exactly the distance into a death on the next frame
    r = distance * (1.0 - 1e-5)
    grid = PointGrid(xy, r)
    # the generator is left as it was when no two points are that close (as ever): they are
    # exactly when nobody dies (the first of a close pair to be visited does), so the
    # order is drawn, and given back when it killed nobody -- not found by a test pass
    # first, which cost as much as the deaths (1.8 ms a layer and frame at 640 x 272)
    before = rng.bit_generator.state
    rank = rng.permutation(len(xy))
    order = np.empty(len(xy), np.int64)
    order[rank] = np.arange(len(xy))  # the points by increasing rank
    if not grid.thin(order, r, keep):
        rng.bit_generator.state = before
    return keep


class PointGrid:
    """Points ``(n, 2)`` bucketed into square cells at least a distance wide, for the
    density tests of births and deaths (:func:`thin_out`, :func:`fill_in`): a point's
    neighbours within the distance lie in its 3 x 3 cells.  Built and queried by compiled
    loops (``_stroke_video_kernels``); a k-d tree's close pairs and the NumPy around them
    cost 8 ms a frame for a painting's 15 000 anchors at 640 x 272, this a tenth."""

    def __init__(self, xy, distance: float):
        from . import _stroke_video_kernels as K

        self.xy = np.ascontiguousarray(np.asarray(xy, np.float64).reshape(-1, 2))
        n = len(self.xy)
        lo = self.xy.min(axis=0) if n else np.zeros(2)
        extent = (self.xy.max(axis=0) - lo) if n else np.zeros(2)
        cell = max(float(distance), 1e-6)
        # at most about four cells a point: wider cells are as right, only slower
        while np.prod(np.floor(extent / cell) + 1) > 4 * n + 65536:
            cell *= 2.0
        self.cell, (self.x0, self.y0) = cell, (float(lo[0]), float(lo[1]))
        self.gw, self.gh = (int(v) for v in np.floor(extent / cell) + 1)
        self.starts = np.empty(self.gw * self.gh + 1, np.int64)
        self.members = np.empty(n, np.int64)
        K.grid_cells(self.xy, self.x0, self.y0, cell, self.gw, self.gh, self.starts,
                     self.members)

    def _geometry(self, distance: float):
        if distance > self.cell:  # (its 3 x 3 cells would not hold every neighbour)
            raise ValueError(f"distance {distance} is wider than the grid's cells "
                             f"({self.cell})")
        return self.x0, self.y0, self.cell, self.gw, self.gh, self.starts, self.members

    def thin(self, order, distance: float, keep, earlier: bool = False) -> int:
        """Deaths in *order*: a point dies (``keep`` set False) when a living point lies
        within *distance* (at most; any, or with *earlier* one of a smaller index).  Returns
        how many died."""
        from . import _stroke_video_kernels as K

        return int(K.thin_on_grid(self.xy, np.ascontiguousarray(order, np.int64),
                                  *self._geometry(distance), float(distance) ** 2,
                                  bool(earlier), keep))

    def near(self, q, distance: float) -> np.ndarray:
        """Bool ``(m,)``: whether some point lies closer than *distance* to each of *q*."""
        from . import _stroke_video_kernels as K

        q = np.ascontiguousarray(np.asarray(q, np.float64).reshape(-1, 2))
        out = np.zeros(len(q), bool)
        if len(q) and len(self.xy):
            K.near_on_grid(q, self.xy, *self._geometry(distance), float(distance) ** 2, out)
        return out


def near_points(points, queries, distance: float) -> np.ndarray:
    """Bool ``(m,)``: whether some of *points* lies closer than *distance* to each of
    *queries* (a :class:`PointGrid` made for the one question)."""
    return PointGrid(points, distance).near(queries, distance)


def _serpentine(xy: np.ndarray, band: float = 12.0) -> np.ndarray:
    """An order of the points row band by row band, alternating direction: an insertion walks
    from the last point inserted, so a coherent order inserts 3-4x faster than a random one."""
    row = np.floor(xy[:, 1] / band)
    x = np.asarray(xy[:, 0], np.float64)  # (one sort of one key: half the time of a lexsort)
    return np.argsort(row * 1e6 + np.where(row % 2 == 0, x, 1e5 - x), kind="stable")


class Triangulation:
    """Incremental Delaunay triangulation of points on a canvas of *shape* and its four corners
    (numba kernels, :mod:`._delaunay_kernels`; points are clipped onto the canvas and stored
    as float32, as the centres are)."""

    def __init__(self, shape: tuple[int, int], xy=()):
        from . import _delaunay_kernels as K

        self.h, self.w = h, w = shape
        self.xy = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]])
        self.tri = np.empty(64, np.int64)
        self.halfedges = np.empty(64, np.int64)
        self.used = K.triangulate(self.xy, self.tri, self.halfedges)
        self.insert(np.asarray(xy, np.float64).reshape(-1, 2))

    def insert(self, xy: np.ndarray) -> None:
        from . import _delaunay_kernels as K

        if not len(xy):
            return
        p = np.clip(xy, -0.5, [self.w - 0.5, self.h - 0.5]).astype(np.float32)
        first = len(self.xy)
        self.xy = np.concatenate([self.xy, p[_serpentine(p)].astype(np.float64)])
        need = self.used + 6 * len(p)  # two more triangles a point
        if need > len(self.tri):
            size = max(need, 2 * len(self.tri))
            self.tri = np.concatenate([self.tri, np.empty(size - len(self.tri), np.int64)])
            self.halfedges = np.concatenate([self.halfedges,
                                             np.empty(size - len(self.halfedges), np.int64)])
        self.used = K.insert(self.xy, first, self.tri, self.halfedges, self.used,
                             self.used - 3)

    def triangles(self, min_area: float = 0.0) -> np.ndarray:
        """Triangles ``(m, 3, 2)`` of area above *min_area*."""
        tri = self.xy[self.tri[:self.used].reshape(-1, 3)]
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        return tri[area > min_area]

    def centroids(self, min_area: float = 0.0) -> np.ndarray:
        """Centroids ``(m, 2)`` of :meth:`triangles` (in one compiled pass)."""
        from . import _delaunay_kernels as K

        out = np.empty((self.used // 3, 2))
        return out[:K.big_centroids(self.xy, self.tri, self.used, float(min_area), out)]


def big_triangles(xy: np.ndarray, shape: tuple[int, int], max_area: float) -> np.ndarray:
    """Triangles ``(m, 3, 2)`` larger than *max_area* of the Delaunay triangulation of the
    points *xy* and the four frame corners."""
    return Triangulation(shape, xy).triangles(max_area)


def fill_in(xy: np.ndarray, shape: tuple[int, int], max_area: float, distance: float, rng, *,
            passes: int = 6, accept=None) -> np.ndarray:
    """Birth by subdivision: new points ``(m, 2)`` at the centroids of Delaunay triangles
    (:func:`big_triangles`) larger than *max_area*, repeated up to *passes* times with the new
    points included.  A centroid closer than *distance* to a point (old or new; new ones are
    taken in random order) or refused by ``accept(candidates) -> bool mask`` is not born."""
    h, w = shape
    pts = np.asarray(xy, np.float64).reshape(-1, 2)
    tri, grid, born = Triangulation(shape, pts), PointGrid(pts, distance), []
    for _ in range(passes):
        c = np.clip(tri.centroids(max_area), 0.0, [w - 1.0, h - 1.0])
        if len(c) and accept is not None:
            c = c[accept(c)]
        if len(c):
            c = c[~grid.near(c, distance)]
        if len(c) and born:  # (few) points born in earlier passes
            c = c[~near_points(np.concatenate(born), c, distance)]
        if not len(c):
            break
        c = c[rng.permutation(len(c))]
        keep = np.ones(len(c), bool)  # a candidate close to an earlier one kept is not born
        PointGrid(c, distance).thin(np.arange(len(c)), distance, keep, earlier=True)
        c = c[keep].astype(np.float32).astype(np.float64)  # as they will be stored
        born.append(c)
        tri.insert(c)
    return np.concatenate(born) if born else np.zeros((0, 2))


def underpainting(frame: np.ndarray, sigma: float) -> np.ndarray:
    """The frame blurred by *sigma* pixels: the canvas strokes are painted on."""
    import cv2

    out = cv2.GaussianBlur(frame, (0, 0), max(float(sigma), 0.5),
                           borderType=cv2.BORDER_REPLICATE)
    return np.clip(out, 0.0, 1.0, out=out)


def fresh_keys(rng, m: int, lo: float, hi: float) -> np.ndarray:
    """Painting-order keys of *m* new strokes: random places in ``[lo, hi]``."""
    return rng.uniform(lo, hi, m) if hi > lo else np.full(m, float(lo))


def rng_state(rng) -> dict:
    """The generator's state as plain JSON values."""
    return rng.bit_generator.state


def rng_from_state(state) -> np.random.Generator:
    """A generator continuing exactly from :func:`rng_state`."""
    g = np.random.default_rng()
    g.bit_generator.state = dict(state)
    return g


def pack_strokes(s: StrokeSet) -> dict[str, Any]:
    """A StrokeSet as arrays (exact; for :meth:`get_state`)."""
    d: dict[str, Any] = {k: np.array(getattr(s, k)) for k in _FIELDS}
    d.update(shape=list(s.shape), background=np.array(s.background))
    return d


def unpack_strokes(d) -> StrokeSet:
    """Inverse of :func:`pack_strokes`."""
    return StrokeSet(d["points"], np.asarray(d["offsets"]), d["radius"], d["color"], d["opacity"],
                     shape=tuple(d["shape"]), order=d["order"], id=np.asarray(d["id"]),
                     curve=np.asarray(d["curve"]), background=tuple(np.asarray(d["background"])))


def take_columns(cols: dict[str, np.ndarray], idx) -> dict[str, np.ndarray]:
    """The rows *idx* of every per-stroke column array of *cols*."""
    return {k: v[idx] for k, v in cols.items()}


def join_columns(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The per-stroke columns of *a* followed by those of *b* (same keys)."""
    return {k: np.concatenate([a[k], b[k]]) for k in a}


def fade_factor(age: np.ndarray, fade: np.ndarray, frames: int) -> np.ndarray:
    """Opacity factor of strokes (Hays & Essa's fades): ``(age + 1) / frames`` up to 1 while
    alive (``fade < 0``), ``fade / frames`` while dying; 1 when *frames* is 0."""
    if frames <= 0:
        return np.ones(len(age), np.float32)
    f = np.where(fade < 0, np.minimum((age + 1) / frames, 1.0), fade / frames)
    return f.astype(np.float32)


def age_and_fade(cols: dict[str, np.ndarray], dying: np.ndarray, frames: int) -> np.ndarray:
    """Advance ``age`` and ``fade`` of *cols* in place by a frame, strokes marked *dying* start
    fading (over *frames*; at once without fades); returns the mask of strokes to drop."""
    cols["age"] += 1
    was = cols["fade"] >= 0
    cols["fade"][was] -= 1
    start = dying & ~was
    cols["fade"][start] = max(frames - 1, 0)
    return cols["fade"] == 0


def beside_safe(technique) -> bool:
    """Whether *technique*'s renderer may run beside the stylizer
    (:func:`~._pipeline.render_beside`): the project's own renderers, whose parallel kernels
    go through :func:`brushwork.jit.for_thread` (tests/video/test_pipeline.py runs each
    beside a thread busy with parallel kernels); another one may launch parallel kernels of
    its own, and two threads at once in numba's pool abort the process."""
    return (getattr(technique.render, "__module__", None) or "").startswith("brushwork.")


def render_technique(technique, params, strokes: StrokeSet, frame, seed) -> np.ndarray:
    """*strokes* rendered by *technique*'s renderer, checked and made RGB."""
    out = technique.render(strokes, params, seed=seed, source=frame)
    return to_rgb(check_image(out, name=f"render of '{technique.name}'"))


class StrokeVideo:
    """Plumbing of the stroke temporal methods: a *population* of strokes (see the module)
    started on each shot's first frame and advanced by the motion; its rng is seeded per shot
    from the render's seed and the frame index, the render seed is the render's seed (so a
    stroke keeps its bristle texture), and the state is everything both hold."""

    uses_motion = True
    #: set by the driver: reset and step may return a future of the frame, rendered beside
    #: the next frame's work (:func:`~._pipeline.render_beside`)
    defer_render = False

    def __init__(self, technique, params, options, *, seed: int = 0, first_index: int = 0):
        self.technique, self.params, self.options = technique, params, options
        self.seed, self.index = int(seed), int(first_index)
        self.rng = None
        self.population = self._population()

    def _population(self):
        raise TypeError(f"{type(self).__name__} must define _population()")

    @staticmethod
    def _frame(frame) -> np.ndarray:
        return to_rgb(check_image(frame, name="frame"))

    def reset(self, frame):
        f = self._frame(frame)
        seed = frame_seed(self.seed, self.index)
        self.rng = np.random.default_rng(seed)
        self.population.start(f, self.rng, seed)
        return self._finish(f)

    def step(self, frame, motion):
        if self.rng is None:
            return self.reset(frame)
        f = self._frame(frame)
        if motion is None or motion.shape != f.shape[:2] or self.population.shape != f.shape[:2]:
            raise InputError(f"frame {f.shape[1]} x {f.shape[0]} does not match the motion "
                             f"{None if motion is None else motion.shape} or the previous frame")
        self.population.advance(f, motion, self.rng, frame_seed(self.seed, self.index))
        return self._finish(f)

    def _finish(self, f):
        from ._pipeline import render_beside

        out = render_beside(self.population.render_job(f, self.seed),
                            defer=self.defer_render and self.population.deferrable)
        self.index += 1
        return out

    def strokes(self) -> StrokeSet:
        """The strokes of the last frame, as painted (opacity with the fades)."""
        return self.population.current()

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Ids ``(n,)`` and centres ``(n, 2)`` of the living strokes of the last frame."""
        return self.population.centres()

    def get_state(self) -> dict[str, Any]:
        state: dict[str, Any] = {"index": self.index}
        if self.rng is not None:
            state.update(rng=rng_state(self.rng), population=self.population.pack())
        return state

    def set_state(self, state) -> None:
        self.index = int(state["index"])
        self.rng = rng_from_state(state["rng"]) if "rng" in state else None
        if self.rng is not None:
            self.population.unpack(state["population"])
