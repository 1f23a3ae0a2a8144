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
from ..image import check_image
from ..params import param
from ..registry import register
from .abstraction import AbstractionParams, abstraction_pipeline
from .flow_dog import flow_dog
from .oriented_bilateral import flow_bilateral_lab

__all__ = ["FlowAbstractionParams", "flow_abstraction"]


class FlowAbstractionParams(AbstractionParams):
    """Parameters of Kang, Lee & Chui's flow-based abstraction."""

    flow_radius: int = param(5, "Kernel radius of the edge tangent flow smoothing, in pixels.",
                             symbol="mu", ge=1, le=16, unit="px")
    flow_iterations: int = param(3, "Iterations of the edge tangent flow smoothing.", ge=0, le=10)
    gradient_sigma: float = param(1.0, "Spatial standard deviation of the FBL pass across the flow, "
                                  "in pixels (Kang et al. keep it narrower than along it).",
                                  symbol="sigma_g", ge=0.3, le=10.0, unit="px")
    edge_smoothing: float = param(3.0, "Length scale of the edge smoothing along the flow, in pixels.",
                                  symbol="sigma_m", ge=0.5, le=10.0, unit="px")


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
    tangent = edge_tangent_flow(img, radius=p.flow_radius, iterations=p.flow_iterations).tangent
    debug.view("edge-tangent-flow", tangent, "flow")

    def smooth(lab, iterations, on_iteration):
        return flow_bilateral_lab(lab, tangent, sigma_d=p.spatial_sigma, sigma_r=p.range_sigma,
                                  sigma_g=p.gradient_sigma, iterations=iterations,
                                  on_iteration=on_iteration)

    def edges(L):
        return flow_dog(L, tangent, sigma_e=p.edge_sigma, sigma_m=p.edge_smoothing,
                        tau=p.edge_sensitivity, phi_e=p.edge_sharpness)

    return abstraction_pipeline(img, p, smooth=smooth, edges=edges)
