"""Flow-based difference of Gaussians: FDoG (Kang, Lee & Chui 2007) and its separable form
on the structure tensor (Kyprianidis & Döllner 2008), and the flow-based XDoG (Winnemöller,
Kyprianidis & Olsen 2012).

Instead of an isotropic 2-D DoG, the edge response is built from two 1-D filters guided by a
field of edge tangents ``t`` (the ETF of :func:`brushwork.fields.edge_tangent_flow`, or the
minor eigenvectors of the smoothed structure tensor, :func:`brushwork.fields.tensor_eigen`):

1. across the flow, ``F(x) = sum_u f(u) I(x + u n(x))`` with ``n`` the gradient direction
   (normal of ``t``) and the DoG profile ``f = G_sigma_c - rho G_{1.6 sigma_c}`` (Kang's
   symbols; ``sigma_e`` and ``tau`` in Winnemöller's);
2. along the flow, ``H(x) = sum_s G_sigma_m(s) F(c_x(s))`` with ``c_x`` the stream line of
   ``t`` through ``x``, parametrised by arc length;
3. a threshold: Kang's binary ``H~ = 0`` if ``H < 0`` and ``1 + tanh(H) < tau``, else 1
   (:func:`kang_threshold`), or Winnemöller's smooth one, ``1`` where ``H >= epsilon`` else
   ``1 + tanh(phi_e (H - epsilon))`` (:func:`brushwork.filters.isotropic_dog.soft_threshold`).

The public functions take a precomputed tangent field, so a pipeline that also uses the field
for smoothing computes it once; :func:`etf_tangent` and :func:`tensor_tangent` compute the two
kinds of field (with their debug views) for the line-drawing techniques.  Borders replicate the edge pixel across the flow; stream lines
stop at the border (their weights are renormalised).
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np

from .. import debug
from ..errors import InputError, ParameterError
from ..fields import edge_tangent_flow, structure_tensor, tensor_eigen
from ..image import check_channel, rgb_to_lab
from ..params import param
from ..progress import report
from .bilateral import xy_separable_bilateral_lab
from .isotropic_dog import (SIGMA_RATIO, finite_number, line_hysteresis, positive_number, sigma_ratio,
                            soft_threshold)
from .oriented_bilateral import flow_bilateral_lab, oriented_bilateral_lab

__all__ = ["gradient_dog", "flow_smooth", "flow_dog", "flow_xdog", "kang_threshold",
           "coherent_lines", "dog_profile", "etf_tangent", "tensor_tangent", "edge_prefilter",
           "KANG_SCALE", "EdgeSmoothing", "LineThreshold", "EdgeIterations"]

_DOG_PRECISION = 3.0   # the profile reaches 3 surround sigmas (xdog-demo's precision_e)
_FLOW_PRECISION = 2.0  # stream lines reach 2 sigma_m each way (flowabs, xdog-demo)
KANG_SCALE = 255.0     # coherent_lines works on gray levels 0..255 like Kang's implementation

# The flow-based DoG pass's parameter, ``edge_smoothing`` in dog, xdog, coherent-lines and the
# flow pipelines; and Kang's binary threshold, ``line_threshold`` (coherent-lines).
EdgeSmoothing = Annotated[float, param(3.0, "Scale of the smoothing of the edges along the flow: the "
                                       "length over which edge evidence is collected, in pixels.",
                                       symbol="sigma_m", ge=0.5, le=20.0, unit="px")]
LineThreshold = Annotated[float, param(0.5, "Kang's line threshold on 1 + tanh(H): higher draws more and "
                                       "thicker lines.", symbol="tau", ge=0.0, le=1.0)]
# The edge-preserving smoothing the DoG line drawings run first (``edge_iterations``), as the
# pipelines they come from do: Winnemöller's n_e bilateral rounds before the DoG, Kang 2009's FBL
# before the FDoG, Kyprianidis & Döllner's OABF before the separable FDoG.
EdgeIterations = Annotated[int, param(2, "Edge-preserving smoothing before the edges are extracted: rounds "
                                      "of the bilateral filter (along the flow for the flow methods) "
                                      "that flatten noise and low-contrast texture, which the DoG "
                                      "would ink as worms; 0 turns it off.", symbol="n_e", ge=0, le=12)]


def tensor_tangent(image: np.ndarray, sigma: float) -> np.ndarray:
    """Minor eigenvectors of the structure tensor of *image* smoothed by *sigma* (debug view
    ``tensor-flow``): the flow of the separable FDoG and the flow-based XDoG."""
    tangent = tensor_eigen(structure_tensor(image, sigma_smooth=sigma)).tangent
    debug.view("tensor-flow", tangent, "flow")
    return tangent


def etf_tangent(image: np.ndarray, radius: int, iterations: int, eta: float = 1.0) -> np.ndarray:
    """Kang's edge tangent flow of *image* (debug view ``etf``): the flow of the FDoG."""
    tangent = edge_tangent_flow(image, radius=radius, iterations=iterations, eta=eta).tangent
    debug.view("etf", tangent, "flow")
    return tangent


