"""The isotropic difference-of-Gaussians family (Part III of the tutorial, "Difference of
Gaussians"): the operators under the techniques ``dog`` (:mod:`.dog`) and ``xdog`` (:mod:`.xdog`).

The isotropic operators on a single channel (CIE L in [0, 100] unless said otherwise):

* :func:`dog_response` -- ``G_sigma - tau G_{k sigma}``, the signed DoG (``k = 1.6``, the
  tutorial's "good engineering solution" of Marr & Hildreth);
* :func:`dog_smooth_threshold` -- Winnemöller et al. (2006): ``1`` where the DoG is positive,
  ``1 + tanh(phi_e DoG)`` elsewhere;
* :func:`xdog_sharpen`, :func:`soft_threshold`, :func:`isotropic_xdog` -- the eXtended DoG of
  Winnemöller, Kyprianidis & Olsen (2012) in its sharpening form
  ``S = (1 + p) G_sigma - p G_{k sigma} = G_sigma + p (G_sigma - G_{k sigma})`` with the soft
  threshold ``T = 1`` if ``S >= epsilon`` else ``1 + tanh(phi (S - epsilon))``;
* :func:`hatch_threshold` -- tone-dependent hatching: the XDoG threshold applied to the
  sharpened image plus a line pattern (our reading of the papers' "XDoG-hatching" look);
* :func:`line_hysteresis` -- Canny's hysteresis on a drawing's soft value: faint lines that
  never reach a dark core (noise, texture) are dropped.

Since ``S = (1 + p) (G_sigma - tau G_{k sigma})`` with ``tau = p / (1 + p)``, the XDoG with
``epsilon = 0`` is exactly Winnemöller's thresholded DoG with that ``tau`` and
``phi_e = (1 + p) phi``; with ``p = 0`` it thresholds the blurred image itself (a tone
threshold).  The flow-based variants live in :mod:`brushwork.filters.flow_dog`, which also
uses the argument checks here (:func:`positive_number`, :func:`finite_number`,
:func:`sigma_ratio`); :func:`as_line_drawing` puts a drawing into the input's layout for the
three line-drawing techniques.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np

from .. import debug
from ..errors import ParameterError
from ..fields.blur import gaussian_blur
from ..image import check_channel
from ..params import param

__all__ = ["dog_smooth_threshold", "dog_response", "xdog_sharpen", "soft_threshold",
           "isotropic_xdog", "hatch_threshold", "line_hysteresis", "as_line_drawing",
           "positive_number", "finite_number", "sigma_ratio", "SIGMA_RATIO", "EdgeSigma",
           "EdgeSensitivity", "EdgeSharpness", "LineHysteresis"]

SIGMA_RATIO = 1.6  # sigma_i = 1.6 sigma_e, the tutorial's "good engineering solution" (Marr-Hildreth)

# The DoG edge pass's parameters, ``edge_sigma``, ``edge_sensitivity`` and ``edge_sharpness`` in
# every technique that draws DoG edges: dog, coherent-lines (Kang's sigma_c and rho) and the three
# abstraction pipelines.  Winnemöller's symbols.
EdgeSigma = Annotated[float, param(1.0, "Scale of the DoG edges (surround 1.6 sigma_e), in pixels.",
                                   symbol="sigma_e", ge=0.3, le=5.0, unit="px")]
EdgeSensitivity = Annotated[float, param(0.98, "DoG sensitivity: weight of the surround Gaussian; lower "
                                         "values suppress more weak edges.", symbol="tau",
                                         ge=0.5, le=1.0)]
EdgeSharpness = Annotated[float, param(2.0, "Fall-off sharpness of the DoG threshold (per L unit).",
                                       symbol="phi_e", ge=0.05, le=20.0)]
# The hysteresis of the line drawings (``line_hysteresis`` in dog and coherent-lines): Canny's
# two thresholds on the drawing's own soft value.
LineHysteresis = Annotated[float, param(0.1, "Hysteresis: a connected line is kept only if it is somewhere "
                                        "darker than this (0 ink, 1 paper); lines that stay fainter, "
                                        "the worms of noise and texture, are dropped; 1 turns it off.",
                                        symbol="T_h", ge=0.0, le=1.0)]


def dog_smooth_threshold(channel: np.ndarray, *, sigma_e: float, tau: float, phi_e: float) -> np.ndarray:
    """Winnemöller's smoothly thresholded DoG edges.

    ``D = 1`` where ``G_sigma_e * f - tau G_{1.6 sigma_e} * f > 0``, else
    ``1 + tanh(phi_e (G_sigma_e * f - tau G_{1.6 sigma_e} * f))``: white paper with dark lines on
    the dark side of each edge, whose darkness falls off smoothly with the response.

    Parameters
    ----------
    channel : numpy.ndarray
        ``(H, W)`` float32, e.g. CIE L in [0, 100] (the scale phi_e is tuned for).
    sigma_e : float
        Scale of the edge Gaussian, in pixels.
    tau : float
        Sensitivity; below 1 it suppresses the weak response of flat regions (about 0.98).
    phi_e : float
        Sharpness of the fall-off (about 0.75 to 5 for L in [0, 100]).

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32 in [0, 1]: 1 paper, 0 ink.

    References
    ----------
    .. [1] H. Winnemöller, S. C. Olsen and B. Gooch. "Real-Time Video Abstraction".
       ACM SIGGRAPH, 2006.
    """
    arr = check_channel(channel, name="DoG input")
    blur_e = gaussian_blur(arr, sigma_e)
    blur_i = gaussian_blur(arr, SIGMA_RATIO * sigma_e)
    # NumPy's float32 tanh is SIMD-vectorized; numba's is a scalar call
    d = blur_e - np.float32(tau) * blur_i
    debug.view("dog-response", d, "signed")
    np.minimum(d, 0.0, out=d)
    d *= np.float32(phi_e)
    np.tanh(d, out=d)
    d += 1.0
    return d


def positive_number(value, name: str) -> float:
    """*value* as a finite float > 0, else a ParameterError naming *name*."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number > 0, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def finite_number(value, name: str, lo: float = -math.inf) -> float:
    """*value* as a finite float >= *lo*, else a ParameterError naming *name*."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a finite number, got {value!r}") from None
    if not (math.isfinite(v) and v >= lo):
        bound = f" >= {lo:g}" if lo > -math.inf else ""
        raise ParameterError(f"{name} must be a finite number{bound}, got {value!r}")
    return v


def sigma_ratio(k) -> float:
    """The ratio *k* of a DoG's two sigmas as a float > 1, else a ParameterError."""
    v = positive_number(k, "k")
    if v <= 1.0:
        raise ParameterError(f"k (the ratio of the two Gaussians' sigmas) must be > 1, got {k!r}")
    return v


