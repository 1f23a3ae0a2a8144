"""Bilateral filtering (Part III of the tutorial, "Bilateral Filter"), technique ``bilateral``.

The bilateral filter (Tomasi & Manduchi 1998) replaces each pixel by the average of its
neighbours weighted by a Gaussian of their distance (``sigma_d``) and a Gaussian of their
colour difference (``sigma_r``)::

    f'(x0) = sum_x f(x) G_sd(|x - x0|) G_sr(|f(x) - f(x0)|) / sum_x G_sd(|x - x0|) G_sr(|f(x) - f(x0)|)

All members of the family here work on CIE L*a*b* (L in [0, 100]) with the Euclidean Lab
distance as ``|f(x) - f(x0)|``, so that the range weight measures perceptual colour difference:

* ``full``: the 2-D kernel over the disk of radius ``ceil(2 sigma_d)`` (:func:`full_bilateral_lab`);
* ``separable``: a 1-D pass along x, then one along y (Pham & van Vliet 2005, as used by
  Winnemöller et al. 2006; :func:`xy_separable_bilateral_lab`): fast, but with axis-aligned
  artifacts on diagonal edges;
* ``oriented`` and ``flow``: the two passes aligned with the local structure
  (:mod:`brushwork.filters.oriented_bilateral`).

``cv2.bilateralFilter`` is not used as the engine: on 3-channel images it measures the colour
distance as the sum of absolute channel differences (L1), not the Euclidean distance of the
formula; on one channel, where the two agree, the tests compare against it.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np

from .. import debug
from ..errors import InputError, ParameterError
from ..fields import edge_tangent_flow, structure_tensor, tensor_eigen
from ..fields.etf import EtfIterations, EtfRadius
from ..fields.structure_tensor import TensorSigma
from ..image import check_image, lab_to_rgb, luma, rgb_to_lab, to_rgb
from ..params import Params, param
from ..progress import report
from ..registry import register
from .oriented_bilateral import (GradientSigma, bilateral_radius, check_lab, check_run,
                                 flow_bilateral_lab, oriented_bilateral_lab, padded_copy)

__all__ = ["xy_separable_bilateral_lab", "gaussian_spatial_kernel", "range_weight_table",
           "full_bilateral_lab", "oriented_bilateral_lab", "flow_bilateral_lab",
           "BilateralParams", "bilateral", "SpatialSigma", "RangeSigma"]


# The bilateral pass's parameters, ``spatial_sigma`` and ``range_sigma`` in every technique that
# runs a member of the family (the pipelines, stylized-ar's OpenCV filter).
SpatialSigma = Annotated[float, param(3.0, "Spatial standard deviation of the bilateral filter, in pixels "
                                      "(the kernel reaches 2 sigma_d).", symbol="sigma_d", ge=0.5, le=10.0,
                                      unit="px")]
RangeSigma = Annotated[float, param(4.25, "Range standard deviation of the bilateral filter, in CIE Lab "
                                    "units (Euclidean colour distance).", symbol="sigma_r", ge=0.5, le=50.0)]

# Size of the range-weight table: squared distances up to (4 sigma_r)^2 in this many steps;
# the weight beyond is exp(-8) ~ 3e-4 and is set to 0.
_LUT_SIZE = 4096
_LUT_SIGMAS = 4.0


def gaussian_spatial_kernel(sigma_d: float) -> np.ndarray:
    """1-D spatial weights G_sigma_d(|i|), i = -r..r with r = ceil(2 sigma_d) (unnormalised)."""
    if not sigma_d > 0:
        raise ParameterError(f"sigma_d must be > 0, got {sigma_d!r}")
    r = max(1, int(math.ceil(2.0 * sigma_d)))
    i = np.arange(-r, r + 1, dtype=np.float64)
    return np.exp(-(i * i) / (2.0 * sigma_d * sigma_d)).astype(np.float32)


def range_weight_table(sigma_r: float) -> tuple[np.ndarray, np.float32]:
    """Lookup table of exp(-d^2 / (2 sigma_r^2)) indexed by ``int(d^2 * scale)``."""
    if not sigma_r > 0:
        raise ParameterError(f"sigma_r must be > 0, got {sigma_r!r}")
    d2_max = (_LUT_SIGMAS * sigma_r) ** 2
    scale = (_LUT_SIZE - 1) / d2_max
    # sample at bin centres so the truncating index lookup is unbiased
    d2 = (np.arange(_LUT_SIZE, dtype=np.float64) + 0.5) / scale
    lut = np.exp(-d2 / (2.0 * sigma_r * sigma_r)).astype(np.float32)
    lut[0] = 1.0
    lut[-1] = 0.0
    return lut, np.float32(scale)


def xy_separable_bilateral_lab(lab: np.ndarray, *, sigma_d: float, sigma_r: float,
                               iterations: int = 1, planar: bool = False,
                               on_iteration=None) -> np.ndarray:
    """Iterated xy-separable bilateral filter of a CIE Lab image.

    Parameters
    ----------
    lab : numpy.ndarray
        ``(H, W, 3)`` float32 L*a*b* values (L in [0, 100]); not modified.  With
        ``planar=True``, ``(3, H, W)`` instead (the kernels' own layout: no copies).
    sigma_d : float
        Spatial standard deviation in pixels; the kernel reaches ``ceil(2 sigma_d)`` pixels.
    sigma_r : float
        Range standard deviation in Lab units (Euclidean distance of L*a*b*).
    iterations : int
        Number of (x pass, y pass) rounds.
    on_iteration : callable, optional
        Called as ``on_iteration(i, planar_lab)`` after round ``i`` (1-based) with the current
        ``(3, H, W)`` result; copy what you keep, the buffer is reused.  Pipelines use it to
        take intermediate results (edges after n_e rounds, debug views) without a second call.

    Returns
    -------
    numpy.ndarray
        Filtered float32 Lab image, in the layout of *lab*.

    Notes
    -----
    Borders replicate the edge pixel.  Range weights come from a 4096-entry table over squared
    distances up to (4 sigma_r)^2 (relative weight error below 0.2 %), because a table lookup
    vectorizes where ``exp`` does not in numba.

    References
    ----------
    .. [1] T. Q. Pham and L. J. van Vliet. "Separable bilateral filtering for fast video
       preprocessing". IEEE ICME, 2005.
    .. [2] C. Tomasi and R. Manduchi. "Bilateral filtering for gray and color images".
       ICCV, 1998.
    """
    from . import _separable_bilateral_kernels  # numba loads lazily: `brushwork --help` stays instant

    arr = np.asarray(lab)
    axis = 0 if planar else 2
    if arr.ndim != 3 or arr.shape[axis] != 3 or arr.dtype.kind != "f":
        layout = "(3, H, W)" if planar else "(H, W, 3)"
        raise InputError(f"Lab image must be float {layout}, got {arr.dtype} {arr.shape}")
    if iterations < 0:
        raise ParameterError(f"iterations must be >= 0, got {iterations}")
    spatial = gaussian_spatial_kernel(sigma_d)
    lut, scale = range_weight_table(sigma_r)
    # work on a private planar copy: the input is never written
    out = np.array(np.moveaxis(arr, axis, 0), dtype=np.float32, order="C", copy=True)
    tmp = np.empty_like(out)
    for it in range(iterations):
        _separable_bilateral_kernels.bilateral_rows(out, tmp, spatial, lut, scale)
        _separable_bilateral_kernels.bilateral_cols(tmp, out, spatial, lut, scale)
        if on_iteration is not None:
            on_iteration(it + 1, out)
        report(it + 1, iterations, "bilateral")
    return out if planar else np.ascontiguousarray(np.moveaxis(out, 0, 2))


def full_bilateral_spatial(sigma_d: float) -> np.ndarray:
    """``(2r + 1, 2r + 1)`` spatial weights ``G(|x|)`` on the disk ``|x| <= r = ceil(2 sigma_d)``, 0 outside."""
    r = bilateral_radius(float(sigma_d))
    i = np.arange(-r, r + 1, dtype=np.float64)
    d2 = i[:, None] ** 2 + i[None, :] ** 2
    weights = np.exp(-d2 / (2.0 * sigma_d * sigma_d))
    return np.where(d2 <= r * r, weights, 0.0).astype(np.float32)


def full_bilateral_lab(lab: np.ndarray, *, sigma_d: float, sigma_r: float, iterations: int = 1,
                       on_iteration=None) -> np.ndarray:
    """Iterated full-kernel bilateral filter of a planar CIE Lab image.

    Parameters
    ----------
    lab : numpy.ndarray
        ``(3, H, W)`` float L*a*b* values (L in [0, 100]); not modified.
    sigma_d : float
        Spatial standard deviation in pixels; the kernel is the disk of radius
        ``ceil(2 sigma_d)`` (the support of the separable and oriented filters).
    sigma_r : float
        Range standard deviation in Lab units (Euclidean distance of L*a*b*).
    iterations : int
        Number of times the filter is applied.
    on_iteration : callable, optional
        Called as ``on_iteration(i, current)`` after iteration ``i`` (1-based) with the
        ``(3, H, W)`` result; copy what you keep, the buffer is reused.

    Returns
    -------
    numpy.ndarray
        Filtered ``(3, H, W)`` float32 Lab image.

    Notes
    -----
    ``O(r^2)`` per pixel: about 110 taps at ``sigma_d = 3``.  Borders replicate the edge pixel.
    Range weights are cut to 0 beyond a Lab distance of ``4 sigma_r`` (weight below 3.4e-4).
    ``cv2.bilateralFilter`` with ``d = 2 ceil(2 sigma_d) + 1`` uses the same disk, but its
    default ``d`` gives the radius ``round(1.5 sigma_d)``.

    References
    ----------
    .. [1] C. Tomasi and R. Manduchi. "Bilateral filtering for gray and color images". ICCV, 1998.
    """
    from . import _bilateral_kernels as k

    arr = check_lab(lab)
    n = check_run(sigma_d, sigma_r, iterations)
    spatial = full_bilateral_spatial(float(sigma_d))
    r = (spatial.shape[0] - 1) // 2
    inv_r = np.float32(1.0 / (2.0 * float(sigma_r) ** 2))
    out = np.array(arr, dtype=np.float32, order="C", copy=True)
    for it in range(n):
        k.bilateral_full(padded_copy(out, r), out, spatial, inv_r)
        if on_iteration is not None:
            on_iteration(it + 1, out)
        report(it + 1, n, "bilateral")
    return out


class BilateralParams(Params):
    """Parameters of the bilateral family (defaults: one pass of the full filter)."""

    method: Literal["full", "separable", "oriented", "flow"] = param(
        "full", "Kernel: full 2-D disk, xy-separable, orientation-aligned (structure tensor) or "
        "flow-based (edge tangent flow).")
    spatial_sigma: SpatialSigma
    range_sigma: RangeSigma
    iterations: int = param(1, "Number of times the filter (both passes of a separable one) is applied.",
                            ge=1, le=12)
    tensor_sigma: TensorSigma  # the oriented method's orientation
    gradient_sigma: GradientSigma  # the flow method's pass across the flow
    etf_radius: EtfRadius  # the flow method's edge tangent flow
    etf_iterations: EtfIterations


@register("bilateral", params=BilateralParams, kind="image",
          references=["tomasi1998", "pham2005", "kyprianidis2008", "kang2009"])
def bilateral(image: np.ndarray, params: BilateralParams | None = None, /, **overrides) -> np.ndarray:
    """Edge-preserving smoothing in CIE Lab: full, xy-separable, orientation-aligned or flow-based bilateral.

    Notes
    -----
    The orientation field is computed once from the input and kept for all iterations: the
    tangent of the structure tensor of the RGB image smoothed by ``tensor_sigma`` (oriented,
    Kyprianidis & Döllner 2008), or the edge tangent flow of its luma (flow, Kang et al. 2009,
    Sobel gradients, ``eta = 1``).  The flow method's pass along the flow uses
    ``spatial_sigma`` and its pass across uses ``gradient_sigma`` (Kang's ``sigma_e`` and
    ``sigma_g``); the oriented method uses ``spatial_sigma`` for both, as Kyprianidis does.  Gray images are filtered as gray RGB and returned as luma.
    Debug views: the tensor orientation and anisotropy, or the edge tangent flow and gradient
    magnitude, and the Lab result after each iteration.
    """
    p = BilateralParams.from_call(params, overrides)
    img = check_image(image)
    rgb = to_rgb(img)
    lab = rgb_to_lab(rgb, planar=True)

    def show(i: int, current: np.ndarray) -> None:
        debug.view(f"iteration-{i}", current, "lab")

    kw = dict(sigma_d=p.spatial_sigma, sigma_r=p.range_sigma, iterations=p.iterations,
              on_iteration=show if debug.enabled() else None)
    if p.method == "full":
        out = full_bilateral_lab(lab, **kw)
    elif p.method == "separable":
        out = xy_separable_bilateral_lab(lab, planar=True, **kw)
    elif p.method == "oriented":
        eig = tensor_eigen(structure_tensor(rgb, sigma_smooth=p.tensor_sigma))
        debug.view("tensor-orientation", eig.tangent, "orientation")
        debug.view("anisotropy", eig.anisotropy, "unit")
        out = oriented_bilateral_lab(lab, eig.tangent, **kw)
    else:
        etf = edge_tangent_flow(rgb, radius=p.etf_radius, iterations=p.etf_iterations)
        debug.view("edge-tangent-flow", etf.tangent, "flow")
        debug.view("gradient-magnitude", etf.magnitude, "unit")
        out = flow_bilateral_lab(lab, etf.tangent, sigma_g=p.gradient_sigma, **kw)
    rgb_out = lab_to_rgb(out, planar=True)
    if img.ndim == 2:
        return luma(rgb_out)
    return rgb_out
