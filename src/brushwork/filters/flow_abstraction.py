"""Flow-based image abstraction (Kang, Lee & Chui 2009), technique ``flow-abstraction``
(tutorial Part III).

Iterated flow-based bilateral filtering (FBL) along the edge tangent flow, luminance
quantization, and the flow-based DoG (FDoG) on the ETF.  It runs the pipeline of Winnemöller's
``abstraction`` (:func:`~brushwork.filters.abstraction.abstraction_pipeline`) with another
smoothing filter and edge detector; the ETF is computed once, from the input, and shared by
both.
"""

from __future__ import annotations

import numpy as np

from .. import debug
from ..fields import edge_tangent_flow
from ..fields.etf import EtfIterations, EtfRadius
from ..image import check_image
from ..registry import register
from .abstraction import AbstractionParams, abstraction_pipeline
from .flow_dog import EdgeSmoothing, flow_dog
from .oriented_bilateral import GradientSigma, flow_bilateral_lab

__all__ = ["FlowAbstractionParams", "flow_abstraction"]


class FlowAbstractionParams(AbstractionParams):
    """Parameters of Kang, Lee & Chui's flow-based abstraction."""

    etf_radius: EtfRadius
    etf_iterations: EtfIterations
    gradient_sigma: GradientSigma
    edge_smoothing: EdgeSmoothing


@register("flow-abstraction", params=FlowAbstractionParams, kind="image",
          references=["kang2009", "winnemoller2006"])
def flow_abstraction(image: np.ndarray, params: FlowAbstractionParams | None = None, /,
                     **overrides) -> np.ndarray:
    """Flow-based abstraction: FBL iterations along the ETF, quantization, FDoG line drawing.

    Notes
    -----
    Kang et al. binarize the FDoG response with their threshold ``tau``; here the response is
    thresholded with Winnemöller's smooth step (``edge_sensitivity``, ``edge_sharpness``), like
    the other abstraction pipelines, so lines are anti-aliased.  The ETF is computed once, from
    the input.
    """
    p = FlowAbstractionParams.from_call(params, overrides)
    img = check_image(image)
    tangent = edge_tangent_flow(img, radius=p.etf_radius, iterations=p.etf_iterations).tangent
    debug.view("edge-tangent-flow", tangent, "flow")

    def smooth(lab, iterations, on_iteration):
        return flow_bilateral_lab(lab, tangent, sigma_d=p.spatial_sigma, sigma_r=p.range_sigma,
                                  sigma_g=p.gradient_sigma, iterations=iterations,
                                  on_iteration=on_iteration)

    def edges(L):
        return flow_dog(L, tangent, sigma_e=p.edge_sigma, sigma_m=p.edge_smoothing,
                        tau=p.edge_sensitivity, phi_e=p.edge_sharpness)

    return abstraction_pipeline(img, p, smooth=smooth, edges=edges)