def edge_prefilter(image: np.ndarray, iterations: int, *, sigma_d: float, sigma_r: float,
                   tangent: np.ndarray | None = None, kind: str = "xy",
                   sigma_g: float | None = None) -> np.ndarray:
    """The edge-preserving smoothing before a DoG line drawing: planar CIE Lab ``(3, H, W)``.

    *iterations* rounds (Winnemöller's ``n_e``) of the bilateral filter with spatial sigma
    *sigma_d* (px) and range sigma *sigma_r* (Lab units): *kind* ``"xy"`` the xy-separable
    filter (Winnemöller et al. 2006), ``"oriented"`` the orientation-aligned filter along
    *tangent* (OABF, Kyprianidis & Döllner 2008), ``"flow"`` the flow-based filter along the
    stream lines of *tangent* with cross sigma *sigma_g* (FBL, Kang et al. 2009).  Variations
    below about ``sigma_r`` (noise, JPEG blocks, the weave of dark cloth) are flattened, edges of
    a higher contrast kept; 0 rounds returns the Lab image as it is.  Debug view
    ``edge-prefilter``.
    """
    lab = rgb_to_lab(image, planar=True)
    if iterations == 0:
        return lab
    if kind == "xy":
        out = xy_separable_bilateral_lab(lab, sigma_d=sigma_d, sigma_r=sigma_r, iterations=iterations,
                                         planar=True)
    elif kind == "oriented":
        out = oriented_bilateral_lab(lab, tangent, sigma_d=sigma_d, sigma_r=sigma_r, iterations=iterations)
    elif kind == "flow":
        out = flow_bilateral_lab(lab, tangent, sigma_d=sigma_d, sigma_r=sigma_r, sigma_g=sigma_g,
                                 iterations=iterations)
    else:
        raise ParameterError(f"kind must be xy, oriented or flow, got {kind!r}")
    debug.view("edge-prefilter", out, "lab")
    return out


def _check_tangent(tangent, shape) -> np.ndarray:
    arr = np.asarray(tangent)
    if arr.ndim != 3 or arr.shape[2] != 2 or arr.dtype.kind != "f":
        raise InputError(f"tangent must be a float (H, W, 2) field of unit vectors, "
                         f"got {arr.dtype} {arr.shape}")
    if arr.shape[:2] != tuple(shape):
        raise InputError(f"tangent field {arr.shape[:2]} and image {tuple(shape)} differ in size")
    out = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.isfinite(out).all():
        raise InputError("tangent field contains NaN or infinite values")
    return out


def dog_profile(sigma: float, k: float, centre: float, surround: float) -> np.ndarray:
    """Samples ``centre g_sigma(u) - surround g_{k sigma}(u)``, ``u = -r..r``, each Gaussian
    normalised to sum 1 over the samples; ``r = ceil(3 k sigma)``."""
    r = max(1, int(math.ceil(_DOG_PRECISION * k * sigma)))
    u = np.arange(-r, r + 1, dtype=np.float64)
    ge = np.exp(-0.5 * (u / sigma) ** 2)
    gs = np.exp(-0.5 * (u / (k * sigma)) ** 2)
    return (centre * ge / ge.sum() - surround * gs / gs.sum()).astype(np.float32)


def _flow_weights(sigma_m: float) -> np.ndarray:
    n = max(1, int(math.ceil(_FLOW_PRECISION * sigma_m)))
    s = np.arange(n + 1, dtype=np.float64)
    return np.exp(-0.5 * (s / sigma_m) ** 2).astype(np.float32)


def _across(arr: np.ndarray, field: np.ndarray, profile: np.ndarray) -> np.ndarray:
    from . import _dog_kernels  # numba loads lazily so `brushwork --help` stays instant

    out = np.empty_like(arr)
    _dog_kernels.gradient_dog(arr, field, profile, out)
    return out


def _along(arr: np.ndarray, field: np.ndarray, sigma_m: float) -> np.ndarray:
    from . import _dog_kernels

    out = np.empty_like(arr)
    _dog_kernels.flow_smooth(arr, field, _flow_weights(sigma_m), out)
    return out


