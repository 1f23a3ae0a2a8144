"""The stroke model: :class:`StrokeSet`, a structure of arrays read by the renderer and SVG export.

Every painter of Part I (Haeberli, Litwinowicz, moments, Hertzmann 1998, relaxation, pen and
ink) produces a :class:`StrokeSet`; :func:`~brushwork.strokes.render.render_strokes` paints it
and :func:`~brushwork.strokes.svg.to_svg` writes it as vector paths.  The arrays:

``points``   ``(P, 2)`` float32 control points ``x, y`` of all strokes, one after another;
``offsets``  ``(n + 1,)`` int64: stroke ``i`` owns ``points[offsets[i]:offsets[i + 1]]``;
``radius``   ``(n,)`` float32 brush radius in pixels (half the stroke width);
``color``    ``(n, 3)`` float32 sRGB colour in [0, 1];
``opacity``  ``(n,)`` float32 in [0, 1];
``order``    ``(n,)`` float64 painting-order key (smaller first; ties keep array order);
``id``       ``(n,)`` int64, unique, >= 0: a stroke's identity across edits and video frames
             (it also seeds the stroke's bristle texture, so an edited set keeps its looks);
``curve``    ``(n,)`` uint8 index into :data:`CURVES`: ``polyline``, ``catmull-rom``, ``bspline``.

Coordinates are in pixels with pixel centres on integers (NumPy/OpenCV indexing: control point
``(x, y)`` lies on ``image[y, x]``); the canvas spans ``[-0.5, width - 0.5]``.  A StrokeSet also
carries the canvas size, a background colour and a free ``meta`` dict (technique, parameters,
seed) saved with it.

A StrokeSet is immutable: its arrays are read-only and every method returns a new set.  Painters
collect a layer's strokes in lists and build it once (:meth:`StrokeSet.from_lists`), or build the
arrays directly.  :meth:`to_json`/:meth:`from_json` round-trip exactly (float32 values are written
with the fewest decimals that read back bit for bit), so the same JSON and the same render seed
give the same picture.  The file is written atomically by :func:`write_text_atomic`, which words the errors of
:func:`brushwork.io.atomic.atomic_write_text` (that module imports only the standard library,
so the stroke room still imports cheaply).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, ParameterError
from ..io.atomic import atomic_write_text
from .curves import CURVES, bezier_segments

__all__ = ["StrokeSet", "CURVES", "write_text_atomic"]

FORMAT, VERSION = "brushwork-strokes", 1
_FIELDS = ("points", "offsets", "radius", "color", "opacity", "order", "id", "curve")


def _curve_codes(curve, n: int) -> np.ndarray:
    if isinstance(curve, str):
        if curve not in CURVES:
            raise ParameterError(f"curve must be one of {', '.join(CURVES)}, got {curve!r}")
        return np.full(n, CURVES.index(curve), np.uint8)
    arr = np.asarray(curve)
    if arr.dtype.kind in "US":
        bad = sorted(set(arr.tolist()) - set(CURVES))
        if bad:
            raise ParameterError(f"curve must be one of {', '.join(CURVES)}, got {bad[0]!r}")
        names, inverse = np.unique(arr, return_inverse=True)
        arr = np.array([CURVES.index(c) for c in names.tolist()], np.uint8)[inverse.reshape(-1)]
    elif arr.dtype.kind in "iu" and arr.size and (arr.min() < 0 or arr.max() >= len(CURVES)):
        raise ParameterError(f"curve codes must be in 0..{len(CURVES) - 1}")
    elif arr.dtype.kind not in "iu" and arr.size:
        raise ParameterError("curve must be a name, a sequence of names or of codes")
    return np.broadcast_to(arr.astype(np.uint8), (n,)).copy()


def _distinct(ids: np.ndarray) -> bool:
    """Whether the non-negative integers *ids* are all different: counted by ``bincount``
    where they are not much larger than their number (the ids of carried and repainted
    strokes: 0.2 ms for 60 000, where ``np.unique`` took 25 ms, on every StrokeSet the
    stroke video methods make of them), the larger ones sorted."""
    limit = 8 * ids.size + 4096
    if int(ids.max()) <= limit:
        return int(np.bincount(ids).max()) <= 1
    small = ids <= limit  # counted; the large ones (video's gap dabs, 2^40 on) sorted
    return int(np.bincount(ids[small]).max(initial=0)) <= 1 and \
        bool((np.diff(np.sort(ids[~small])) > 0).all())


def _per_stroke(name: str, value, n: int, dtype, width: int | None = None) -> np.ndarray:
    shape = (n,) if width is None else (n, width)
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=np.float64), shape)
    except (ValueError, TypeError):
        raise ParameterError(f"{name} must be a number or one value per stroke (shape {shape}), "
                             f"got shape {np.shape(value)}") from None
    if not np.isfinite(arr).all():
        raise ParameterError(f"{name} must be finite")
    return arr.astype(dtype)


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.ascontiguousarray(arr)
    arr.flags.writeable = False
    return arr


def _checked_geometry(points, offsets) -> tuple[np.ndarray, np.ndarray]:
    """Control points ``(m, 2)`` float32 and stroke starts ``(n + 1,)`` int64, checked."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2) if np.size(points) else np.zeros((0, 2))
    off = np.asarray(offsets)
    if off.ndim != 1 or off.size < 1 or off.dtype.kind not in "iu":
        raise ParameterError("offsets must be a 1-D integer array of n + 1 stroke starts")
    off = off.astype(np.int64)
    n = off.size - 1
    if off[0] != 0 or off[-1] != len(pts) or (n and np.any(np.diff(off) < 1)):
        raise ParameterError(f"offsets must start at 0, end at the number of points ({len(pts)}) "
                             "and give every stroke at least one point")
    if not np.isfinite(pts).all():
        raise ParameterError("points must be finite")
    return _frozen(pts.astype(np.float32)), _frozen(off)


