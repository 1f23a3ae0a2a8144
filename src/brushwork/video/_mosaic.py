"""Several boxes of a frame painted in one call: the boxes' crops packed side by side into one
picture (a mosaic), painted once, its strokes sent back to the boxes they are anchored in.

The generic carried painters (:mod:`._carried`) repaint a frame only in boxes around the
places that need it; painted one call a box, a frame of Big Buck Bunny at 640 x 272 cost
12-27 calls of the painter, each paying its setup (orientation fields, analysis, the
rasterizer's tables), so repainting a fifth of the frame cost as much as painting all of it.
Packed into one picture, the painter's setup is paid once and its cost is the boxes' area.

Each crop is surrounded by ``pad`` pixels of its own border, replicated (what the painter
sees at the border of a crop painted alone), so a painter's blurs and gradients near a box's
edge do not read the neighbouring crop.
"""

from __future__ import annotations

import numpy as np

from ..strokes.model import StrokeSet

MOSAIC_PAD = 8  # px of replicated border around each crop (a painter's blurs, gradients)

__all__ = ["MOSAIC_PAD", "pack", "mosaic", "boxes_picture", "unpack_strokes_to_boxes"]


def boxes_picture(frame: np.ndarray, boxes, pad: int) -> tuple[np.ndarray, list]:
    """The picture to paint for *boxes* of *frame* and where each box's crop lies in it:
    the crop itself for one box, else the :func:`mosaic` of a :func:`pack`."""
    if len(boxes) == 1:
        y0, x0, y1, x1 = boxes[0]
        return np.ascontiguousarray(frame[y0:y1, x0:x1]), [(0, 0)]
    shape, places = pack(boxes, frame.shape[1], pad)
    return mosaic(frame, boxes, places, shape, pad), places


def pack(boxes, width: int, pad: int) -> tuple[tuple[int, int], list[tuple[int, int]]]:
    """Shelf packing of *boxes* ``(y0, x0, y1, x1)``, each with *pad* pixels around it, in
    rows at most *width* wide (wider if a box is; narrower where that leaves less of the
    mosaic empty, since the painter pays for its whole area): the mosaic's ``(height,
    width)`` and where each box's crop lies in it, ``(row, column)`` of its top left
    pixel."""
    sizes = [(y1 - y0 + 2 * pad, x1 - x0 + 2 * pad) for y0, x0, y1, x1 in boxes]
    widest = max(w for _, w in sizes)
    best = None
    for cap in np.unique(np.linspace(widest, max(width, widest), 8).astype(int)).tolist():
        shape, places = _shelves(sizes, cap)
        if best is None or shape[0] * shape[1] < best[0][0] * best[0][1]:
            best = shape, places
    return best[0], [(r + pad, c + pad) for r, c in best[1]]


def _shelves(sizes, width: int):
    """:func:`pack` in rows of at most *width* (every size at most that wide)."""
    places = [(0, 0)] * len(sizes)
    top = x = shelf = 0
    for i in sorted(range(len(sizes)), key=lambda i: (-sizes[i][0], i)):  # tall ones first
        h, w = sizes[i]
        if x + w > width:  # a new shelf under the last one
            top, x, shelf = top + shelf, 0, 0
        places[i] = (top, x)
        x, shelf = x + w, max(shelf, h)
    used = max(c + sizes[i][1] for i, (_, c) in enumerate(places))
    return (top + shelf, used), places


def mosaic(frame: np.ndarray, boxes, places, shape, pad: int) -> np.ndarray:
    """The crops of *frame* in *boxes* laid at *places* (:func:`pack`) on a canvas of *shape*,
    each surrounded by *pad* pixels of its replicated border (the rest of the canvas black)."""
    import cv2

    out = np.zeros((*shape, *frame.shape[2:]), frame.dtype)
    empty = np.ones(shape, np.uint8)
    for (y0, x0, y1, x1), (r, c) in zip(boxes, places):
        crop = cv2.copyMakeBorder(np.ascontiguousarray(frame[y0:y1, x0:x1]), pad, pad, pad, pad,
                                  cv2.BORDER_REPLICATE)
        out[r - pad:r + y1 - y0 + pad, c - pad:c + x1 - x0 + pad] = crop
        empty[r - pad:r + y1 - y0 + pad, c - pad:c + x1 - x0 + pad] = 0
    if empty.any():
        # the rest takes the colour of the nearest painted pixel (the crops' borders carried
        # on): a black gap would be a strong edge beside every crop, and painters orient
        # their strokes in flat places by the strong edges around (interpolated orientation)
        _, label = cv2.distanceTransformWithLabels(empty, cv2.DIST_L2, 3,
                                                   labelType=cv2.DIST_LABEL_PIXEL)
        ys, xs = np.nonzero(empty == 0)  # the labels number the zero pixels in this order
        at = np.zeros(int(label.max()) + 1, np.intp)
        at[label[ys, xs]] = ys * shape[1] + xs
        flat = out.reshape(shape[0] * shape[1], -1)
        flat[:] = flat[at[label.ravel()]]
    return out


def unpack_strokes_to_boxes(strokes: StrokeSet, boxes, places, shape) -> StrokeSet:
    """The strokes of a painting of the mosaic whose anchor (mean control point) lies in one of
    the crops, moved by that crop's offset onto the frame's canvas of *shape* (strokes anchored
    in the padding or between crops are dropped: a box painted alone has none there)."""
    from ._stroke_video import anchors

    if not len(strokes):
        return StrokeSet.empty(shape, background=tuple(strokes.background))
    xy = anchors(strokes)
    tile = np.full(len(strokes), -1, np.int64)
    for k, ((y0, x0, y1, x1), (r, c)) in enumerate(zip(boxes, places)):
        on = (xy[:, 0] >= c - 0.5) & (xy[:, 0] < c + x1 - x0 - 0.5) & \
             (xy[:, 1] >= r - 0.5) & (xy[:, 1] < r + y1 - y0 - 0.5)
        tile[on & (tile < 0)] = k
    keep = np.flatnonzero(tile >= 0)
    s = strokes.select(keep)
    shift = np.array([(x0 - c, y0 - r) for (y0, x0, _, _), (r, c) in zip(boxes, places)],
                     np.float32).reshape(-1, 2)
    move = np.repeat(shift[tile[keep]], np.diff(s.offsets), axis=0)
    return StrokeSet(s.points + move, s.offsets, s.radius, s.color, s.opacity, shape=shape,
                     order=s.order, id=np.arange(len(s)), curve=s.curve,
                     background=s.background)
