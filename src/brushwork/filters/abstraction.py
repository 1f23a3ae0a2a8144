"""Real-time video abstraction (Winnemöller, Olsen & Gooch 2006), technique ``abstraction``.

The pipeline, as in the paper and the tutorial's Part III:

1. convert to CIE L*a*b*;
2. ``n_a`` iterations of the xy-separable bilateral filter (extended nonlinear diffusion);
   the edges are taken from the image after the first ``n_e`` of them;
3. DoG edges of the L channel with the smoothed threshold D(sigma_e, tau, phi_e);
4. soft quantization of L into q bins with gradient-adaptive sharpness phi_q;
5. the edges multiplied over the quantized colour.
"""

from __future__ import annotations

from typing import Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..image import check_image, lab_to_rgb, luma, rgb_to_lab
from ..params import param
from ..progress import report
from ..registry import register
from .bilateral import RangeSigma, SpatialSigma, xy_separable_bilateral_lab
from .isotropic_dog import EdgeSensitivity, EdgeSharpness, EdgeSigma, dog_smooth_threshold
from .quantize import QuantizationParams

__all__ = ["AbstractionParams", "abstraction", "abstraction_pipeline"]


class AbstractionParams(QuantizationParams):
    """Parameters of Winnemöller's video abstraction (defaults: the paper's values).

    The quantization fields (bins, sharpness and gradient ranges) come from
    :class:`~brushwork.filters.quantize.QuantizationParams`, declared once there; the bilateral
    pass's and the DoG pass's fields are those declared in :mod:`.bilateral` and
    :mod:`.isotropic_dog`.
    """

    spatial_sigma: SpatialSigma
    range_sigma: RangeSigma
    iterations: int = param(4, "Bilateral iterations in all (abstraction strength).",
                            symbol="n_a", ge=0, le=12)
    edge_iterations: int = param(2, "Bilateral iterations before the edges are extracted (at most n_a).",
                                 symbol="n_e", ge=0, le=12)
    edges: bool = param(True, "Draw DoG edges over the result.")
    edge_sigma: EdgeSigma
    edge_sensitivity: EdgeSensitivity
    edge_sharpness: EdgeSharpness
    quantize: bool = param(True, "Quantize luminance into bins.")

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        if self.edge_iterations > self.iterations:
            raise ValueError(f"edge_iterations (n_e = {self.edge_iterations}) must not exceed "
                             f"iterations (n_a = {self.iterations})")
        return self


@register("abstraction", params=AbstractionParams, kind="image",
          references=["winnemoller2006", "pham2005"])
def abstraction(image: np.ndarray, params: AbstractionParams | None = None, /, **overrides) -> np.ndarray:
    """Toon / paint abstraction: bilateral smoothing, DoG edges and soft luminance quantization.

    Notes
    -----
    The paper's optional last step, an image-based warp that sharpens boundaries, is not
    implemented.  Edges are multiplied over the colour in sRGB.  Gradients for the adaptive
    quantization sharpness are Sobel magnitudes of L (divided by 8, i.e. L units per pixel).
    """
    p = AbstractionParams.from_call(params, overrides)
    sigmas = {"sigma_d": p.spatial_sigma, "sigma_r": p.range_sigma}

    def smooth(lab, iterations, on_iteration):
        return xy_separable_bilateral_lab(lab, iterations=iterations, planar=True,
                                          on_iteration=on_iteration, **sigmas)

    def edges(L):
        return dog_smooth_threshold(L, sigma_e=p.edge_sigma, tau=p.edge_sensitivity,
                                    phi_e=p.edge_sharpness)

    return abstraction_pipeline(image, p, smooth=smooth, edges=edges)


def abstraction_pipeline(image: np.ndarray, p: AbstractionParams, *, smooth, edges) -> np.ndarray:
    """The abstraction pipeline shared by ``abstraction``, ``structure-adaptive`` and
    ``flow-abstraction``: they differ only in their smoothing filter and edge detector.

    Parameters
    ----------
    image : numpy.ndarray
        Contract image.
    p : AbstractionParams
        Uses ``iterations`` (n_a), ``edge_iterations`` (n_e), ``quantize`` and its bins and
        sharpness fields, and ``edges``.
    smooth : callable
        ``smooth(lab_planar, iterations, on_iteration) -> lab_planar``: the edge-preserving
        filter, iterated, calling ``on_iteration(i, current)`` after round ``i``.
    edges : callable
        ``edges(L) -> ink``: edge map in [0, 1] (1 paper, 0 ink) of a CIE L plane.
    """
    img = check_image(image)
    lab = rgb_to_lab(img, planar=True)  # (3, H, W): the kernels' layout, no copies
    total = p.iterations + 2
    edge_L = lab[0]
    if p.iterations > 0:
        def keep_edge_source(i: int, current: np.ndarray) -> None:
            nonlocal edge_L
            if i == p.edge_iterations:
                edge_L = current[0].copy()
                debug.view("edge-source", current, "lab")

        smoothed = smooth(lab, p.iterations, keep_edge_source)
    else:
        smoothed = lab.copy()
    report(p.iterations, total, "abstraction")
    if p.quantize:
        smoothed[0] = p.quantize_L(smoothed[0])
    out = lab_to_rgb(smoothed, planar=True)
    debug.view("abstracted-colour", out)
    if p.edges:
        ink = edges(edge_L)
        debug.view("edges", ink, "unit")
        out *= ink[..., None]
    report(total, total, "abstraction")
    if img.ndim == 2:
        return luma(out)
    return out
