"""Structure-adaptive separable bilateral filters (Part III of the tutorial, "Bilateral Filter").

Two ways of splitting the bilateral filter into two 1-D passes that follow the image's local
structure instead of the x and y axes:

* **Orientation-aligned bilateral filter** (OABF; Kyprianidis & Döllner 2008): the first pass
  runs along the gradient direction, the second along the tangent, both straight lines given
  by the eigenvectors of the smoothed structure tensor.  As in the tutorial, samples are taken
  at unit steps along x or y, whichever axis the direction is closer to (step length
  ``1 / max(|d_x|, |d_y|)``), so each sample lies on a pixel row or column and is interpolated
  linearly between two pixels.
* **Flow-based bilateral filter** (FBL; Kang, Lee & Chui 2009): the first pass runs along the
  stream line of the edge tangent flow through each pixel (a curve traced with unit steps
  that follow the field, sampling the nearest pixels), the second along the gradient,
  perpendicular to the flow, optionally narrower (Kang's ``sigma_g``).

Both work on planar ``(3, H, W)`` CIE Lab images (L in [0, 100]) with the Euclidean Lab
distance as the range metric, and take an already computed tangent field so that a pipeline
computes its field once.  The registered technique is ``bilateral`` in
:mod:`brushwork.filters.bilateral`.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np

from ..errors import InputError, ParameterError
from ..params import param
from ..progress import report

__all__ = ["oriented_bilateral_lab", "flow_bilateral_lab", "check_lab", "check_run", "padded_copy",
           "bilateral_radius", "GradientSigma"]

GradientSigma = Annotated[float, param(1.0, "Spatial standard deviation of the flow-based bilateral "
                                       "filter's pass across the flow, in pixels (narrow keeps thin "
                                       "lines; Kang et al. keep it narrower than along the flow).",
                                       symbol="sigma_g", ge=0.5, le=10.0, unit="px")]
"""The flow-based bilateral pass's own parameter, ``gradient_sigma`` (its pass along the flow
takes the bilateral pass's ``spatial_sigma``)."""


def check_lab(lab) -> np.ndarray:
    """*lab* as an array, if it is a float planar ``(3, H, W)`` Lab image, else InputError."""
    arr = np.asarray(lab)
    if arr.ndim != 3 or arr.shape[0] != 3 or arr.dtype.kind != "f":
        raise InputError(f"Lab image must be a float (3, H, W) array, got {arr.dtype} {arr.shape}")
    return arr


