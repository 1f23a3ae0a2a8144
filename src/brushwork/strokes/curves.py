"""Stroke curves: every stroke as cubic Bezier segments, and those flattened to polylines.

Three curve kinds pass through or near a stroke's control points ``P_0 .. P_{m-1}``:

``polyline``
    Straight segments between consecutive control points.
``catmull-rom``
    Interpolating Catmull-Rom spline (the stroke model of Collomosse's OpenGL painter in the
    tutorial), *centripetal* parametrisation (knot spacing ``|P_{i+1} - P_i|^alpha`` with
    ``alpha = 0.5``, Yuksel, Schaefer & Keyser 2011): unlike the uniform one (``alpha = 0``)
    it never forms cusps or self-loops when control points are unevenly spaced, which greedy
    stroke growth produces.  The curve passes through every control point; the end tangents use
    mirrored phantom points ``2 P_0 - P_1`` and ``2 P_{m-1} - P_{m-2}``.  Centripetal
    Catmull-Rom is invariant under similarity transforms only (uniform also under affine ones).
``bspline``
    Approximating uniform cubic B-spline, as in Hertzmann (1998).  Mirrored phantom points
    ``2 P_0 - P_1`` and ``2 P_{m-1} - P_{m-2}`` extend the control polygon so that the curve
    starts at ``P_0`` and ends at ``P_{m-1}``, leaving along ``P_1 - P_0`` (with bare end points
    it would stop a sixth of a hop short); in between it smooths the control polygon, staying in
    the convex hull of its four nearest control points.  B-splines and polylines are affine
    invariant.

A stroke with one control point is a round dab; with two, every kind is the straight segment.
Each kind converts *exactly* into cubic Bezier segments (:func:`bezier_segments`), which SVG
export writes as ``C`` commands and :func:`sample_curves` flattens with an adaptive number of
pieces per segment (Wang's bound: ``k = ceil(sqrt(3/4 max|second difference| / tolerance))``
keeps the polyline within *tolerance* pixels of the curve).  Straight strokes thus cost one
segment, while curved ones get as many pieces as their bending needs.  The renderer flattens
with a tolerance of a sixteenth of the radius, between 0.05 and 0.25 px: the polyline's error
then stays far below what anti-aliasing can show, and wide strokes do not pay for pieces thinner
than a pixel.  Both conversions run in parallel numba kernels over the strokes
(``_curves_kernels.curve_segment`` holds the maths of the three kinds).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError

if TYPE_CHECKING:  # the model imports this module (for CURVES and bounds), never the reverse
    from .model import StrokeSet

__all__ = ["CURVES", "bezier_segments", "sample_curves", "stroke_lengths", "evaluate_bezier",
           "flattening_tolerance", "polylines"]

CURVES = ("polyline", "catmull-rom", "bspline")
"""The curve kinds, by their code in ``StrokeSet.curve`` (the kernels use the same numbers)."""
POLYLINE, CATMULL_ROM, BSPLINE = (CURVES.index(k) for k in ("polyline", "catmull-rom", "bspline"))
MIN_TOLERANCE, MAX_TOLERANCE = 0.05, 0.25  # px


def _segment_counts(strokes: StrokeSet) -> np.ndarray:
    m = np.diff(strokes.offsets)
    return np.maximum(m - 1, 1).astype(np.int64)


def _check_alpha(alpha: float) -> float:
    if not 0.0 <= alpha <= 1.0:
        raise ParameterError(f"alpha must be in [0, 1], got {alpha!r}")
    return float(alpha)


def bezier_segments(strokes: StrokeSet, *, alpha: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """The strokes' curves as cubic Bezier segments (exactly the same curves).

    Parameters
    ----------
    strokes : StrokeSet
    alpha : float
        Catmull-Rom knot exponent: 0.5 centripetal (the default, used by the renderer),
        0 uniform, 1 chordal.

    Returns
    -------
    control : numpy.ndarray
        ``(S, 4, 2)`` float64 Bezier control points of all segments.
    segment_offsets : numpy.ndarray
        ``(n + 1,)`` int64: stroke ``i`` owns ``control[segment_offsets[i]:segment_offsets[i + 1]]``
        (``m - 1`` for ``m`` control points; a dab is one segment of four equal points).
    """
    from . import _curves_kernels

    alpha = _check_alpha(alpha)
    seg_off = np.concatenate([[0], np.cumsum(_segment_counts(strokes))]).astype(np.int64)
    out = np.empty((int(seg_off[-1]), 4, 2), dtype=np.float64)
    if len(strokes):
        _curves_kernels.bezier_fill(strokes.points, strokes.offsets, strokes.curve, seg_off, alpha, out)
    return out, seg_off


def evaluate_bezier(control: np.ndarray, t) -> np.ndarray:
    """Points of cubic Bezier segments ``control (S, 4, 2)`` at parameters ``t`` (S,) or scalar."""
    t = np.asarray(t, dtype=np.float64)[..., None]
    u = 1.0 - t
    c = control
    return (u * u * u * c[:, 0] + 3.0 * u * u * t * c[:, 1] + 3.0 * u * t * t * c[:, 2]
            + t * t * t * c[:, 3])


def flattening_tolerance(radius: np.ndarray) -> np.ndarray:
    """The renderer's flattening tolerance per stroke: ``radius / 16`` within [0.05, 0.25] px."""
    return np.clip(np.asarray(radius, dtype=np.float64) / 16.0, MIN_TOLERANCE, MAX_TOLERANCE)


