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
from ..fields.etf import EtfEta, EtfIterations, EtfRadius
from ..params import Params, param
from ..registry import register
from .flow_dog import EdgeSmoothing, LineThreshold, coherent_lines, etf_tangent
from .isotropic_dog import EdgeSensitivity, EdgeSigma, as_line_drawing

__all__ = ["CoherentLinesParams", "coherent_lines_technique"]


class CoherentLinesParams(Params):
    """Parameters of Kang et al.'s coherent line drawing (defaults: the paper's)."""

    etf_radius: EtfRadius
    etf_iterations: EtfIterations
    etf_eta: EtfEta
    edge_sigma: EdgeSigma  # Kang's sigma_c (sigma_s = 1.6 sigma_c)
    edge_smoothing: EdgeSmoothing  # Kang's sigma_m
    edge_sensitivity: EdgeSensitivity = 0.99  # Kang's rho: f = G_sigma_c - rho G_sigma_s
    line_threshold: LineThreshold  # Kang's tau
    iterations: int = param(1, "FDoG passes; later passes filter the image with the previous "
                            "lines superimposed.", ge=1, le=10)
    binary: bool = param(True, "Black-and-white output; false keeps the soft values 1 + tanh(H).")


@register("coherent-lines", params=CoherentLinesParams, kind="image", references=["kang2007"])
def coherent_lines_technique(image: np.ndarray, params: CoherentLinesParams | None = None, /,
                             **overrides) -> np.ndarray:
    """Coherent line drawing: black lines on white along the edge tangent flow.

    Returns
    -------
    numpy.ndarray
        float32 line drawing (0 ink, 1 paper): ``(H, W)`` for gray input, three equal channels
        for RGB.

    Notes
    -----
    Kang's ``sigma_c``, ``sigma_m``, ``rho`` and ``tau`` are ``edge_sigma``, ``edge_smoothing``,
    ``edge_sensitivity`` and ``line_threshold`` here: the names (and the symbols) every DoG
    technique shares.  The FDoG runs on the luma as gray levels 0..255, as in Kang's
    implementation, which ``line_threshold`` and ``edge_sensitivity`` assume.  It is computed in two 1-D passes (DoG across the flow at every
    pixel, then a Gaussian of that response along the stream lines), as in Kang's code; the
    paper's formula evaluates the cross-section at the stream line's points directly, which
    differs only by the bilinear interpolation of the first pass.  Stream lines are traced
    with midpoint steps instead of the code's Euler steps.  The iterated FDoG keeps the ETF of
    the original image.
    """
    p = CoherentLinesParams.from_call(params, overrides)
    img = check_image(image)
    tangent = etf_tangent(img, p.etf_radius, p.etf_iterations, p.etf_eta)
    lines = coherent_lines(luma(img), tangent, sigma_c=p.edge_sigma, sigma_m=p.edge_smoothing,
                           rho=p.edge_sensitivity, tau=p.line_threshold, iterations=p.iterations,
                           binary=p.binary)
    debug.view("lines", lines, "unit")
    return as_line_drawing(lines, img)
