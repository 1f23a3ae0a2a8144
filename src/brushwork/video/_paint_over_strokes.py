"""Building blocks of paint-over video (Hertzmann & Perlin 2000, :mod:`.paint_over`): the
difference masking map, strokes carried by the flow, depth peeling of covered strokes, and
the per-stroke means that decide where the generic painters repaint
(:mod:`._paint_over_generic`)."""

from __future__ import annotations

import math

import numpy as np

from ..fields.colour_difference import largest_channel

__all__ = ["MAX_DIFFERENCE", "UNPAINTED", "change_map", "carry_strokes", "hidden_strokes",
           "is_ink", "numbered", "stroke_tests", "half_image", "half_flow", "clip_strokes",
           "stretch", "stroke_fit", "stroke_samples", "move_points"]

MAX_DIFFERENCE = np.float32(255.0 * math.sqrt(3.0))  # D_V where the motion is not valid
UNPAINTED = np.float32(1.0e6)                        # D_V where the carried canvas is bare


def change_map(frame, depicted, motion=None, *, warp: bool = True, flow=None, valid=None):
    """Paint-over's difference masking: ``(D_V, depicted)`` for the new *frame*.

    *depicted* ``(H, W, 3)`` (what the painting depicts, on the previous frame's grid) is
    carried by ``motion.backward`` (bicubic) when *warp*; ``D_V`` ``(H, W)`` float32 is
    ``255 |frame - depicted|`` (Euclidean RGB, 8-bit units), ``255 sqrt(3)`` where the motion
    is not valid.  *flow* and *valid* replace the motion's (the half-size grid's, say).
    """
    from .motion import warp as warp_image

    if warp:
        flow = motion.backward if flow is None else flow
        valid = motion.valid if valid is None else valid
        depicted = np.clip(warp_image(depicted, flow, interpolation="cubic"), 0, 1)
    diff = frame - depicted
    d = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff)) * np.float32(255.0)
    if warp:
        d[~valid] = MAX_DIFFERENCE
    return d.astype(np.float32, copy=False), depicted


def is_ink(strokes) -> bool:
    """Whether every stroke is drawn in one colour (pen and ink), not the image's."""
    return bool(len(strokes)) and float(np.ptp(strokes.color, axis=0).max()) < 1e-3


def carry_strokes(strokes, motion, visible_fraction: float = 0.5, max_stretch=None):
    """*strokes* of frame t-1 carried into frame t: control points moved by the forward flow;
    dropped are strokes occluded at more than ``1 - visible_fraction`` of their points (a point
    that lands in the frame where ``valid_forward`` is False), strokes whose points all left
    the frame by more than their radius and, given *max_stretch*, strokes whose extent the
    flow stretched or squeezed by more than that factor (:func:`stretch`)."""
    if not len(strokes):
        return strokes
    moved, visible = move_points(motion, strokes.points)
    h, w = motion.shape
    x, y = moved[:, 0], moved[:, 1]
    counts = np.diff(strokes.offsets)
    r = np.repeat(strokes.radius, counts) + np.float32(1.0)  # + anti-aliasing
    inside = (x > -r) & (x < w - 1 + r) & (y > -r) & (y < h - 1 + r)
    starts = strokes.offsets[:-1]
    seen = seen_share(moved, visible, strokes.offsets, motion.shape)
    keep = (seen >= visible_fraction) & (np.add.reduceat(inside.astype(np.int64), starts) > 0)
    carried = strokes.replace(points=moved)
    if max_stretch is not None:
        keep &= stretch(strokes, carried) <= max_stretch
    return carried if keep.all() else carried.select(keep)


def seen_share(moved: np.ndarray, visible: np.ndarray, offsets: np.ndarray,
               shape) -> np.ndarray:
    """Each stroke's share of control points not occluded, from its points *moved* into the
    frame of *shape* and whether their content stays *visible* there: a point that lands in
    the frame where the flow's forward-backward check fails is occluded; one that leaves the
    frame is not (that part is unseen)."""
    h, w = shape
    x, y = moved[:, 0], moved[:, 1]
    in_frame = (x >= 0) & (x <= w - 1) & (y >= 0) & (y <= h - 1)
    occluded = in_frame & ~visible
    return 1.0 - np.add.reduceat(occluded.astype(np.float64), offsets[:-1]) / np.diff(offsets)