def dog_response(channel: np.ndarray, *, sigma_e: float, tau: float = 1.0,
                 k: float = SIGMA_RATIO) -> np.ndarray:
    """Signed difference of Gaussians ``G_sigma_e * f - tau G_{k sigma_e} * f``.

    Parameters
    ----------
    channel : numpy.ndarray
        ``(H, W)`` float array of any range (e.g. CIE L in [0, 100]); not modified.
    sigma_e : float
        Scale of the centre Gaussian, in pixels (> 0).
    tau : float
        Weight of the surround Gaussian (>= 0); 1 is the plain DoG, below 1 flat regions
        respond with ``(1 - tau) f`` > 0.
    k : float
        Ratio ``sigma_surround / sigma_e`` (> 1); 1.6 approximates the Laplacian of Gaussian.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32 response; negative on the dark side of an edge.
    """
    arr = check_channel(channel, name="DoG input")
    s = positive_number(sigma_e, "sigma_e")
    t = finite_number(tau, "tau", 0.0)
    d = gaussian_blur(arr, s)
    d -= np.float32(t) * gaussian_blur(arr, sigma_ratio(k) * s)
    return d


def xdog_sharpen(channel: np.ndarray, *, sigma: float, p: float, k: float = SIGMA_RATIO) -> np.ndarray:
    """The XDoG's sharpened image ``S = (1 + p) G_sigma * f - p G_{k sigma} * f``.

    Flat regions keep their value (``S = f``); edges overshoot on the bright side and
    undershoot on the dark side by ``p`` times the DoG (an unsharp mask of strength ``p``).
    *p* must be >= 0; *sigma* > 0; *k* > 1.
    """
    arr = check_channel(channel, name="XDoG input")
    s = positive_number(sigma, "sigma")
    pp = finite_number(p, "p", 0.0)
    out = gaussian_blur(arr, s)
    out *= np.float32(1.0 + pp)
    out -= np.float32(pp) * gaussian_blur(arr, sigma_ratio(k) * s)
    return out


def soft_threshold(values: np.ndarray, *, epsilon: float, phi: float) -> np.ndarray:
    """XDoG soft threshold: ``1`` where ``values >= epsilon``, else ``1 + tanh(phi (values - epsilon))``.

    *values* is any float ``(H, W)`` array (not modified); *phi* > 0 sets the softness (large:
    a hard black-and-white step at *epsilon*).  Returns float32 in [0, 1].
    """
    arr = check_channel(values, name="threshold input")
    e = finite_number(epsilon, "epsilon")
    f = positive_number(phi, "phi")
    out = arr - np.float32(e)
    np.minimum(out, 0.0, out=out)
    out *= np.float32(f)
    np.tanh(out, out=out)  # NumPy's float32 tanh is SIMD; numba's is a scalar call
    out += 1.0
    return out


