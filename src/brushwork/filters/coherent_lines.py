"""Coherent line drawing (Kang, Lee & Chui 2007), technique ``coherent-lines``.

The edge tangent flow (:func:`brushwork.fields.edge_tangent_flow`), the flow-based DoG along
it and Kang's binary threshold, optionally iterated (:func:`brushwork.filters.flow_dog.coherent_lines`).
Black lines on white: gray input gives ``(H, W)``, RGB input ``(H, W, 3)`` with three equal
channels.
"""

from __future__ import annotations

import numpy as np

from .. import debug
from ..image import check_image, luma
from ..params import Params, param
from ..registry import register
from .flow_dog import coherent_lines, etf_tangent
from .isotropic_dog import as_line_drawing

__all__ = ["CoherentLinesParams", "coherent_lines_technique"]


class CoherentLinesParams(Params):
    """Parameters of Kang et al.'s coherent line drawing (defaults: the paper's)."""

    etf_radius: int = param(5, "Radius of the edge tangent flow filter, in pixels.", symbol="r",
                            ge=2, le=16, unit="px")
    etf_iterations: int = param(3, "Iterations of the edge tangent flow filter.", ge=0, le=10)
    etf_eta: float = param(1.0, "Fall-off of the ETF's magnitude weight.", symbol="eta", ge=0.0, le=5.0)
    sigma_c: float = param(1.0, "Scale of the DoG across the flow (sigma_s = 1.6 sigma_c), in pixels.",
                           symbol="sigma_c", ge=0.3, le=5.0, unit="px")
    sigma_m: float = param(3.0, "Scale of the Gaussian along the flow: the length over which edge "
                           "evidence is collected, in pixels.", symbol="sigma_m", ge=0.5, le=10.0,
                           unit="px")
    rho: float = param(0.99, "Noise level of the DoG, f = G_sigma_c - rho G_sigma_s.", symbol="rho",
                       ge=0.9, le=1.0)
    tau: float = param(0.5, "Threshold of 1 + tanh(H): higher draws more and thicker lines.",
                       symbol="tau", ge=0.0, le=1.0)
    iterations: int = param(1, "FDoG passes; later passes filter the image with the previous "
                            "lines superimposed.", ge=1, le=10)
    binary: bool = param(True, "Black-and-white output; false keeps the soft values 1 + tanh(H).")


@register("coherent-lines", params=CoherentLinesParams, kind="image", references=["kang2007"])
def coherent_lines_technique(image: np.ndarray, params: CoherentLinesParams | None = None, /,
                             **overrides) -> np.ndarray:
    """Coherent line drawing: black lines on white along the edge tangent flow.

    Parameters
    ----------
    image : numpy.ndarray
        Contract image, ``(H, W)`` or ``(H, W, 3)`` float in [0, 1]; not modified.
    params : CoherentLinesParams, mapping or None
        Parameters; keyword *overrides* are applied on top.

    Returns
    -------
    numpy.ndarray
        float32 line drawing (0 ink, 1 paper): ``(H, W)`` for gray input, three equal channels
        for RGB.

    Notes
    -----
    The FDoG runs on the luma as gray levels 0..255, as in Kang's implementation, which
    *tau* and *rho* assume.  It is computed in two 1-D passes (DoG across the flow at every
    pixel, then a Gaussian of that response along the stream lines), as in Kang's code; the
    paper's formula evaluates the cross-section at the stream line's points directly, which
    differs only by the bilinear interpolation of the first pass.  Stream lines are traced
    with midpoint steps instead of the code's Euler steps.  The iterated FDoG keeps the ETF of
    the original image.
    """
    p = CoherentLinesParams.from_call(params, overrides)
    img = check_image(image)
    tangent = etf_tangent(img, p.etf_radius, p.etf_iterations, p.etf_eta)
    lines = coherent_lines(luma(img), tangent, sigma_c=p.sigma_c, sigma_m=p.sigma_m, rho=p.rho,
                           tau=p.tau, iterations=p.iterations, binary=p.binary)
    debug.view("lines", lines, "unit")
    return as_line_drawing(lines, img)
