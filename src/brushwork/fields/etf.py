"""Edge Tangent Flow (Kang, Lee & Chui, "Coherent Line Drawing", NPAR 2007).

A smooth, feature-preserving field of edge tangents: start from the perpendiculars of the image
gradient and smooth them iteratively with a bilateral-like vector filter

    t^{n+1}(x) = 1/k  sum_{y in Omega(x)}  phi(x, y) t^n(y) w_s(x, y) w_m(x, y) w_d(x, y)

    phi = sign(t(x) . t(y))            (align vectors that point opposite ways)
    w_s = 1 if |x - y| < r else 0      (disk of radius r)
    w_m = (1 + tanh(eta (g(y) - g(x)))) / 2   (favour neighbours with stronger edges)
    w_d = |t(x) . t(y)|                (favour neighbours of similar direction)

where ``g`` is the gradient magnitude normalised to [0, 1] and ``1/k`` normalises the result
to unit length.
"""

from __future__ import annotations

import math
import operator
from typing import Annotated, NamedTuple

import numpy as np

from ..errors import ParameterError
from ..image import luma
from ..params import param
from .gradients import sobel_gradients

# numba is imported inside the functions (from . import _etf_kernels): `import numba` costs
# ~0.4 s and the CLI imports this module to build its --help.

__all__ = ["edge_tangent_flow", "ETF", "initial_tangents", "EtfRadius", "EtfIterations", "EtfEta"]

# The ETF pass's parameters, ``etf_radius``, ``etf_iterations`` and ``etf_eta`` in every technique
# that computes the flow (Kang et al. call the kernel radius mu: the neighbourhood Omega_mu).
EtfRadius = Annotated[int, param(5, "Radius of the edge tangent flow filter, in pixels.", symbol="mu",
                                 ge=1, le=16, unit="px")]
EtfIterations = Annotated[int, param(3, "Iterations of the edge tangent flow filter.", ge=0, le=10)]
EtfEta = Annotated[float, param(1.0, "Fall-off of the edge tangent flow's magnitude weight.",
                                symbol="eta", ge=0.0, le=5.0)]

_ZERO_GRADIENT = 1e-6  # |grad| (intensity per pixel) below which the tangent is undefined


class ETF(NamedTuple):
    """Result of :func:`edge_tangent_flow`."""

    tangent: np.ndarray
    """``(H, W, 2)`` float32 unit tangent vectors ``(x, y)``."""
    magnitude: np.ndarray
    """``(H, W)`` float32 gradient magnitude of the luma, normalised to [0, 1] (``g`` hat)."""


def _check_int(value, name: str, lo: int, hi: int) -> int:
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    try:
        v = operator.index(value)
    except TypeError:
        raise ParameterError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}") from None
    if not lo <= v <= hi:
        raise ParameterError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(v)


def _check_eta(eta) -> float:
    try:
        v = float(eta)
    except (TypeError, ValueError):
        raise ParameterError(f"eta must be a number in [0, 20], got {eta!r}") from None
    if not (math.isfinite(v) and 0.0 <= v <= 20.0):
        raise ParameterError(f"eta must be a number in [0, 20], got {eta!r}")
    return v