def isotropic_xdog(channel: np.ndarray, *, sigma: float, p: float, epsilon: float, phi: float,
                   k: float = SIGMA_RATIO) -> np.ndarray:
    """Isotropic XDoG: ``soft_threshold(xdog_sharpen(channel), epsilon, phi)``, in [0, 1].

    Parameters
    ----------
    channel : numpy.ndarray
        ``(H, W)`` float, CIE L in [0, 100] (the scale the parameters are given in).
    sigma, p, k : float
        Scale, sharpening strength and Gaussian ratio of :func:`xdog_sharpen`.
    epsilon, phi : float
        Threshold (in units of *channel*) and softness of :func:`soft_threshold`.

    References
    ----------
    .. [1] H. Winnemöller, J. E. Kyprianidis and S. C. Olsen. "XDoG: An eXtended
       difference-of-Gaussians compendium including advanced image stylization".
       Computers & Graphics 36(6), 2012.
    """
    s = xdog_sharpen(channel, sigma=sigma, p=p, k=k)
    debug.view("xdog-sharpened", s, "scalar")
    return soft_threshold(s, epsilon=epsilon, phi=phi)


def hatch_threshold(sharpened: np.ndarray, *, epsilon: float, phi: float, layers: int = 2,
                    spacing: float = 6.0, angle: float = 45.0, depth: float = 30.0) -> np.ndarray:
    """Threshold hatching: layers of parallel lines that appear and thicken as the tone darkens.

    Layer ``l = 0..layers-1`` is ``soft_threshold(S + depth h_l, epsilon - l depth / 2, phi)``
    with ``h_l = (1 + cos(2 pi u_l / spacing)) / 2`` a cosine pattern of lines, ``u_l`` the
    distance across them.  Layer 0 runs at *angle*, layer 1 crosses it at right angles, layers
    2 and 3 bisect those.  A pixel is inked where the sharpened tone ``S`` falls below the
    layer's threshold by more than its pattern margin, so lines appear as hairlines and
    thicken as the tone darkens; the layers multiply.  Where ``S >= epsilon`` nothing is
    drawn; edges keep the XDoG's dark undershoot.

    Parameters
    ----------
    sharpened : numpy.ndarray
        ``(H, W)`` XDoG sharpened image ``S`` (L units), e.g. from :func:`xdog_sharpen`.
    epsilon, phi : float
        Threshold of the first (lightest) layer and the softness, as in :func:`soft_threshold`.
    layers : int
        Number of hatching layers, 1 to 4; layer ``l`` starts ``l depth / 2`` L units darker.
    spacing : float
        Distance between neighbouring lines, in pixels (>= 2).
    angle : float
        Direction of the first layer's lines in degrees, counter-clockwise from +x on screen.
    depth : float
        Tone range (L units, > 0) over which a layer goes from hairlines to solid.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32 in [0, 1], 1 paper, 0 ink.
    """
    s = check_channel(sharpened, name="hatching input")
    if isinstance(layers, bool) or not isinstance(layers, (int, np.integer)) or not 1 <= layers <= 4:
        raise ParameterError(f"layers must be an integer in [1, 4], got {layers!r}")
    sp = finite_number(spacing, "spacing", 2.0)
    dep = positive_number(depth, "depth")
    ang = finite_number(angle, "angle")
    h, w = s.shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    out = np.ones_like(s)
    for layer in range(layers):
        theta = math.radians(ang + (90.0 if layer % 2 else 0.0) + 45.0 * (layer // 2))
        u = xx * np.float32(-math.sin(theta)) - yy * np.float32(math.cos(theta))  # across the lines
        pattern = np.cos(u * np.float32(2.0 * math.pi / sp))
        pattern += 1.0
        pattern *= np.float32(0.5 * dep)
        pattern += s
        out *= soft_threshold(pattern, epsilon=epsilon - 0.5 * dep * layer, phi=phi)
    return out


def line_hysteresis(drawing: np.ndarray, *, strong: float, visible: float = 0.9) -> np.ndarray:
    """Hysteresis on a line drawing (1 paper, 0 ink): Canny's two thresholds on its soft value.

    A line is a connected set (8-neighbours) of pixels below *visible*; it is kept if one of
    its pixels is below *strong*, and turned to paper otherwise.  Weak stretches of a real line
    survive because they hang on its dark core; noise and low-contrast texture make short,
    faint worms that never get dark, and go.  ``strong >= visible`` keeps everything.  Returns
    a float32 copy; *drawing* is not modified.
    """
    from scipy import ndimage

    arr = check_channel(drawing, name="line drawing")
    out = np.array(arr, dtype=np.float32, copy=True)
    if strong >= visible:
        return out
    weak = arr < np.float32(visible)
    labels, n = ndimage.label(weak, structure=np.ones((3, 3), bool))
    keep = np.zeros(n + 1, dtype=bool)
    keep[labels[arr < np.float32(strong)]] = True
    keep[0] = True  # the paper itself
    out[~keep[labels]] = 1.0
    return out


def as_line_drawing(gray: np.ndarray, like: np.ndarray) -> np.ndarray:
    """A line drawing in the layout of the image *like*: ``(H, W)`` for gray, three equal
    channels for RGB; clipped to [0, 1], float32."""
    out = np.clip(gray, 0.0, 1.0).astype(np.float32, copy=False)
    if like.ndim == 2:
        return np.ascontiguousarray(out)
    return np.repeat(out[..., None], 3, axis=2)
