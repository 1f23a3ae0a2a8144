"""Coherent line drawing (Kang, Lee & Chui 2007), technique ``coherent-lines``.

The edge tangent flow (:func:`brushwork.fields.edge_tangent_flow`), the flow-based bilateral
filter along it (Kang, Lee & Chui 2009, :func:`brushwork.filters.flow_dog.edge_prefilter`), the
flow-based DoG along it and Kang's binary threshold, optionally iterated
(:func:`brushwork.filters.flow_dog.coherent_lines`).
Black lines on white: gray input gives ``(H, W)``, RGB input ``(H, W, 3)`` with three equal
channels.
"""

from __future__ import annotations

import numpy as np

from .. import debug
from ..image import check_image, lab_to_rgb, luma
from ..fields.etf import EtfEta, EtfIterations, EtfRadius
from ..params import Params, param
from ..registry import register
from .bilateral import RangeSigma, SpatialSigma
from .flow_dog import (EdgeIterations, EdgeSmoothing, LineThreshold, coherent_lines, edge_prefilter,
                       etf_tangent)
from .isotropic_dog import EdgeSensitivity, EdgeSigma, LineHysteresis, as_line_drawing
from .oriented_bilateral import GradientSigma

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
    edge_iterations: EdgeIterations  # Kang 2009's FBL rounds before the FDoG
    spatial_sigma: SpatialSigma
    range_sigma: RangeSigma
    gradient_sigma: GradientSigma = 2.0  # wider than the abstraction's 1: texture goes, the FDoG draws lines
    line_hysteresis: LineHysteresis = 0.2  # on 1 + tanh(H): a line must reach H < -1.1 somewhere


@register("coherent-lines", params=CoherentLinesParams, kind="image", references=["kang2007", "kang2009"])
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

    Deviations, both for noise: Kang et al. (2007) filter the photo itself and threshold each
    pixel alone.  With their ``rho = 0.99`` the margin ``(1 - rho) I`` is a fraction of a gray
    level in the darks, and JPEG noise or dark cloth came out as worms (a JPEG of grey 40/255
    cloth with noise of 8/255: 17 % of it inked, 27 % with three FDoG passes).  Here the FDoG
    first sees ``edge_iterations`` rounds of the flow-based bilateral filter along the same ETF
    (FBL; ``spatial_sigma``, ``range_sigma``, ``gradient_sigma``), the smoothing of their
    flow-based abstraction (Kang, Lee & Chui 2009) before the same FDoG, with a cross pass of
    2 px instead of 1 (the abstraction keeps fine texture on purpose; a line drawing need not);
    and Kang's threshold gets a hysteresis (``line_hysteresis``, Canny's high threshold on
    ``1 + tanh(H)``): a line is kept only where it gets as dark as that somewhere, in every
    pass, so the faint worms that remain go while the weak ends of real lines stay.  The cloth
    is then inked under 1 %, the outlines of a photo are kept (tests).
    ``edge_iterations = 0`` and ``line_hysteresis = 1`` are the 2007 paper's filter.
    """
    p = CoherentLinesParams.from_call(params, overrides)
    img = check_image(image)
    tangent = etf_tangent(img, p.etf_radius, p.etf_iterations, p.etf_eta)
    gray = luma(img)
    if p.edge_iterations:
        lab = edge_prefilter(img, p.edge_iterations, sigma_d=p.spatial_sigma, sigma_r=p.range_sigma,
                             tangent=tangent, kind="flow", sigma_g=p.gradient_sigma)
        gray = luma(lab_to_rgb(lab, planar=True))
    lines = coherent_lines(gray, tangent, sigma_c=p.edge_sigma, sigma_m=p.edge_smoothing,
                           rho=p.edge_sensitivity, tau=p.line_threshold, iterations=p.iterations,
                           binary=p.binary, hysteresis=p.line_hysteresis)
    debug.view("lines", lines, "unit")
    return as_line_drawing(lines, img)