def check_run(sigma_d, sigma_r, iterations, names=("sigma_d", "sigma_r")) -> int:
    """Check a bilateral run's two sigmas (finite, > 0) and iteration count; returns the count."""
    for name, v in zip(names, (sigma_d, sigma_r)):
        if not (isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
                and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a finite number > 0, got {v!r}")
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise ParameterError(f"iterations must be an integer >= 0, got {iterations!r}")
    return int(iterations)


def bilateral_radius(sigma_d: float) -> int:
    """The reach ``ceil(2 sigma_d)`` (at least 1) of every bilateral kernel here, in pixels."""
    return max(1, int(math.ceil(2.0 * sigma_d)))


def _check_field(field, shape: tuple[int, int]) -> np.ndarray:
    arr = np.asarray(field)
    if arr.shape != tuple(shape) + (2,) or arr.dtype.kind != "f":
        raise InputError(f"tangent field must be a float (H, W, 2) array matching the image "
                         f"{tuple(shape)}, got {arr.dtype} {arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.isfinite(arr).all():
        raise InputError("tangent field contains NaN or infinite values")
    return arr


def _field_steps(field, shape, pad: int = -1):
    """Tangent and gradient steps of the oriented pass and, with ``pad >= 0``, the padded
    planar unit field from which the stream lines are traced."""
    from . import _bilateral_kernels as k

    arr = _check_field(field, shape)
    h, w = shape
    t_steps = np.empty((2, h, w), dtype=np.float32)
    g_steps = np.empty((2, h, w), dtype=np.float32)
    if pad >= 0:
        unit = np.empty((2, h + 2 * pad, w + 2 * pad), dtype=np.float32)
    else:
        unit = np.empty((2, 1, 1), dtype=np.float32)
    k.direction_steps(arr, t_steps, g_steps, unit, np.int64(pad))
    if pad >= 0:
        k.replicate_border(unit, np.int64(pad))
    return t_steps, g_steps, unit


def padded_copy(planar: np.ndarray, pad: int) -> np.ndarray:
    """A ``(C, H + 2 pad, W + 2 pad)`` float32 copy of *planar* with replicated borders."""
    from . import _bilateral_kernels as k

    c, h, w = planar.shape
    out = np.empty((c, h + 2 * pad, w + 2 * pad), dtype=np.float32)
    out[:, pad:pad + h, pad:pad + w] = planar
    k.replicate_border(out, np.int64(pad))
    return out


def _inv2s2(sigma: float) -> np.float32:
    return np.float32(1.0 / (2.0 * sigma * sigma))


def _run(passes, lab, pad, iterations, on_iteration, label):
    """Apply the (kernel, *args) passes in turn ``iterations`` times on padded ping-pong buffers."""
    from . import _bilateral_kernels as k

    _, h, w = lab.shape
    a = padded_copy(lab, pad)
    if iterations == 0:
        return np.ascontiguousarray(a[:, pad:pad + h, pad:pad + w])
    b = np.empty_like(a)
    p64 = np.int64(pad)
    for it in range(iterations):
        for kernel, *args in passes:
            kernel(a, b, *args, p64)
            k.replicate_border(b, p64)
            a, b = b, a
        if on_iteration is not None:
            on_iteration(it + 1, a[:, pad:pad + h, pad:pad + w])
        report(it + 1, iterations, label)
    return np.ascontiguousarray(a[:, pad:pad + h, pad:pad + w])


def oriented_bilateral_lab(lab: np.ndarray, tangent: np.ndarray, *, sigma_d: float, sigma_r: float,
                           iterations: int = 1, on_iteration=None) -> np.ndarray:
    """Iterated orientation-aligned bilateral filter (OABF) of a planar CIE Lab image.

    Parameters
    ----------
    lab : numpy.ndarray
        ``(3, H, W)`` float L*a*b* values (L in [0, 100]); not modified.
    tangent : numpy.ndarray
        ``(H, W, 2)`` float tangent directions ``(x, y)`` (any sign, normalised here), e.g.
        ``tensor_eigen(structure_tensor(image, sigma_smooth=2)).tangent``.
    sigma_d : float
        Spatial standard deviation in pixels; each pass takes ``ceil(2 sigma_d)`` samples on
        either side of the pixel.
    sigma_r : float
        Range standard deviation in Lab units (Euclidean distance of L*a*b*).
    iterations : int
        Number of (gradient pass, tangent pass) rounds.
    on_iteration : callable, optional
        Called as ``on_iteration(i, current)`` after round ``i`` (1-based) with a
        ``(3, H, W)`` view of the working buffer; copy what you keep.

    Returns
    -------
    numpy.ndarray
        Filtered ``(3, H, W)`` float32 Lab image.

    Notes
    -----
    Sample ``k`` (``k = 1 .. ceil(2 sigma_d)``) lies at ``x +- k d / max(|d_x|, |d_y|)``:
    exactly ``k`` pixels away along the dominant axis, linearly interpolated between the two
    nearest pixels along the other, at distance ``k |d| / max(|d_x|, |d_y|)`` in
    ``[k, k sqrt 2]`` which sets its spatial weight.  For an axis-aligned field this is the
    xy-separable filter.  Borders replicate the edge pixel.  The field is not recomputed
    between iterations, as in Kyprianidis' implementation.  The interpolation gives diagonal
    boundaries without the separable filter's staircase (measured in the tests: a third of
    its jaggedness), but it also blurs a one- or two-pixel line across a little on every
    pass, so such lines keep less contrast than under the full or the flow-based filter.

    References
    ----------
    .. [1] J. E. Kyprianidis and J. Döllner. "Image abstraction by structure adaptive
       filtering". EG UK Theory and Practice of Computer Graphics, 2008.
    """
    from . import _bilateral_kernels as k

    arr = check_lab(lab)
    n = check_run(sigma_d, sigma_r, iterations)
    t_steps, g_steps, _ = _field_steps(tangent, arr.shape[1:])
    r = bilateral_radius(float(sigma_d))
    geometry = (np.int64(r), _inv2s2(float(sigma_d)), _inv2s2(float(sigma_r)))
    pad = r + 1  # the far pixel of the interpolation pair stays inside
    passes = [(k.oriented_pass, g_steps, *geometry), (k.oriented_pass, t_steps, *geometry)]
    return _run(passes, arr, pad, n, on_iteration, "oriented bilateral")


def flow_bilateral_lab(lab: np.ndarray, tangent: np.ndarray, *, sigma_d: float, sigma_r: float,
                       iterations: int = 1, sigma_g: float | None = None,
                       on_iteration=None) -> np.ndarray:
    """Iterated flow-based bilateral filter (FBL) of a planar CIE Lab image.

    Parameters
    ----------
    lab : numpy.ndarray
        ``(3, H, W)`` float L*a*b* values (L in [0, 100]); not modified.
    tangent : numpy.ndarray
        ``(H, W, 2)`` float edge tangent flow ``(x, y)`` (any sign, normalised here), e.g.
        ``edge_tangent_flow(image).tangent``.
    sigma_d : float
        Spatial standard deviation in pixels (arc length along the stream line, distance
        across it); each pass reaches ``ceil(2 sigma_d)`` samples on either side.
    sigma_r : float
        Range standard deviation in Lab units (Euclidean distance of L*a*b*).
    iterations : int
        Number of (stream-line pass, gradient pass) rounds.
    sigma_g : float, optional
        Spatial standard deviation of the gradient pass (Kang's ``sigma_g``); ``None`` uses
        ``sigma_d``.  A narrow cross pass (``sigma_g`` about 1) keeps thin lines and fine
        texture that a wide one, like the full filter, averages away.
    on_iteration : callable, optional
        Called as ``on_iteration(i, current)`` after round ``i`` (1-based) with a
        ``(3, H, W)`` view of the working buffer; copy what you keep.

    Returns
    -------
    numpy.ndarray
        Filtered ``(3, H, W)`` float32 Lab image.

    Notes
    -----
    The first pass (Kang's ``C_e``) walks ``ceil(2 sigma_d)`` Euler steps of one pixel from
    the pixel centre in both directions along the field, reading the tangent at the nearest
    pixel and flipping it to agree with the previous step; each step's colour is that of the
    nearest pixel (as in Kang's line-drawing code; bilinear interpolation would blur a one- or
    two-pixel line across on every iteration), weighted by the arc length ``k``.  The second
    pass (``C_g``) is the straight gradient pass of :func:`oriented_bilateral_lab`.  Kang et
    al. also give the passes their own range sigmas (``r_e``, ``r_g``); here both use
    ``sigma_r``.  Borders replicate the edge pixel (a curve leaving the image continues in
    the replicated frame).  The stream lines are traced once per call and kept as int8
    offsets (``4 ceil(2 sigma_d)`` bytes per pixel), since the field does not change between
    iterations.

    References
    ----------
    .. [1] H. Kang, S. Lee and C. K. Chui. "Flow-based image abstraction". IEEE Transactions
       on Visualization and Computer Graphics 15(1), 2009.
    """
    from . import _bilateral_kernels as k

    arr = check_lab(lab)
    n = check_run(sigma_d, sigma_r, iterations)
    if sigma_g is not None:
        check_run(sigma_g, sigma_r, iterations, names=("sigma_g", "sigma_r"))
    sg = float(sigma_d if sigma_g is None else sigma_g)
    r = bilateral_radius(float(sigma_d))
    if r > 120:
        raise ParameterError(f"sigma_d must be at most 60 for the flow-based filter, got {sigma_d!r}")
    r_g = bilateral_radius(sg)
    # the walker ends within r of the centre, the gradient pass reads r_g + 1 away; +1 margin
    pad = max(r, r_g) + 2
    _, g_steps, field = _field_steps(tangent, arr.shape[1:], pad)
    h, w = arr.shape[1:]
    lines = np.empty((2, r, 2, h, w), dtype=np.int8)  # |offset| <= r <= 120 fits int8
    k.trace_stream_lines(field, np.int64(r), np.int64(pad), lines)
    del field
    arc = np.arange(r + 1, dtype=np.float64)
    flow_spatial = np.exp(-arc * arc / (2.0 * sigma_d * sigma_d)).astype(np.float32)
    inv_r = _inv2s2(float(sigma_r))
    passes = [(k.flow_pass, lines, flow_spatial, inv_r),
              (k.oriented_pass, g_steps, np.int64(r_g), _inv2s2(sg), inv_r)]
    return _run(passes, arr, pad, n, on_iteration, "flow bilateral")