def gradient_dog(luminance: np.ndarray, tangent: np.ndarray, *, sigma_e: float, tau: float = 1.0,
                 k: float = SIGMA_RATIO) -> np.ndarray:
    """1-D DoG across the flow: ``F = sum_u (G_sigma_e(u) - tau G_{k sigma_e}(u)) I(x + u n)``.

    Parameters
    ----------
    luminance : numpy.ndarray
        ``(H, W)`` float channel of any range; not modified.
    tangent : numpy.ndarray
        ``(H, W, 2)`` unit tangents ``(x, y)`` (sign irrelevant); the profile runs along the
        normal ``n = (-t_y, t_x)``, sampled bilinearly at unit steps out to ``3 k sigma_e``.
    sigma_e, tau, k : float
        Centre scale in pixels (> 0), surround weight (>= 0) and sigma ratio (> 1).

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32 signed response (negative on the dark side of an edge).
    """
    arr = check_channel(luminance, name="FDoG input")
    field = _check_tangent(tangent, arr.shape)
    s = positive_number(sigma_e, "sigma_e")
    return _across(arr, field, dog_profile(s, sigma_ratio(k), 1.0, finite_number(tau, "tau", 0.0)))


def flow_smooth(values: np.ndarray, tangent: np.ndarray, *, sigma_m: float) -> np.ndarray:
    """Gaussian smoothing along the stream lines of *tangent* (a Gaussian-weighted LIC).

    Stream lines are traced from each pixel centre both ways with midpoint (RK2) steps of one
    pixel, out to ``2 sigma_m``; the field is read at the nearest pixel and aligned with the
    previous step, *values* are sampled bilinearly.  Returns ``(H, W)`` float32.
    """
    arr = check_channel(values, name="flow smoothing input")
    field = _check_tangent(tangent, arr.shape)
    return _along(arr, field, positive_number(sigma_m, "sigma_m"))


def flow_dog(luminance: np.ndarray, tangent: np.ndarray, *, sigma_e: float = 1.0, sigma_m: float = 3.0,
             tau: float = 0.99, phi_e: float = 2.0, epsilon: float = 0.0, k: float = SIGMA_RATIO,
             return_response: bool = False):
    """Flow-based DoG edges with Winnemöller's smooth threshold.

    With the ETF as *tangent* this is Kang et al.'s FDoG; with the minor eigenvectors of the
    smoothed structure tensor it is Kyprianidis & Döllner's separable FDoG.

    Parameters
    ----------
    luminance : numpy.ndarray
        ``(H, W)`` float, CIE L in [0, 100] (the scale *phi_e* and *epsilon* are given in).
    tangent : numpy.ndarray
        ``(H, W, 2)`` unit tangent field, e.g. ``edge_tangent_flow(img).tangent`` or
        ``tensor_eigen(structure_tensor(img)).tangent``.
    sigma_e : float
        Scale of the DoG across the flow, in pixels (surround ``k sigma_e``).
    sigma_m : float
        Scale of the Gaussian along the flow, in pixels: the length over which edge evidence
        is collected.
    tau : float
        Surround weight (sensitivity), typically 0.98-0.99.
    phi_e : float
        Softness of the threshold (per L unit, > 0).
    epsilon : float
        Threshold level (L units); 0 is Winnemöller's.
    k : float
        Sigma ratio of the two Gaussians (> 1).
    return_response : bool
        Also return the raw response ``H`` before thresholding.

    Returns
    -------
    numpy.ndarray or (numpy.ndarray, numpy.ndarray)
        ``(H, W)`` float32 edges in [0, 1] (1 paper, 0 ink), and ``H`` when asked.
    """
    arr = check_channel(luminance, name="FDoG input")
    field = _check_tangent(tangent, arr.shape)
    f = _across(arr, field, dog_profile(positive_number(sigma_e, "sigma_e"), sigma_ratio(k), 1.0,
                                        finite_number(tau, "tau", 0.0)))
    debug.view("fdog-across", f, "signed")
    response = _along(f, field, positive_number(sigma_m, "sigma_m"))
    debug.view("fdog-response", response, "signed")
    edges = soft_threshold(response, epsilon=epsilon, phi=phi_e)
    return (edges, response) if return_response else edges


def flow_xdog(luminance: np.ndarray, tangent: np.ndarray, *, sigma: float = 1.4, sigma_m: float = 4.4,
              p: float = 21.7, epsilon: float = 79.5, phi: float = 0.017, k: float = SIGMA_RATIO,
              return_response: bool = False):
    """Flow-based XDoG: the sharpened image ``S = (1 + p) G_sigma - p G_{k sigma}`` taken across
    the flow, smoothed along it, then soft-thresholded at *epsilon* with softness *phi*.

    Defaults are those of Kyprianidis' XDoG reference program (L in [0, 100]).  Returns the
    result in [0, 1] and, when asked, the smoothed sharpened image ``S``.
    """
    arr = check_channel(luminance, name="XDoG input")
    field = _check_tangent(tangent, arr.shape)
    pp = finite_number(p, "p", 0.0)
    s = _across(arr, field, dog_profile(positive_number(sigma, "sigma"), sigma_ratio(k), 1.0 + pp, pp))
    s = _along(s, field, positive_number(sigma_m, "sigma_m"))
    debug.view("xdog-sharpened", s, "scalar")
    out = soft_threshold(s, epsilon=epsilon, phi=phi)
    return (out, s) if return_response else out