def move_points(motion, points) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`~.motion.Motion.move_points` (``p + forward[p]``, bilinear; whether the point's
    content stays visible and it lands in the frame) with OpenCV's remap sampling the flow:
    several times faster on the tens of thousands of control points of a painting (its
    weights are fixed point, in 1/32 px: the flow differs by at most a thirty-second of its
    change across a pixel)."""
    import cv2

    p = np.asarray(points, dtype=np.float32).reshape(-1, 2)
    h, w = motion.shape
    n = len(p)
    if not n:  # (remap refuses an empty map)
        return p.copy(), np.zeros(0, bool)
    x = np.clip(p[:, 0], 0, w - 1)
    y = np.clip(p[:, 1], 0, h - 1)
    cols = 1024  # remap's maps must be below 32767 on a side
    rows = -(-n // cols)
    mx, my = np.zeros(rows * cols, np.float32), np.zeros(rows * cols, np.float32)
    mx[:n], my[:n] = x, y
    f = cv2.remap(motion.forward, mx.reshape(rows, cols), my.reshape(rows, cols),
                  cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).reshape(-1, 2)[:n]
    moved = p + f
    near = motion.valid_forward[np.rint(y).astype(np.intp), np.rint(x).astype(np.intp)]
    inside = (moved[:, 0] >= 0) & (moved[:, 0] <= w - 1) & (moved[:, 1] >= 0) & \
        (moved[:, 1] <= h - 1)
    return moved, near & inside


_CODE_MULT = np.uint64(0x9E3779B97)  # odd: i -> i * mult mod 2^36 is a bijection
_CODE_MASK = np.uint64((1 << 36) - 1)   # 12 bits in each of R, G, B
_CODE_INVERSE = np.uint64(pow(int(_CODE_MULT), -1, 1 << 36))  # code -> i, mod 2^36


def _top_strokes(strokes) -> np.ndarray:
    """Which strokes are on top at some pixel of a flat render coloured by stroke code.

    Codes are scattered over 2^36 values, so that the blends of anti-aliased edges (with each
    other and with the code-0 background) read as no stroke, almost surely.
    """
    from ..strokes.render import RenderParams, rasterize

    n = len(strokes)
    code = (np.arange(1, n + 1, dtype=np.uint64) * _CODE_MULT) & _CODE_MASK
    digits = np.stack([code & np.uint64(4095), code >> np.uint64(12) & np.uint64(4095),
                       code >> np.uint64(24)], axis=1)
    flat = strokes.replace(color=digits.astype(np.float64) / 4095.0, opacity=1.0,
                           radius=np.maximum(strokes.radius, 1.0))
    img = rasterize(flat, RenderParams(brush_texture=False), canvas=0.0).image
    d = np.rint(img.reshape(-1, 3).astype(np.float64) * 4095.0).astype(np.uint64)
    seen = d[:, 0] | d[:, 1] << np.uint64(12) | d[:, 2] << np.uint64(24)
    # the stroke (i + 1) whose code a pixel shows, by the multiplier's inverse: exactly the
    # codes that equal a stroke's (a lookup of the pixels' distinct codes cost a sort)
    i = (seen * _CODE_INVERSE) & _CODE_MASK
    top = np.zeros(n + 1, bool)
    top[i[i <= np.uint64(n)]] = True
    return top[1:]


def hidden_strokes(strokes, depth: int = 2) -> np.ndarray:
    """Bool ``(n,)``: strokes covered at least *depth* times over everywhere (depth peeling)."""
    hidden = np.ones(len(strokes), bool)
    rest = np.arange(len(strokes))
    for _ in range(depth):
        if not rest.size:
            break
        top = _top_strokes(strokes.select(rest))
        hidden[rest[top]] = False
        rest = rest[~top]
    return hidden


def numbered(strokes, first_id: int, first_order: float):
    """*strokes* with ids and order keys counting up from the given ones (order kept)."""
    rank = np.empty(len(strokes), np.float64)
    rank[strokes.painting_order()] = np.arange(len(strokes))
    return strokes.replace(id=first_id + np.arange(len(strokes), dtype=np.int64),
                           order=first_order + rank)


def stroke_samples(strokes):
    """Points along every stroke's control polygon, at most ``max(r, 1)`` pixels apart (and
    each stroke's last point): ``(x, y, half side of the box, owner)``, sorted by owner."""
    pts = strokes.points.astype(np.float64)
    counts = np.diff(strokes.offsets)
    owner = np.repeat(np.arange(len(strokes)), counts)
    step = np.maximum(strokes.radius.astype(np.float64), 1.0)
    seg = np.flatnonzero(owner[1:] == owner[:-1])  # segment i: point i to point i + 1
    d = pts[seg + 1] - pts[seg]
    k = np.maximum(np.ceil(np.hypot(d[:, 0], d[:, 1]) / step[owner[seg]]), 1).astype(np.intp)
    t = np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)
    frac = (t / np.repeat(k, k))[:, None]
    which = np.repeat(seg, k)
    xy = np.concatenate([pts[which] + frac * (pts[which + 1] - pts[which]),
                         pts[strokes.offsets[1:] - 1]])
    sid = np.concatenate([owner[which], np.arange(len(strokes))])
    order = np.argsort(sid, kind="stable")
    sid = sid[order]
    return xy[order, 0], xy[order, 1], step[sid], sid


