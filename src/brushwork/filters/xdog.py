"""The eXtended difference of Gaussians, technique ``xdog`` (Winnemöller, Kyprianidis & Olsen
2012; tutorial Part III, "Difference of Gaussians").

Sharpening, a soft threshold and optional flow guidance: looks from line drawing to pencil
shading, black-and-white thresholding, woodcut and hatching.  The operators live in
:mod:`.isotropic_dog` (isotropic) and :mod:`.flow_dog` (along the smoothed structure tensor's
flow, Kyprianidis & Döllner 2008).  Gray input gives ``(H, W)``; RGB input gives ``(H, W, 3)``
with three equal channels, unless ``colour = true`` multiplies the drawing over the input's
colours.

Like the abstraction pipelines the XDoG comes from, it first smooths the image with
``edge_iterations`` rounds of an edge-preserving bilateral filter (the orientation-aligned one
along the flow, Kyprianidis & Döllner 2008; the xy-separable one for the isotropic method,
Winnemöller et al. 2006): the sharpening ``p`` amplifies noise and low-contrast texture as
much as edges, and without the smoothing JPEG noise and dark cloth turn into worms and rings.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .. import debug
from ..fields.blur import gaussian_blur
from ..image import check_image
from ..fields.structure_tensor import TensorSigma
from ..params import Params, param
from ..registry import register
from .bilateral import RangeSigma, SpatialSigma
from .flow_dog import EdgeIterations, EdgeSmoothing, edge_prefilter, flow_smooth, flow_xdog, tensor_tangent
from .isotropic_dog import as_line_drawing, hatch_threshold, soft_threshold, xdog_sharpen

__all__ = ["XDogParams", "xdog"]


class XDogParams(Params):
    """Parameters of the eXtended difference of Gaussians (defaults: the authors' program)."""

    method: Literal["isotropic", "flow"] = param(
        "flow", "Isotropic XDoG, or flow-based XDoG along the smoothed structure tensor's flow.")
    sigma: float = param(1.4, "Scale of the centre Gaussian, in pixels.", symbol="sigma",
                         ge=0.3, le=10.0, unit="px")
    k: float = param(1.6, "Ratio of the surround Gaussian's scale to sigma.", symbol="k", ge=1.1, le=10.0)
    p: float = param(21.7, "Sharpening strength: S = (1 + p) G_sigma - p G_k_sigma.", symbol="p",
                     ge=0.0, le=200.0)
    epsilon: float = param(79.5, "Threshold on the sharpened image S, in CIE L units; above it "
                           "is white.", symbol="epsilon", ge=-100.0, le=200.0)
    phi: float = param(0.017, "Steepness of the soft threshold, per L unit (large: black and white).",
                       symbol="phi", ge=0.001, le=100.0)
    edge_smoothing: EdgeSmoothing = 4.4  # method flow
    tensor_sigma: TensorSigma = 2.28  # the flow's structure tensor
    antialias: float = param(1.0, "Scale of a final smoothing of the result along the flow "
                             "(isotropic for method isotropic), in pixels; 0 turns it off.",
                             symbol="sigma_a", ge=0.0, le=5.0, unit="px")
    style: Literal["tone", "hatching"] = param(
        "tone", "Tone: the thresholded image itself; hatching: layers of lines that appear and "
        "thicken as the tone darkens.")
    hatch_layers: int = param(2, "Number of hatching layers (style hatching).", ge=1, le=4)
    hatch_spacing: float = param(6.0, "Distance between hatching lines, in pixels.", ge=2.0, le=40.0,
                                 unit="px")
    hatch_angle: float = param(45.0, "Direction of the first hatching layer, in degrees.",
                               ge=-180.0, le=180.0, unit="deg")
    hatch_depth: float = param(30.0, "Tone range over which a hatching layer goes from hairlines "
                               "to solid, in L units.", ge=1.0, le=100.0)
    colour: bool = param(False, "Multiply the drawing over the input's colours instead of "
                         "returning gray.")
    edge_iterations: EdgeIterations  # bilateral rounds before the XDoG
    spatial_sigma: SpatialSigma
    range_sigma: RangeSigma


@register("xdog", params=XDogParams, kind="image",
          references=["winnemoller2012", "kyprianidis2008", "winnemoller2006"])
def xdog(image: np.ndarray, params: XDogParams | None = None, /, **overrides) -> np.ndarray:
    """eXtended difference of Gaussians: sketches, black-and-white thresholding, woodcut, hatching.

    Returns
    -------
    numpy.ndarray
        float32 image in [0, 1] of the input's layout: three equal channels for RGB input unless
        *colour* is on.

    Notes
    -----
    Works on CIE L in [0, 100], like the authors' reference program, whose defaults are the
    defaults here (a pencil-shading look).  ``S = (1 + p) G_sigma - p G_{k sigma}`` is a
    sharpened image (flat regions keep their L), and ``T = 1`` where ``S >= epsilon`` else
    ``1 + tanh(phi (S - epsilon))``: *epsilon* is a tone threshold and *phi* its softness.
    With ``epsilon = 0`` this is Winnemöller's DoG with ``tau = p / (1 + p)`` and
    ``phi_e = (1 + p) phi``.  The flow method takes ``S`` across the minor eigenvectors of the
    smoothed structure tensor and smooths it along them (Kyprianidis & Döllner's separable
    scheme), as in the paper's flow-based XDoG.  The hatching style is our reading of the
    papers' hatching look: the XDoG threshold applied to ``S`` plus straight cosine line
    patterns (:func:`brushwork.filters.isotropic_dog.hatch_threshold`), not the authors' texture-based
    implementation.

    Deviation: the reference program filters the photo itself; here ``S`` is taken from the
    image after ``edge_iterations`` rounds of the bilateral filter (``spatial_sigma``,
    ``range_sigma``): the OABF along the same flow for the flow method (Kyprianidis & Döllner
    2008's abstraction before their separable FDoG), the xy-separable filter for the isotropic
    one (Winnemöller et al. 2006).  ``edge_iterations = 0`` is the reference program's XDoG.
    """
    p = XDogParams.from_call(params, overrides)
    img = check_image(image)
    tangent = tensor_tangent(img, p.tensor_sigma) if p.method == "flow" else None
    L = edge_prefilter(img, p.edge_iterations, sigma_d=p.spatial_sigma, sigma_r=p.range_sigma,
                       tangent=tangent, kind="oriented" if tangent is not None else "xy")[0]
    if tangent is not None:
        _, sharpened = flow_xdog(L, tangent, sigma=p.sigma, sigma_m=p.edge_smoothing, p=p.p,
                                 epsilon=p.epsilon, phi=p.phi, k=p.k, return_response=True)
    else:
        sharpened = xdog_sharpen(L, sigma=p.sigma, p=p.p, k=p.k)
        debug.view("xdog-sharpened", sharpened, "scalar")  # flow_xdog offers its own
    if p.style == "hatching":
        out = hatch_threshold(sharpened, epsilon=p.epsilon, phi=p.phi, layers=p.hatch_layers,
                              spacing=p.hatch_spacing, angle=p.hatch_angle, depth=p.hatch_depth)
    else:
        out = soft_threshold(sharpened, epsilon=p.epsilon, phi=p.phi)
    if p.antialias > 0.0:
        out = (flow_smooth(out, tangent, sigma_m=p.antialias) if tangent is not None
               else gaussian_blur(out, p.antialias))
    debug.view("xdog", out, "unit")
    if p.colour:
        out = np.clip(out, 0.0, 1.0)
        return np.ascontiguousarray(out[..., None] * img if img.ndim == 3 else out * img,
                                    dtype=np.float32)
    return as_line_drawing(out, img)