def disk_offsets(radius: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``dy`` and half-widths ``hw`` of the disk ``dx^2 + dy^2 < radius^2`` (int64)."""
    dys = np.arange(-radius + 1, radius, dtype=np.int64)
    hws = np.array([math.isqrt(radius * radius - dy * dy - 1) for dy in dys.tolist()], dtype=np.int64)
    return dys, hws


def initial_tangents(image: np.ndarray) -> ETF:
    """``t^0`` and ``g`` hat of :func:`edge_tangent_flow`: rotated, normalised Sobel gradients.

    Returns an :class:`ETF` whose tangent is ``(-gy, gx) / |g|`` of the luma (zero vectors where
    ``|g| < 1e-6``) and whose magnitude is ``|g| / max |g|`` (all zero for a constant image).
    """
    gray = luma(image)
    gx, gy = sobel_gradients(gray)
    mag = np.hypot(gx, gy, dtype=np.float32)
    valid = mag >= _ZERO_GRADIENT
    inv = np.zeros_like(mag)
    np.divide(1.0, mag, out=inv, where=valid)
    tangent = np.empty(gray.shape + (2,), dtype=np.float32)
    tangent[..., 0] = -gy * inv
    tangent[..., 1] = gx * inv
    top = float(mag.max())
    norm = mag / np.float32(top) if top >= _ZERO_GRADIENT else np.zeros_like(mag)
    return ETF(tangent, np.ascontiguousarray(norm, dtype=np.float32))


def edge_tangent_flow(
    image: np.ndarray,
    *,
    radius: int = 5,
    iterations: int = 3,
    eta: float = 1.0,
    separable: bool = False,
) -> ETF:
    """Edge tangent flow of an image (Kang, Lee & Chui 2007).

    Parameters
    ----------
    image : ndarray
        ``(H, W)`` or ``(H, W, 3)`` float image in [0, 1]; RGB is reduced to Rec. 709 luma
        (:func:`brushwork.image.luma`) before differentiation.
    radius : int
        ``r`` of the spatial weight ``w_s``: neighbours with ``|x - y| < r``, in [1, 32].
        ``radius=1`` keeps only the pixel itself (no smoothing).
    iterations : int
        Number of filtering passes, in [0, 10]; 0 returns ``t^0``.  The paper uses 2-3.
    eta : float
        Fall-off ``eta`` of the magnitude weight ``w_m``, in [0, 20]; the paper uses 1.
        0 weighs all magnitudes alike.
    separable : bool
        Filter each iteration as a horizontal then a vertical 1-D pass of length ``2r - 1``
        (the paper's faster approximation) instead of over the full disk.

    Returns
    -------
    ETF
        ``tangent``: ``(H, W, 2)`` float32 unit vectors ``(x, y)``, defined up to sign;
        ``magnitude``: ``(H, W)`` float32 normalised gradient magnitude ``g`` hat in [0, 1].

    Raises
    ------
    InputError
        *image* violates the image contract.
    ParameterError
        *radius*, *iterations* or *eta* out of range or of the wrong type.

    Notes
    -----
    * ``t^0(x)`` is the Sobel gradient of the luma rotated counter-clockwise, ``(-gy, gx)``,
      normalised; ``g`` hat is ``|g| / max |g|``.
    * ``w_m`` follows the paper, ``(1 + tanh(eta (g(y) - g(x)))) / 2``.  The EG 2011 tutorial
      prints ``tanh(|g(x)| - |g(y)|)``, which would favour *weaker* neighbours, against its own
      caption "more weight to vectors with higher gradient magnitude"; that is a typo.  It is
      evaluated exactly as ``1 / (1 + exp(2 eta g(x)) exp(-2 eta g(y)))``.
    * ``phi * w_d = t(x) . t(y)``, so each neighbour adds ``w_m (t(x) . t(y)) t(y)``.
    * Where the gradient vanishes (``|g| < 1e-6``, e.g. flat regions) ``t^0`` is the zero vector,
      which the paper's ``w_d`` would keep at zero forever.  Here such a pixel takes the
      direction of its strongest non-zero neighbour as the reference for ``phi`` and ``w_d``,
      so the flow grows into flat regions by ``r - 1`` pixels per iteration.  Pixels still zero
      at the end (and all pixels of a constant image) get ``(1, 0)``.
    * Neighbours outside the image are left out of the sum (the normalisation ``1/k`` makes
      this well-defined); the Sobel derivatives use ``BORDER_REFLECT_101``.

    References
    ----------
    .. [1] H. Kang, S. Lee and C. K. Chui, "Coherent line drawing", Proc. NPAR 2007, pp. 43-50.
    .. [2] J. E. Kyprianidis, "Part III: Anisotropy and Filtering", in J. Collomosse and
       J. E. Kyprianidis, "Artistic Stylization of Images and Video", Eurographics 2011
       tutorial.
    """
    from . import _etf_kernels

    r = _check_int(radius, "radius", 1, 32)
    n_iter = _check_int(iterations, "iterations", 0, 10)
    e = _check_eta(eta)
    start = initial_tangents(image)
    mag = start.magnitude
    h, w = mag.shape

    tx = np.ascontiguousarray(start.tangent[..., 0])
    ty = np.ascontiguousarray(start.tangent[..., 1])
    if n_iter > 0:
        p = np.exp(np.float32(2.0 * e) * mag).astype(np.float32)
        q = np.exp(np.float32(-2.0 * e) * mag).astype(np.float32)
        if separable:
            passes = [
                (np.zeros(1, dtype=np.int64), np.array([r - 1], dtype=np.int64)),
                (np.arange(-r + 1, r, dtype=np.int64), np.zeros(2 * r - 1, dtype=np.int64)),
            ]
        else:
            passes = [disk_offsets(r)]
        nx = np.empty_like(tx)
        ny = np.empty_like(ty)
        for _ in range(n_iter):
            for dys, hws in passes:
                _etf_kernels.etf_pass(tx, ty, p, q, dys, hws, nx, ny)
                tx, nx = nx, tx
                ty, ny = ny, ty

    tangent = np.empty((h, w, 2), dtype=np.float32)
    tangent[..., 0] = tx
    tangent[..., 1] = ty
    zero = (tx * tx + ty * ty) <= 1e-30
    if zero.any():
        tangent[zero] = (1.0, 0.0)
    return ETF(tangent, mag)