def stroke_tests(strokes, maps, thresholds, share: float = 0.0, along=None) -> np.ndarray:
    """Bool ``(n,)``: whether more than *share* of the places along each of *strokes* (0:
    some place) pass every test -- the mean
    of each ``(H, W)`` map of *maps* (the strokes' canvas size) over a box of side
    ``2 max(r, 1)`` centred there above its threshold of *thresholds* (the paper's test of a
    region M, with M the stroke's footprint, sampled along its control polygon by
    :func:`stroke_samples`; *along*: those places, if already made)."""
    import cv2

    n = len(strokes)
    if not n:
        return np.zeros(0, bool)
    x, y, r, sid = stroke_samples(strokes) if along is None else along
    h, w = maps[0].shape
    x0 = np.clip(np.floor(x - r), 0, w - 1).astype(np.intp)
    x1 = np.clip(np.floor(x + r) + 1, x0 + 1, w).astype(np.intp)
    y0 = np.clip(np.floor(y - r), 0, h - 1).astype(np.intp)
    y1 = np.clip(np.floor(y + r) + 1, y0 + 1, h).astype(np.intp)
    area = (x1 - x0) * (y1 - y0)
    passed = np.ones(len(sid), bool)
    for m, t in zip(maps, thresholds):
        ii = cv2.integral(np.asarray(m, np.float64))
        passed &= (ii[y1, x1] - ii[y0, x1] - ii[y1, x0] + ii[y0, x0]) > t * area
    starts = np.searchsorted(sid, np.arange(n))
    if share <= 0:
        return np.maximum.reduceat(passed, starts)
    counts = np.diff(np.append(starts, len(sid)))
    return np.add.reduceat(passed.astype(np.int64), starts) > share * counts