def _checked_radius(radius, n: int) -> np.ndarray:
    rad = _per_stroke("radius", radius, n, np.float32)
    if n and not (rad.min() > 0):
        raise ParameterError(f"radius must be > 0, got {rad.min()!r}")
    return _frozen(rad)


def _unit(name: str, width: int | None = None):
    def check(value, n: int) -> np.ndarray:
        arr = _per_stroke(name, value, n, np.float32, width)
        if arr.size and (arr.min() < 0 or arr.max() > 1):
            raise ParameterError(f"{name} must be in [0, 1], got values in "
                                 f"[{arr.min():g}, {arr.max():g}]")
        return _frozen(arr)
    return check


def _checked_ids(id, n: int) -> np.ndarray:
    ids = np.asarray(id)
    if ids.shape != (n,) or (n and ids.dtype.kind not in "iu"):
        raise ParameterError(f"id must be {n} integers, got shape {ids.shape} ({ids.dtype})")
    ids = ids.astype(np.int64)
    # increasing ids (the usual case) are unique without counting them
    if n and (ids.min() < 0 or (not (np.diff(ids) > 0).all() and not _distinct(ids))):
        raise ParameterError("id must be unique non-negative integers")
    return _frozen(ids)


def _checked_background(background) -> np.ndarray:
    bg = _per_stroke("background", background, 1, np.float32, 3)[0]
    if bg.min() < 0 or bg.max() > 1:
        raise ParameterError(f"background must be an RGB colour in [0, 1], got {tuple(bg.tolist())}")
    return _frozen(bg)


# each per-stroke field's check: (value, number of strokes) -> its frozen array
_CHECKS = {"radius": _checked_radius, "color": _unit("color", 3), "opacity": _unit("opacity"),
           "order": lambda v, n: _frozen(_per_stroke("order", v, n, np.float64)),
           "id": _checked_ids, "curve": lambda v, n: _frozen(_curve_codes(v, n))}