def sample_curves(strokes: StrokeSet, *, tolerance=None, alpha: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Every stroke's curve as a polyline within *tolerance* pixels of it.

    Parameters
    ----------
    strokes : StrokeSet
    tolerance : float or array_like (n,), optional
        Largest distance of the polyline from the curve, in pixels; default
        :func:`flattening_tolerance` of the radii (what the renderer uses).
    alpha : float
        Catmull-Rom knot exponent (see :func:`bezier_segments`).

    Returns
    -------
    vertices : numpy.ndarray
        ``(M, 2)`` float32 polyline vertices of all strokes.
    vertex_offsets : numpy.ndarray
        ``(n + 1,)`` int64; every stroke has at least two vertices (a dab: two equal ones), the
        first and last on the curve's end points, and every Bezier segment's ends among them
        (a Catmull-Rom polyline passes exactly through the control points).
    """
    vx, vy, voff = polylines(strokes, tolerance, _check_alpha(alpha))
    return np.stack([vx, vy], axis=1), voff


def polylines(strokes: StrokeSet, tolerance=None, alpha: float = 0.5):
    """``(vx, vy, vertex_offsets)``: :func:`sample_curves` with separate coordinate arrays."""
    from . import _curves_kernels

    n = len(strokes)
    tol = flattening_tolerance(strokes.radius) if tolerance is None else tolerance
    tol = np.broadcast_to(np.asarray(tol, dtype=np.float64), (n,))
    if n and not (np.isfinite(tol).all() and tol.min() > 0):
        raise ParameterError(f"tolerance must be > 0, got {np.min(tol)!r}")
    tol = np.ascontiguousarray(tol)
    nseg = _segment_counts(strokes)
    count = np.empty(n, dtype=np.int64)
    if n:
        _curves_kernels.flatten_count(strokes.points, strokes.offsets, strokes.curve, nseg, alpha, tol, count)
    voff = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)
    vx = np.empty(int(voff[-1]), dtype=np.float32)
    vy = np.empty_like(vx)
    if n:
        _curves_kernels.flatten_fill(strokes.points, strokes.offsets, strokes.curve, nseg, alpha, tol, voff, vx, vy)
    return vx, vy, voff


def stroke_lengths(strokes: StrokeSet) -> np.ndarray:
    """Arc length of each stroke's curve in pixels, ``(n,)`` float64 (0 for a dab)."""
    v, off = sample_curves(strokes, tolerance=0.01)
    if not len(strokes):
        return np.zeros(0)
    seg = np.hypot(*np.diff(v.astype(np.float64), axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    return cum[off[1:] - 1] - cum[off[:-1]]
