"""Luminance quantization (Part III of the tutorial, "Luminance Mapping").

Winnemöller et al. (2006) quantize luminance softly:
``Q(x) = q_nearest + (dq / 2) tanh(phi_q (f(x) - q_nearest))``, with ``q_nearest`` the bin
boundary nearest to ``f(x)`` and ``dq`` the bin width.  A large ``phi_q`` gives flat toon bands
(sharp quantization), a small one keeps soft shading (smooth quantization, a paint-like look).
``phi_q`` adapts to the image: it is mapped linearly from the luminance gradient magnitude, so
transitions are sharp where the image has an edge anyway and soft in slow gradients, where a hard
band boundary would be a false contour.

The technique ``quantize`` first smooths the image with ``iterations`` rounds of the
xy-separable bilateral filter, as Winnemöller et al. quantize the abstracted image, not the
photo; the pipelines that quantize (``abstraction`` and its kin) run their own bilateral
filter and take :class:`QuantizationParams` alone.
"""

from __future__ import annotations

from typing import Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..errors import ParameterError
from ..image import check_channel, check_image, lab_to_rgb, luma, rgb_to_lab
from ..params import Params, param
from ..registry import register
from .bilateral import RangeSigma, SpatialSigma, xy_separable_bilateral_lab

__all__ = ["QuantizationParams", "QuantizeParams", "quantize", "quantize_luminance", "luminance_gradient"]


class QuantizationParams(Params):
    """Winnemöller's soft luminance quantization; pipelines that quantize inherit these fields."""

    bins: int = param(8, "Number of luminance bins.", symbol="q", ge=2, le=32)
    sharpness_min: float = param(3.0, "Quantization sharpness in flat regions (per L unit).",
                                 symbol="Lambda_phi", ge=0.0, le=50.0)
    sharpness_max: float = param(14.0, "Quantization sharpness at strong gradients (per L unit).",
                                 symbol="Omega_phi", ge=0.0, le=50.0)
    gradient_min: float = param(0.0, "Luminance gradient (L units per pixel) mapped to the lowest sharpness.",
                                symbol="Lambda_delta", ge=0.0, le=50.0)
    gradient_max: float = param(2.0, "Luminance gradient (L units per pixel) mapped to the highest sharpness.",
                                symbol="Omega_delta", ge=0.0, le=50.0)

    @model_validator(mode="after")
    def _quantization_consistent(self) -> Self:
        if self.sharpness_min > self.sharpness_max:
            raise ValueError(f"sharpness_min ({self.sharpness_min:g}) must not exceed "
                             f"sharpness_max ({self.sharpness_max:g})")
        if self.gradient_min >= self.gradient_max:
            raise ValueError(f"gradient_min ({self.gradient_min:g}) must be below "
                             f"gradient_max ({self.gradient_max:g})")
        return self

    def quantize_L(self, L: np.ndarray) -> np.ndarray:
        """Apply this quantization to a CIE L plane (values in [0, 100])."""
        return quantize_luminance(L, bins=self.bins, sharpness_min=self.sharpness_min,
                                  sharpness_max=self.sharpness_max,
                                  gradient_min=self.gradient_min, gradient_max=self.gradient_max)


class QuantizeParams(QuantizationParams):
    """Parameters of the technique ``quantize``: the quantization and the smoothing before it."""

    iterations: int = param(2, "Rounds of the xy-separable bilateral filter before the quantization: "
                            "noise near a band boundary would flip between two bands (speckle); "
                            "0 quantizes the image as it is.", symbol="n_a", ge=0, le=12)
    spatial_sigma: SpatialSigma
    range_sigma: RangeSigma