class StrokeSet:
    """A painting: ``n`` brush strokes as parallel arrays (see the module docstring).

    Parameters
    ----------
    points : array_like, ``(P, 2)``
        Control points of all strokes, ``x`` then ``y``, in pixels.
    offsets : array_like, ``(n + 1,)``
        Start of each stroke in *points*; ``offsets[0] == 0``, ``offsets[-1] == P``, each stroke
        has at least one point (a single point paints a round dab).
    radius, opacity : float or array_like ``(n,)``
        Brush radius in pixels (> 0) and opacity in [0, 1].
    color : array_like, ``(3,)`` or ``(n, 3)``
        sRGB colours in [0, 1].
    shape : (int, int)
        Canvas ``(height, width)`` in pixels.
    order : array_like ``(n,)``, optional
        Painting-order keys; default ``0, 1, ..., n - 1``.
    id : array_like ``(n,)``, optional
        Unique non-negative stroke ids; default ``0, 1, ..., n - 1``.
    curve : str, or sequence of str / codes
        Curve through the control points, per stroke or for all; default ``"bspline"``.
    background : (float, float, float)
        Canvas colour used by the renderer when no canvas is given; default white.
    meta : mapping, optional
        JSON-serialisable information saved with the strokes (technique, parameters, seed).

    Raises
    ------
    ParameterError
        Inconsistent lengths, non-finite values, radius <= 0, colour or opacity outside [0, 1],
        duplicate ids, unknown curve kind.
    """

    __slots__ = (*_FIELDS, "height", "width", "background", "meta")

    def __init__(self, points, offsets, radius, color, opacity=1.0, *, shape, order=None, id=None,
                 curve="bspline", background=(1.0, 1.0, 1.0), meta: Mapping[str, Any] | None = None):
        pts, off = _checked_geometry(points, offsets)
        n = off.size - 1
        try:
            h, w = (int(v) for v in shape)
        except (TypeError, ValueError):
            raise ParameterError(f"shape must be (height, width), got {shape!r}") from None
        if h < 1 or w < 1 or h > 1 << 16 or w > 1 << 16:
            raise ParameterError(f"shape must be positive and at most 65536, got {(h, w)}")
        fields = {"radius": radius, "color": color, "opacity": opacity,
                  "order": np.arange(n, dtype=np.float64) if order is None else order,
                  "id": np.arange(n, dtype=np.int64) if id is None else id, "curve": curve}
        self.points, self.offsets = pts, off
        for k, v in fields.items():
            setattr(self, k, _CHECKS[k](v, n))
        self.height, self.width = h, w
        self.background = _checked_background(background)
        self.meta = dict(meta or {})

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_lists(cls, points: Sequence, radius, color, opacity=1.0, *, shape, **kw) -> "StrokeSet":
        """Build from one ``(m_i, 2)`` array (or list of ``(x, y)``) of control points per stroke."""
        arrays = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in points]
        counts = np.array([len(a) for a in arrays], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        pts = np.concatenate(arrays) if arrays else np.zeros((0, 2))
        return cls(pts, offsets, radius, color, opacity, shape=shape, **kw)

    @classmethod
    def empty(cls, shape, *, background=(1.0, 1.0, 1.0), meta=None) -> "StrokeSet":
        """A blank canvas of *shape* with no strokes."""
        return cls(np.zeros((0, 2)), [0], [], np.zeros((0, 3)), [], shape=shape,
                   background=background, meta=meta)

    def _fields(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in _FIELDS}

    def _make(self, **fields) -> "StrokeSet":
        f = self._fields()
        f.update(fields)
        pts, off = f.pop("points"), f.pop("offsets")
        return StrokeSet(pts, off, f.pop("radius"), f.pop("color"), f.pop("opacity"),
                         shape=self.shape, background=self.background, meta=self.meta, **f)

    def replace(self, **fields) -> "StrokeSet":
        """A copy with whole arrays replaced, e.g. ``s.replace(color=new)`` (validated again).

        Accepts ``points``, ``offsets``, ``radius``, ``color``, ``opacity``, ``order``, ``id``,
        ``curve``, ``background``, ``meta``.
        """
        extra = {k: fields.pop(k) for k in ("background", "meta") if k in fields}
        unknown = set(fields) - set(_FIELDS)
        if unknown:
            raise ParameterError(f"unknown StrokeSet field {sorted(unknown)[0]!r}; fields are: "
                                 f"{', '.join(_FIELDS)}, background, meta")
        # only what is replaced is checked: the rest was when this set was made (checking
        # every field again cost 4 ms a frame of the carried stroke methods at 640 x 272)
        s = object.__new__(StrokeSet)
        s.points, s.offsets = self.points, self.offsets
        if "points" in fields or "offsets" in fields:
            s.points, s.offsets = _checked_geometry(fields.pop("points", self.points),
                                                    fields.pop("offsets", self.offsets))
        n = s.offsets.size - 1
        for k in _FIELDS[2:]:
            if k in fields:
                setattr(s, k, _CHECKS[k](fields[k], n))
            elif n != len(self):
                raise ParameterError(f"{n} strokes need a new {k} too (this set has {len(self)})")
            else:
                setattr(s, k, getattr(self, k))
        s.height, s.width = self.height, self.width
        s.background = _checked_background(extra["background"]) if "background" in extra \
            else self.background
        s.meta = dict(extra.get("meta", self.meta) or {})
        return s

    def append(self, points: Sequence, radius, color, opacity=1.0, *, order=None, id=None,
               curve="bspline") -> "StrokeSet":
        """A copy with more strokes at the end; new ids and order keys continue after the largest."""
        new = StrokeSet.from_lists(points, radius, color, opacity, shape=self.shape, curve=curve)
        k = len(new)
        start_id = int(self.id.max()) + 1 if len(self) else 0
        start_order = float(self.order.max()) + 1.0 if len(self) else 0.0
        new = new.replace(order=start_order + np.arange(k) if order is None else order,
                          id=start_id + np.arange(k) if id is None else id)
        return StrokeSet.concatenate([self, new])

    @classmethod
    def concatenate(cls, sets: Sequence["StrokeSet"], *, renumber: bool = False) -> "StrokeSet":
        """Join sets painted on the same canvas (background and meta of the first).

        With ``renumber=True`` ids become ``0 .. n - 1``; otherwise they must not collide.
        """
        if not sets:
            raise ParameterError("concatenate needs at least one StrokeSet")
        shapes = {s.shape for s in sets}
        if len(shapes) != 1:
            raise ParameterError(f"cannot concatenate StrokeSets of different canvas sizes {sorted(shapes)}")
        first = sets[0]
        pts = np.concatenate([s.points for s in sets])
        counts = np.concatenate([np.diff(s.offsets) for s in sets])
        f = {k: np.concatenate([getattr(s, k) for s in sets]) for k in _FIELDS[2:]}
        if renumber:
            f["id"] = np.arange(len(counts), dtype=np.int64)
        elif f["id"].size and not _distinct(f["id"]):  # (ids of StrokeSets: non-negative)
            raise ParameterError("concatenated StrokeSets share stroke ids; pass renumber=True")
        return first._trusted(pts, np.concatenate([[0], np.cumsum(counts)]).astype(np.int64), f)

    def _trusted(self, points, offsets, fields) -> "StrokeSet":
        """A set of this one's canvas, background and meta from arrays taken from validated
        StrokeSets (selected, joined), without validating them again: checking every value
        of every field cost more than the selection itself on sets carried through video."""
        s = object.__new__(StrokeSet)
        s.points = _frozen(np.asarray(points, np.float32))
        s.offsets = _frozen(np.asarray(offsets, np.int64))
        for k, dtype in (("radius", np.float32), ("color", np.float32), ("opacity", np.float32),
                         ("order", np.float64), ("id", np.int64), ("curve", np.uint8)):
            setattr(s, k, _frozen(np.asarray(fields[k], dtype)))
        s.height, s.width = self.height, self.width
        s.background, s.meta = self.background, dict(self.meta)
        return s

    def select(self, index) -> "StrokeSet":
        """The strokes picked by a boolean mask ``(n,)`` or an integer index array, in that order."""
        idx = np.asarray(index)
        if idx.dtype == bool:
            if idx.shape != (len(self),):
                raise ParameterError(f"mask must have shape ({len(self)},), got {idx.shape}")
            idx = np.flatnonzero(idx)
        elif idx.size and idx.dtype.kind not in "iu":
            raise ParameterError("select needs a boolean mask or integer indices")
        idx = idx.astype(np.int64).reshape(-1)
        if idx.size and (idx.min() < -len(self) or idx.max() >= len(self)):
            raise ParameterError(f"stroke index out of range for {len(self)} strokes")
        idx = idx % max(len(self), 1)
        counts = np.diff(self.offsets)[idx]
        starts = self.offsets[:-1][idx]
        take = np.repeat(starts - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts) + np.arange(counts.sum())
        f = {k: getattr(self, k)[idx] for k in _FIELDS[2:]}
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        if idx.size > 1 and not (np.diff(idx) > 0).all() and np.unique(idx).size != idx.size:
            return self._make(points=self.points[take], offsets=offsets, **f)  # refused: ids
        return self._trusted(self.points[take], offsets, f)

    def sorted(self) -> "StrokeSet":
        """The strokes in painting order (stable sort of ``order``)."""
        return self.select(self.painting_order())

    # ------------------------------------------------------------------ queries
    def __len__(self) -> int:
        return self.offsets.size - 1

    @property
    def shape(self) -> tuple[int, int]:
        """Canvas ``(height, width)``."""
        return (self.height, self.width)

    def painting_order(self) -> np.ndarray:
        """Indices of the strokes in the order they are painted."""
        return np.argsort(self.order, kind="stable")

    def stroke_points(self, i: int) -> np.ndarray:
        """Control points ``(m, 2)`` of stroke *i* (a read-only view)."""
        return self.points[self.offsets[i]:self.offsets[i + 1]]

    def curve_names(self) -> list[str]:
        """The curve kind of every stroke, by name."""
        return [CURVES[c] for c in self.curve.tolist()]

    def bounds(self) -> np.ndarray:
        """``(n, 4)`` float32 ``x0, y0, x1, y1`` bounding each stroke's paint.

        The box of the Bezier control points of the stroke's curve (a Bezier curve stays in
        their convex hull), grown by the radius plus half a pixel of anti-aliasing.
        """
        if not len(self):
            return np.zeros((0, 4), np.float32)
        control, seg_off = bezier_segments(self)
        flat = control.reshape(-1, 2)
        starts = seg_off[:-1] * 4
        lo = np.minimum.reduceat(flat, starts, axis=0)
        hi = np.maximum.reduceat(flat, starts, axis=0)
        r = self.radius[:, None].astype(np.float64) + 0.5
        return np.concatenate([lo - r, hi + r], axis=1).astype(np.float32)

    def __eq__(self, other) -> bool:
        if not isinstance(other, StrokeSet):
            return NotImplemented
        return (self.shape == other.shape and self.meta == other.meta
                and np.array_equal(self.background, other.background)
                and all(np.array_equal(getattr(self, k), getattr(other, k)) for k in _FIELDS))

    __hash__ = None  # mutable meta; compare with ==

    def __repr__(self) -> str:
        return (f"StrokeSet({len(self)} strokes, {len(self.points)} points, "
                f"canvas {self.height}x{self.width})")

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data (one object per stroke), as written by :meth:`to_json`."""
        pts = _short_floats(self.points).tolist()
        rad, opa = _short_floats(self.radius).tolist(), _short_floats(self.opacity).tolist()
        col = _short_floats(self.color).tolist()
        off, ids, order = self.offsets.tolist(), self.id.tolist(), self.order.tolist()
        names = self.curve_names()
        strokes = [{"id": ids[i], "order": order[i], "curve": names[i], "radius": rad[i],
                    "color": col[i], "opacity": opa[i], "points": pts[off[i]:off[i + 1]]}
                   for i in range(len(self))]
        return {"format": FORMAT, "version": VERSION, "height": self.height, "width": self.width,
                "background": _short_floats(self.background).tolist(), "meta": self.meta,
                "strokes": strokes}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "strokes") -> "StrokeSet":
        """Inverse of :meth:`to_dict`; raises InputError naming what is wrong."""
        if not isinstance(data, Mapping) or data.get("format") != FORMAT:
            raise InputError(f"{where}: not a brushwork stroke file (format must be {FORMAT!r})")
        if data.get("version") != VERSION:
            raise InputError(f"{where}: unsupported stroke file version {data.get('version')!r} "
                             f"(this brushwork reads version {VERSION})")
        strokes = data.get("strokes")
        if not isinstance(strokes, list):
            raise InputError(f"{where}: 'strokes' must be a list")
        cols: dict[str, list] = {k: [] for k in ("id", "order", "curve", "radius", "color", "opacity", "points")}
        for i, s in enumerate(strokes):
            if not isinstance(s, Mapping) or set(s) != set(cols):
                raise InputError(f"{where}: stroke {i} must have exactly the keys {', '.join(cols)}")
            for k in cols:
                cols[k].append(s[k])
        try:
            return cls.from_lists(
                cols["points"], np.array(cols["radius"], dtype=np.float64),
                np.array(cols["color"], dtype=np.float64).reshape(-1, 3),
                np.array(cols["opacity"], dtype=np.float64), shape=(data["height"], data["width"]),
                order=np.array(cols["order"], dtype=np.float64),
                id=np.array(cols["id"], dtype=np.int64), curve=cols["curve"],
                background=data.get("background", (1.0, 1.0, 1.0)), meta=data.get("meta") or {})
        except (ParameterError, KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: invalid stroke data: {exc}") from None

    def to_json_text(self) -> str:
        """The JSON document (one stroke per line)."""
        d = self.to_dict()
        strokes = d.pop("strokes")
        try:
            head = json.dumps(d, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"StrokeSet meta must be JSON-serialisable: {exc}") from None
        body = ",\n".join(json.dumps(s, separators=(",", ":")) for s in strokes)
        return head[:-1] + ', "strokes": [\n' + body + ("\n" if body else "") + "]}\n"

    @classmethod
    def from_json_text(cls, text: str, *, where: str = "strokes") -> "StrokeSet":
        """Parse :meth:`to_json_text` output."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"{where}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
        return cls.from_dict(data, where=where)

    def to_json(self, path) -> Path:
        """Write the strokes to *path* atomically; returns the path."""
        return write_text_atomic(path, self.to_json_text())

    @classmethod
    def from_json(cls, path) -> "StrokeSet":
        """Read a stroke file written by :meth:`to_json`."""
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"'{p}': cannot read stroke file ({exc.__class__.__name__}: {exc})") from None
        return cls.from_json_text(text, where=f"'{p}'")


