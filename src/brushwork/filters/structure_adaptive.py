"""Image abstraction by structure adaptive filtering (Kyprianidis & Döllner 2008), technique
``structure-adaptive`` (tutorial Part III).

Iterated orientation-aligned bilateral filtering (OABF) guided by the smoothed structure
tensor, luminance quantization, and the separable flow-based DoG along the tensor's minor
eigenvectors.  It runs the pipeline of Winnemöller's ``abstraction``
(:func:`~brushwork.filters.abstraction.abstraction_pipeline`) with another smoothing filter and
edge detector; the orientation field is computed once, from the input, and shared by both.
"""

from __future__ import annotations

import numpy as np

from .. import debug
from ..fields import structure_tensor, tensor_eigen
from ..fields.structure_tensor import TensorSigma
from ..image import check_image
from ..registry import register
from .abstraction import AbstractionParams, abstraction_pipeline
from .flow_dog import EdgeSmoothing, flow_dog
from .oriented_bilateral import oriented_bilateral_lab

__all__ = ["StructureAdaptiveParams", "structure_adaptive"]


class StructureAdaptiveParams(AbstractionParams):
    """Parameters of Kyprianidis & Döllner's structure adaptive abstraction."""

    tensor_sigma: TensorSigma  # orients the filters
    edge_smoothing: EdgeSmoothing


@register("structure-adaptive", params=StructureAdaptiveParams, kind="image",
          references=["kyprianidis2008", "winnemoller2006"])
def structure_adaptive(image: np.ndarray, params: StructureAdaptiveParams | None = None, /,
                       **overrides) -> np.ndarray:
    """Structure adaptive abstraction: OABF iterations, quantization, separable flow-based DoG.

    Notes
    -----
    The orientation field comes from the input's smoothed structure tensor and is not
    recomputed between iterations, as in Kyprianidis' implementation.
    """
    p = StructureAdaptiveParams.from_call(params, overrides)
    img = check_image(image)
    eig = tensor_eigen(structure_tensor(img, sigma_smooth=p.tensor_sigma))
    debug.view("tensor-orientation", eig.tangent, "orientation")
    debug.view("anisotropy", eig.anisotropy, "unit")
    tangent = eig.tangent

    def smooth(lab, iterations, on_iteration):
        return oriented_bilateral_lab(lab, tangent, sigma_d=p.spatial_sigma, sigma_r=p.range_sigma,
                                      iterations=iterations, on_iteration=on_iteration)

    def edges(L):
        return flow_dog(L, tangent, sigma_e=p.edge_sigma, sigma_m=p.edge_smoothing,
                        tau=p.edge_sensitivity, phi_e=p.edge_sharpness)

    return abstraction_pipeline(img, p, smooth=smooth, edges=edges)
