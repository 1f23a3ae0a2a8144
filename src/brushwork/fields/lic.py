"""Debug views of vector and orientation fields: line integral convolution, orientation colours.

Both are for looking at fields (the ETF, structure-tensor tangents), e.g. in the gallery and
the studio's debug panes; neither is a stylization technique itself.
"""

from __future__ import annotations

import math
import operator

import numpy as np

from ..errors import InputError, ParameterError
from ..rng import as_generator

# numba and cv2 are imported inside the functions: importing them costs ~0.5 s and the CLI
# imports this module to build its --help.

__all__ = ["line_integral_convolution", "orientation_to_color"]


def _check_field(field) -> np.ndarray:
    arr = np.asarray(field)
    if arr.ndim != 3 or arr.shape[2] != 2 or arr.dtype.kind != "f":
        raise InputError(f"field must be a float (H, W, 2) array (x, y), got {arr.dtype} {arr.shape}")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise InputError(f"field is empty (shape {arr.shape})")
    arr = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.isfinite(arr).all():
        raise InputError("field contains NaN or infinite values")
    return arr


def line_integral_convolution(field: np.ndarray, *, length: int = 15, noise=None, seed=0) -> np.ndarray:
    """Line integral convolution of white noise along the stream lines of a field.

    Parameters
    ----------
    field : ndarray
        ``(H, W, 2)`` float vectors ``(x, y)``; only their direction matters, and only up to
        sign (orientation fields such as the ETF are handled).  Zero vectors stop the stream
        lines.  Not modified.
    length : int
        Stream-line length in pixels in each direction, in [0, 256]; the kernel spans
        ``2 * length + 1`` samples.
    noise : ndarray, optional
        ``(H, W)`` float texture to convolve; default uniform white noise drawn from *seed*.
    seed : int, numpy.random.Generator or None
        Seed of the default noise.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 in [0, 1].  The convolved values are stretched linearly so that the
        0.5th and 99.5th percentiles map to 0 and 1 (then clipped); a constant result is 0.5.

    Raises
    ------
    InputError
        Bad *field* or *noise* (shape, dtype, NaN).
    ParameterError
        *length* out of range.

    Notes
    -----
    A box kernel along stream lines traced from each pixel centre with midpoint (RK2) steps of
    one pixel; the field is sampled at the nearest pixel, each sample flipped to agree with the
    previous step, and the noise is sampled bilinearly.  Stream lines stop at the border.

    References
    ----------
    .. [1] B. Cabral and L. C. Leedom, "Imaging vector fields using line integral convolution",
       Proc. SIGGRAPH 1993, pp. 263-270.
    """
    from . import _lic_kernels

    arr = _check_field(field)
    h, w, _ = arr.shape
    try:
        steps = operator.index(length)
    except TypeError:
        raise ParameterError(f"length must be an integer in [0, 256], got {length!r}") from None
    if isinstance(length, bool) or not 0 <= steps <= 256:
        raise ParameterError(f"length must be an integer in [0, 256], got {length!r}")
    if noise is None:
        tex = as_generator(seed).random((h, w), dtype=np.float32)
    else:
        tex = np.asarray(noise)
        if tex.shape != (h, w) or tex.dtype.kind != "f":
            raise InputError(f"noise must be a float ({h}, {w}) array, got {tex.dtype} {tex.shape}")
        tex = np.ascontiguousarray(tex, dtype=np.float32)
        if not np.isfinite(tex).all():
            raise InputError("noise contains NaN or infinite values")

    norm = np.hypot(arr[..., 0], arr[..., 1])
    inv = np.zeros_like(norm)
    np.divide(1.0, norm, out=inv, where=norm > 1e-12)
    fx = np.ascontiguousarray(arr[..., 0] * inv)
    fy = np.ascontiguousarray(arr[..., 1] * inv)
    out = np.empty((h, w), dtype=np.float32)
    _lic_kernels.lic(fx, fy, tex, int(steps), out)

    lo, hi = np.percentile(out, [0.5, 99.5])
    if not hi - lo > 1e-12:
        return np.full((h, w), 0.5, dtype=np.float32)
    out -= np.float32(lo)
    out *= np.float32(1.0 / (hi - lo))
    return np.clip(out, 0.0, 1.0, out=out)


def orientation_to_color(orientation: np.ndarray, anisotropy=None) -> np.ndarray:
    """Colour-code an orientation field: hue = angle mod pi, brightness = anisotropy.

    Parameters
    ----------
    orientation : ndarray
        Either ``(H, W, 2)`` float vectors ``(x, y)`` (e.g. a tangent field) or ``(H, W)``
        float angles in radians, measured from +x towards +y (rows, down).  Angles are taken
        mod pi, so ``t`` and ``-t`` get the same colour.  Not modified.
    anisotropy : ndarray, optional
        ``(H, W)`` float in [0, 1] (values outside are clipped), used as the HSV value:
        isotropic regions turn black.  Default: full brightness everywhere.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 RGB in [0, 1]; saturation is 1.  Horizontal is red, 60 degrees
        yellow, 90 degrees (vertical) cyan... the hue wheel spans the half turn.

    Raises
    ------
    InputError
        Bad shapes, non-float dtype, NaN or infinite values.

    References
    ----------
    .. [1] J. E. Kyprianidis, "Part III: Anisotropy and Filtering", in J. Collomosse and
       J. E. Kyprianidis, "Artistic Stylization of Images and Video", Eurographics 2011
       tutorial (orientation and anisotropy views of the structure tensor).
    """
    import cv2

    arr = np.asarray(orientation)
    if arr.dtype.kind != "f" or not (arr.ndim == 2 or (arr.ndim == 3 and arr.shape[2] == 2)):
        raise InputError(
            f"orientation must be float (H, W) angles or (H, W, 2) vectors, got {arr.dtype} {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise InputError("orientation contains NaN or infinite values")
    if arr.ndim == 3:
        angle = np.arctan2(arr[..., 1].astype(np.float64), arr[..., 0].astype(np.float64))
    else:
        angle = arr.astype(np.float64)
    h, w = angle.shape
    hue = np.mod(angle, math.pi) * (360.0 / math.pi)
    hue[hue >= 360.0] = 0.0
    hsv = np.empty((h, w, 3), dtype=np.float32)
    hsv[..., 0] = hue
    hsv[..., 1] = 1.0
    if anisotropy is None:
        hsv[..., 2] = 1.0
    else:
        a = np.asarray(anisotropy)
        if a.shape != (h, w) or a.dtype.kind != "f":
            raise InputError(f"anisotropy must be a float ({h}, {w}) array, got {a.dtype} {a.shape}")
        if not np.isfinite(a).all():
            raise InputError("anisotropy contains NaN or infinite values")
        hsv[..., 2] = np.clip(a, 0.0, 1.0)
    rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    return np.clip(rgb, 0.0, 1.0).astype(np.float32, copy=False)