@register("quantize", params=QuantizeParams, kind="image", references=["winnemoller2006"])
def quantize(image: np.ndarray, params: QuantizeParams | None = None, /, **overrides) -> np.ndarray:
    """Soft luminance quantization: flat toon bands (sharp) or soft paint shading (smooth).

    The CIE L channel is quantized into ``bins`` bins with gradient-adaptive sharpness; a and b
    are kept.  See :func:`quantize_luminance`.

    Notes
    -----
    Winnemöller et al. quantize the output of their bilateral abstraction (``n_a`` rounds);
    this technique, quantization on its own, runs ``iterations`` rounds of the same
    xy-separable filter first (``spatial_sigma``, ``range_sigma``), and takes ``a`` and ``b``
    from the smoothed image too.  Quantizing the photo itself (``iterations = 0``) turns JPEG
    noise near a band boundary into speckle: on grey noise of 8/255 (blurred 2 px, JPEG q75)
    at a boundary, 17 one-band specks per 10 000 pixels, 2 after two rounds.
    """
    p = QuantizeParams.from_call(params, overrides)
    img = check_image(image)
    lab = rgb_to_lab(img, planar=True)
    if p.iterations:
        lab = xy_separable_bilateral_lab(lab, sigma_d=p.spatial_sigma, sigma_r=p.range_sigma,
                                         iterations=p.iterations, planar=True)
    lab[0] = p.quantize_L(lab[0])
    out = lab_to_rgb(lab, planar=True)
    debug.view("quantized", out)
    return luma(out) if img.ndim == 2 else out


def luminance_gradient(channel: np.ndarray) -> np.ndarray:
    """Sobel gradient magnitude per pixel (the Sobel sum divided by 8), float32 (H, W)."""
    import cv2

    gx = cv2.Sobel(channel, cv2.CV_32F, 1, 0, ksize=3, scale=0.125, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(channel, cv2.CV_32F, 0, 1, ksize=3, scale=0.125, borderType=cv2.BORDER_REPLICATE)
    return cv2.magnitude(gx, gy)


def quantize_luminance(
    channel: np.ndarray,
    *,
    bins: int,
    sharpness_min: float,
    sharpness_max: float,
    gradient_min: float = 0.0,
    gradient_max: float = 2.0,
    value_range: tuple[float, float] = (0.0, 100.0),
) -> np.ndarray:
    """Soft luminance quantization with gradient-adaptive sharpness.

    Parameters
    ----------
    channel : numpy.ndarray
        ``(H, W)`` float32 luminance, e.g. CIE L in [0, 100].
    bins : int
        Number of bins q over *value_range*.
    sharpness_min, sharpness_max : float
        Range [Lambda_phi, Omega_phi] of phi_q (per unit of *channel*).
    gradient_min, gradient_max : float
        Gradient magnitudes [Lambda_delta, Omega_delta] (units of *channel* per pixel) mapped
        onto that range; gradients are clamped to it.  Equal sharpnesses disable adaptation.
    value_range : (float, float)
        Range split into bins.

    Returns
    -------
    numpy.ndarray
        Quantized ``(H, W)`` float32, within *value_range*.

    References
    ----------
    .. [1] H. Winnemöller, S. C. Olsen and B. Gooch. "Real-Time Video Abstraction".
       ACM SIGGRAPH, 2006.
    """
    arr = check_channel(channel, name="quantization input")
    if bins < 1:
        raise ParameterError(f"bins must be >= 1, got {bins}")
    if sharpness_min < 0 or sharpness_max < sharpness_min:
        raise ParameterError(
            f"need 0 <= sharpness_min <= sharpness_max, got {sharpness_min}, {sharpness_max}")
    lo, hi = value_range
    f32 = np.float32
    # phi_q from the clamped gradient, mapped linearly onto [sharpness_min, sharpness_max]
    t = luminance_gradient(arr)
    t -= f32(gradient_min)
    t *= f32(1.0 / (gradient_max - gradient_min)) if gradient_max > gradient_min else f32(0.0)
    np.clip(t, 0.0, 1.0, out=t)
    phi = t
    phi *= f32(sharpness_max - sharpness_min)
    phi += f32(sharpness_min)
    dq = f32((hi - lo) / bins)
    nearest = np.floor((arr - f32(lo)) / dq + f32(0.5))  # index of the nearest bin boundary
    nearest *= dq
    nearest += f32(lo)
    # Q = q_nearest + dq/2 tanh(phi_q (f - q_nearest)); NumPy's float32 tanh is SIMD
    arg = arr - nearest
    arg *= phi
    np.tanh(arg, out=arg)
    arg *= f32(0.5) * dq
    arg += nearest
    np.clip(arg, f32(lo), f32(hi), out=arg)
    return arg
