"""DoG edges with Winnemöller's smooth threshold, technique ``dog`` (Winnemöller et al. 2006;
tutorial Part III, "Difference of Gaussians").

Three ways of taking the difference of Gaussians, one threshold: the isotropic 2-D DoG of
Winnemöller et al. (2006), the flow-based DoG along Kang et al.'s (2007) edge tangent flow
(FDoG), or the separable flow-based DoG on the smoothed structure tensor (Kyprianidis &
Döllner 2008).  The operators live in :mod:`.isotropic_dog` and :mod:`.flow_dog`; Kang's own
binary threshold is technique ``coherent-lines`` (:mod:`.coherent_lines`), the eXtended DoG
technique ``xdog`` (:mod:`.xdog`).

The result is a line drawing, one gray image: gray input gives ``(H, W)``, RGB input
``(H, W, 3)`` with three equal channels (so the result has the input's layout).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .. import debug
from ..image import check_image, rgb_to_lab
from ..fields.etf import EtfIterations, EtfRadius
from ..fields.structure_tensor import TensorSigma
from ..params import Params, param
from ..registry import register
from .flow_dog import EdgeSmoothing, etf_tangent, flow_dog, tensor_tangent
from .isotropic_dog import (EdgeSensitivity, EdgeSharpness, EdgeSigma, as_line_drawing, dog_response,
                            soft_threshold)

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


@register("dog", params=DogParams, kind="image",
          references=["winnemoller2006", "kang2007", "kyprianidis2008"])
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
    """
    p = DogParams.from_call(params, overrides)
    img = check_image(image)
    L = rgb_to_lab(img, planar=True)[0]
    if p.method == "isotropic":
        response = dog_response(L, sigma_e=p.edge_sigma, tau=p.edge_sensitivity)
        debug.view("dog-response", response, "signed")
        edges = soft_threshold(response, epsilon=0.0, phi=p.edge_sharpness)
    else:  # flow_dog offers its passes as the views fdog-across and fdog-response
        tangent = (etf_tangent(img, p.etf_radius, p.etf_iterations) if p.method == "flow"
                   else tensor_tangent(img, p.tensor_sigma))
        edges = flow_dog(L, tangent, sigma_e=p.edge_sigma, sigma_m=p.edge_smoothing,
                         tau=p.edge_sensitivity, phi_e=p.edge_sharpness)
    debug.view("dog-edges", edges, "unit")
    return as_line_drawing(edges, img)