def half_image(img: np.ndarray) -> np.ndarray:
    """*img* on the half-size grid (``ceil(h / 2) x ceil(w / 2)``, area average), the grid
    of :func:`~._stroke_video.half_size`."""
    import cv2

    h, w = img.shape[:2]
    return cv2.resize(img, ((w + 1) // 2, (h + 1) // 2), interpolation=cv2.INTER_AREA)


def half_flow(motion) -> tuple[np.ndarray, np.ndarray]:
    """The motion's backward flow and validity on the half-size grid (every other pixel, the
    flow halved)."""
    back = np.ascontiguousarray(motion.backward[::2, ::2] * np.float32(0.5))
    return back, np.ascontiguousarray(motion.valid[::2, ::2])


def clip_strokes(strokes, keep, first_id: int, reach: bool = True):
    """*strokes* cut to the pixels of *keep* ``(H, W)`` bool: each stroke becomes the runs of
    its consecutive control points that lie on *keep* and their neighbours along the stroke
    (two points at least); a stroke's first
    run keeps its id and order, further runs take new ids counting up from *first_id*.
    Returns the pieces and the next free id.  Line art is repainted region by region this way:
    the lines outside cut to the outside, the fresh ones to the inside, so the two hatchings
    meet without a seam of doubled or missing lines."""
    from ..strokes.model import StrokeSet

    n = len(strokes)
    if not n:
        return strokes, first_id
    h, w = keep.shape
    p = strokes.points
    ix = np.clip(np.rint(p[:, 0]).astype(np.intp), 0, w - 1)
    iy = np.clip(np.rint(p[:, 1]).astype(np.intp), 0, h - 1)
    on = keep[iy, ix]
    if on.all():
        return strokes, first_id
    first = np.zeros(len(p), bool)
    first[strokes.offsets[:-1]] = True
    last = np.zeros(len(p), bool)
    last[strokes.offsets[1:] - 1] = True
    # a run reaches one point past the edge of *keep*: the pieces on both sides overlap by a
    # segment at most, rather than leaving a gap of one
    ok = on.copy()
    if reach:
        ok[:-1] |= on[1:] & ~last[:-1]
        ok[1:] |= on[:-1] & ~first[1:]
    start = ok & (first | ~np.roll(ok, 1))
    run = np.cumsum(start) - 1                       # run of each point (valid where ok)
    owner = np.repeat(np.arange(n), np.diff(strokes.offsets))
    pts_idx = np.flatnonzero(ok)
    counts = np.bincount(run[pts_idx], minlength=int(start.sum()))
    good = counts >= 2
    if not good.any():
        return StrokeSet.empty(strokes.shape, background=tuple(strokes.background)), first_id
    keep_pt = pts_idx[good[run[pts_idx]]]
    run_owner = owner[np.flatnonzero(start)][good]
    offsets = np.concatenate([[0], np.cumsum(counts[good])]).astype(np.int64)
    again = np.zeros(len(run_owner), bool)
    again[1:] = run_owner[1:] == run_owner[:-1]      # a stroke's second, third... run
    ids = strokes.id[run_owner].astype(np.int64)
    ids[again] = first_id + np.arange(int(again.sum()))
    out = StrokeSet(p[keep_pt], offsets, strokes.radius[run_owner], strokes.color[run_owner],
                    strokes.opacity[run_owner], shape=strokes.shape,
                    order=strokes.order[run_owner], id=ids, curve=strokes.curve[run_owner],
                    background=tuple(strokes.background))
    return out, first_id + int(again.sum())


def stretch(before, after) -> np.ndarray:
    """``(n,)`` how much carrying changed each stroke's extent (its path length plus its
    radius): the larger of the ratio and its inverse (1: unchanged)."""
    from ._stroke_video import path_lengths

    a = path_lengths(before) + before.radius
    b = path_lengths(after) + after.radius
    r = np.maximum(b, 1e-6) / np.maximum(a, 1e-6)
    return np.maximum(r, 1.0 / r)


def stroke_fit(strokes, lowpassed, error, along=None) -> tuple[np.ndarray, np.ndarray]:
    """Per stroke: how far its colour is from *lowpassed* (the frame low-passed, ``(H, W,
    3)``), and the mean of *error* ``(H, W)`` (the carried painting's), both over the points
    along it (:func:`stroke_samples`, nearest pixel; largest channel difference): whether painting
    the stroke would show the frame better than what is there."""
    n = len(strokes)
    if not n:
        return np.zeros(0), np.zeros(0)
    x, y, _, sid = stroke_samples(strokes) if along is None else along
    h, w = error.shape
    ix = np.clip(np.rint(x).astype(np.intp), 0, w - 1)
    iy = np.clip(np.rint(y).astype(np.intp), 0, h - 1)
    own = largest_channel(np.abs(lowpassed[iy, ix] - strokes.color[sid])).astype(np.float64)
    starts = np.searchsorted(sid, np.arange(n))
    counts = np.diff(np.append(starts, len(sid)))
    return (np.add.reduceat(own, starts) / counts,
            np.add.reduceat(error[iy, ix].astype(np.float64), starts) / counts)
