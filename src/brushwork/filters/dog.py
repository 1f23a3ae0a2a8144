"""DoG edges with Winnemöller's smooth threshold, technique ``dog`` (Winnemöller et al. 2006;
tutorial Part III, "Difference of Gaussians").

Three ways of taking the difference of Gaussians, one threshold: the isotropic 2-D DoG of
Winnemöller et al. (2006), the flow-based DoG along Kang et al.'s (2007) edge tangent flow
(FDoG), or the separable flow-based DoG on the smoothed structure tensor (Kyprianidis &
Döllner 2008).  The operators live in :mod:`.isotropic_dog` and :mod:`.flow_dog`; Kang's own
binary threshold is technique ``coherent-lines`` (:mod:`.coherent_lines`), the eXtended DoG
technique ``xdog`` (:mod:`.xdog`).

Each method first runs the edge-preserving smoothing of the pipeline it comes from
(``edge_iterations`` rounds, :func:`.flow_dog.edge_prefilter`): the xy-separable bilateral
filter before the isotropic DoG (Winnemöller et al. 2006 take the edges after ``n_e = 2`` of
their bilateral rounds), the flow-based bilateral filter along the ETF before the FDoG (Kang,
Lee & Chui 2009) and the orientation-aligned bilateral filter before the separable FDoG
(Kyprianidis & Döllner 2008).  Without it, noise and low-contrast texture (JPEG blocks, dark
cloth) are inked as worms: the DoG's threshold ``(1 - tau) L`` is close to 0 in the darks.

The result is a line drawing, one gray image: gray input gives ``(H, W)``, RGB input
``(H, W, 3)`` with three equal channels (so the result has the input's layout).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .. import debug
from ..image import check_image
from ..fields.etf import EtfIterations, EtfRadius
from ..fields.structure_tensor import TensorSigma
from ..params import Params, param
from ..registry import register
from .bilateral import RangeSigma, SpatialSigma
from .flow_dog import EdgeIterations, EdgeSmoothing, edge_prefilter, etf_tangent, flow_dog, tensor_tangent
from .isotropic_dog import (EdgeSensitivity, EdgeSharpness, EdgeSigma, LineHysteresis, as_line_drawing,
                            dog_response, line_hysteresis, soft_threshold)
from .oriented_bilateral import GradientSigma

__all__ = ["DogParams", "dog"]


class DogParams(Params):
    """Parameters of DoG edges with Winnemöller's smooth threshold."""

    method: Literal["isotropic", "flow", "separable-flow"] = param(
        "isotropic", "Isotropic 2-D DoG, flow-based DoG on the edge tangent flow, or the separable "
        "flow-based DoG on the smoothed structure tensor.")
    edge_sigma: EdgeSigma
    edge_sensitivity: EdgeSensitivity = 0.99
    edge_sharpness: EdgeSharpness
    edge_smoothing: EdgeSmoothing  # the flow methods
    etf_radius: EtfRadius  # method flow
    etf_iterations: EtfIterations
    tensor_sigma: TensorSigma  # method separable-flow
    edge_iterations: EdgeIterations  # Winnemöller's n_e: the pipeline's smoothing before the edges
    spatial_sigma: SpatialSigma
    range_sigma: RangeSigma
    gradient_sigma: GradientSigma = 2.0  # method flow: the FBL's pass across the flow
    line_hysteresis: LineHysteresis


@register("dog", params=DogParams, kind="image",
          references=["winnemoller2006", "kang2007", "kang2009", "kyprianidis2008"])
def dog(image: np.ndarray, params: DogParams | None = None, /, **overrides) -> np.ndarray:
    """Difference-of-Gaussians edges, smoothly thresholded: dark lines on white.

    Returns
    -------
    numpy.ndarray
        float32 edge image in [0, 1] (1 paper, 0 ink): ``(H, W)`` for gray input, three equal
        channels for RGB.

    Notes
    -----
    Edges are taken from CIE L in [0, 100] (the scale of ``edge_sharpness``, ``phi_e``).  The
    threshold is Winnemöller's ``1`` where ``D > 0``, else ``1 + tanh(phi_e D)`` for every
    method, so the methods differ only in the filter: the isotropic
    ``G_sigma_e - tau G_{1.6 sigma_e}``, or the 1-D DoG across the flow followed by a Gaussian
    of ``edge_smoothing`` (``sigma_m``) along its stream lines, with the flow from Kang's ETF
    (``flow``) or from the structure tensor (``separable-flow``).
    Kang's own binary threshold is technique ``coherent-lines``.

    Deviations, both for noise.  Before the DoG, ``edge_iterations`` rounds of the bilateral
    filter of the method's pipeline (``spatial_sigma``, ``range_sigma``; the flow method's FBL
    also ``gradient_sigma``, 2 px rather than the abstraction's 1): the xy-separable filter,
    the FBL along the ETF or the OABF along the tensor's flow; the flow is computed once, from
    the input, as in those pipelines.  After the threshold, a hysteresis (``line_hysteresis``,
    Canny's high threshold on the drawing's own value): a connected line is kept only where it
    gets that dark somewhere, so faint worms go and the weak ends of real lines stay.
    ``edge_iterations = 0`` with ``line_hysteresis = 1`` is the plain operator of the papers,
    which inks noise and dark low-contrast texture (a JPEG of grey 40/255 cloth with noise of
    8/255: 18 to 25 % of the pixels; under 1 % with the defaults, the outlines of a photo kept).
    """
    p = DogParams.from_call(params, overrides)
    img = check_image(image)
    tangent = None
    if p.method == "flow":
        tangent = etf_tangent(img, p.etf_radius, p.etf_iterations)
    elif p.method == "separable-flow":
        tangent = tensor_tangent(img, p.tensor_sigma)
    kind = {"isotropic": "xy", "flow": "flow", "separable-flow": "oriented"}[p.method]
    L = edge_prefilter(img, p.edge_iterations, sigma_d=p.spatial_sigma, sigma_r=p.range_sigma,
                       tangent=tangent, kind=kind, sigma_g=p.gradient_sigma)[0]
    if tangent is None:
        response = dog_response(L, sigma_e=p.edge_sigma, tau=p.edge_sensitivity)
        debug.view("dog-response", response, "signed")
        edges = soft_threshold(response, epsilon=0.0, phi=p.edge_sharpness)
    else:  # flow_dog offers its passes as the views fdog-across and fdog-response
        edges = flow_dog(L, tangent, sigma_e=p.edge_sigma, sigma_m=p.edge_smoothing,
                         tau=p.edge_sensitivity, phi_e=p.edge_sharpness)
    edges = line_hysteresis(edges, strong=p.line_hysteresis)
    debug.view("dog-edges", edges, "unit")
    return as_line_drawing(edges, img)