def _short_floats(a: np.ndarray) -> np.ndarray:
    """float64 copies of float32 values whose ``repr`` has the fewest decimals that read back exactly.

    ``np.round(v, d)`` is ``rint(v * 10**d) / 10**d``, the double nearest to a decimal with *d*
    places, whose repr therefore has at most *d* places; the smallest *d* that converts back to
    the same float32 is kept.  Values needing more than 12 places keep their exact float64 value.
    """
    a32 = np.asarray(a, dtype=np.float32)
    exact = a32.astype(np.float64)
    out = exact.copy()
    todo = np.ones(a32.shape, dtype=bool)
    for d in range(13):
        r = np.round(exact, d)
        ok = todo & (r.astype(np.float32) == a32)
        out[ok] = r[ok]
        todo &= ~ok
        if not todo.any():
            break
    return out


def write_text_atomic(path, text: str) -> Path:
    """Write *text* (UTF-8) to *path* atomically (:func:`brushwork.io.atomic.atomic_write_text`).

    Raises
    ------
    InputError
        The folder does not exist, *path* is a folder, or writing is not permitted.
    """
    out = Path(path)
    if out.is_dir():
        raise InputError(f"'{out}': is a folder")
    if not out.parent.is_dir():
        raise InputError(f"'{out}': folder '{out.parent}' does not exist")
    try:
        return atomic_write_text(out, text)
    except OSError as exc:
        raise InputError(f"'{out}': cannot write ({exc.strerror or exc})") from None