def kang_threshold(response: np.ndarray, *, tau: float) -> np.ndarray:
    """Kang's binary threshold: 0 (ink) where ``H < 0`` and ``1 + tanh(H) < tau``, else 1.

    *tau* in [0, 1]; returns float32 0/1.
    """
    arr = check_channel(response, name="FDoG response")
    t = finite_number(tau, "tau", 0.0)
    if t > 1.0:
        raise ParameterError(f"tau must be in [0, 1], got {tau!r}")
    soft = np.tanh(np.minimum(arr, 0.0))
    soft += 1.0
    return (soft >= np.float32(t)).astype(np.float32)


def coherent_lines(gray: np.ndarray, tangent: np.ndarray, *, sigma_c: float = 1.0, sigma_m: float = 3.0,
                   rho: float = 0.99, tau: float = 0.5, iterations: int = 1, binary: bool = True,
                   hysteresis: float = 1.0, return_response: bool = False):
    """Kang et al.'s coherent line drawing from a gray image and its edge tangent flow.

    Parameters
    ----------
    gray : numpy.ndarray
        ``(H, W)`` float gray image in [0, 1] (e.g. luma); it is filtered as gray levels
        0..255 (``KANG_SCALE``) like Kang's implementation, which *tau* and *rho* assume.
    tangent : numpy.ndarray
        ``(H, W, 2)`` edge tangent flow of the image.
    sigma_c, sigma_m : float
        Scale of the DoG across the flow (``sigma_s = 1.6 sigma_c``) and of the Gaussian along
        it, in pixels.
    rho : float
        Noise level of the DoG, ``f = G_sigma_c - rho G_sigma_s`` (0.97-1.0; 0.99 typical).
    tau : float
        Threshold of ``1 + tanh(H)`` in [0, 1]: higher draws more and thicker lines.
    iterations : int
        FDoG passes, 1 to 10.  Each further pass filters the original image with the black
        pixels of the previous result superimposed (Kang's iterative FDoG), which closes gaps
        and suppresses isolated noise; the flow is kept.
    binary : bool
        Kang's black-and-white output; False returns ``1 + tanh(H)`` clipped to [0, 1]
        (the soft line image before binarisation).
    hysteresis : float
        A line (connected pixels with ``1 + tanh(H) < tau``) is kept only if somewhere
        ``1 + tanh(H) < hysteresis`` (:func:`~brushwork.filters.isotropic_dog.line_hysteresis`),
        in every pass; ``hysteresis >= tau`` (the default 1) is Kang's plain threshold.
    return_response : bool
        Also return the last pass's raw response ``H`` (gray levels).

    Returns
    -------
    numpy.ndarray or (numpy.ndarray, numpy.ndarray)
        ``(H, W)`` float32 line drawing in [0, 1]: black lines (0) on white (1).
    """
    img = check_channel(gray, name="line drawing input")
    field = _check_tangent(tangent, img.shape)
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) \
            or not 1 <= iterations <= 10:
        raise ParameterError(f"iterations must be an integer in [1, 10], got {iterations!r}")
    t = finite_number(tau, "tau", 0.0)
    if t > 1.0:
        raise ParameterError(f"tau must be in [0, 1], got {tau!r}")
    strong = finite_number(hysteresis, "hysteresis", 0.0)
    profile = dog_profile(positive_number(sigma_c, "sigma_c"), SIGMA_RATIO, 1.0, finite_number(rho, "rho", 0.0))
    sm = positive_number(sigma_m, "sigma_m")
    levels = img * np.float32(KANG_SCALE)
    source = levels
    for it in range(iterations):
        response = _along(_across(source, field, profile), field, sm)
        soft = np.tanh(np.minimum(response, 0.0))
        soft += 1.0
        if strong < t:
            soft = line_hysteresis(soft, strong=strong, visible=t)
        lines = (soft >= np.float32(t)).astype(np.float32)  # kang_threshold, after the hysteresis
        report(it + 1, iterations, "FDoG")
        if it + 1 < iterations:
            source = np.where(lines < 0.5, np.float32(0.0), levels)
    debug.view("fdog-response", response, "signed")
    out = lines if binary else soft
    return (out, response) if return_response else out
