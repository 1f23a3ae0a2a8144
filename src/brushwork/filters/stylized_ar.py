"""Stylized augmented reality (Fischer, Bartz & Straßer 2005), technique ``stylized-ar``.

The paper renders camera images and virtual objects alike in a cartoon style so that both look
the same: the colour image is simplified by a bilateral filter applied to a level of its
Gaussian pyramid and upsampled again (cheap, and the low resolution widens the filter's reach),
and black silhouettes come from Canny edges of the full-resolution image, thickened by a
morphological dilation, drawn over the colour.  Tutorial Part III, first pipeline.
"""

from __future__ import annotations

from typing import Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..fields.pyramid import PyramidLevels, expand_to, pyramid_level
from ..image import check_image, lab_to_rgb, luma, rgb_to_lab
from ..params import Params, param
from ..progress import report
from ..registry import register
from .bilateral import RangeSigma, SpatialSigma

__all__ = ["StylizedARParams", "stylized_ar"]


class StylizedARParams(Params):
    """Parameters of Fischer et al.'s cartoon-like stylization."""

    levels: PyramidLevels
    iterations: int = param(3, "Bilateral filter iterations at the reduced resolution.", ge=1, le=10)
    spatial_sigma: SpatialSigma  # in pixels of the reduced image
    range_sigma: RangeSigma = 8.0
    edges: bool = param(True, "Draw the dilated Canny edges in black.")
    canny_sigma: float = param(1.5, "Gaussian smoothing before edge detection (Canny's own first step), "
                               "in pixels.", symbol="sigma", ge=0.0, le=5.0, unit="px")
    edge_low: float = param(0.15, "Lower Canny hysteresis threshold, on gradients of luma in [0, 1].",
                            ge=0.0, le=1.0)
    edge_high: float = param(0.35, "Upper Canny hysteresis threshold, on gradients of luma in [0, 1].",
                             ge=0.0, le=1.0)
    edge_width: int = param(2, "Edge thickness in pixels after the morphological dilation.", ge=1, le=9)

    @model_validator(mode="after")
    def _thresholds(self) -> Self:
        if self.edge_low > self.edge_high:
            raise ValueError(f"edge_low ({self.edge_low:g}) must not exceed edge_high ({self.edge_high:g})")
        return self


@register("stylized-ar", params=StylizedARParams, kind="image", references=["fischer2005"])
def stylized_ar(image: np.ndarray, params: StylizedARParams | None = None, /, **overrides) -> np.ndarray:
    """Cartoon-like stylization: bilateral filtering on a pyramid level plus dilated Canny edges.

    Notes
    -----
    The bilateral filter is OpenCV's full-kernel ``bilateralFilter`` on CIE Lab (kernel
    diameter ``2 ceil(2 sigma_d) + 1``); OpenCV measures the colour distance as the sum of the
    absolute channel differences (L1) rather than the Euclidean distance.  The paper works in
    RGB on the GPU; Lab makes the range sigma perceptual.  Canny runs on 8-bit luma because
    OpenCV's Canny takes 8-bit input only; its thresholds are given here on the [0, 1] scale.
    OpenCV's Canny leaves out Canny's (1986) Gaussian smoothing step; ``canny_sigma`` puts it
    back, so fine texture (wood grain, fur) does not turn into a thicket of lines.
    """
    import cv2  # lazily: keeps `brushwork --help` instant

    p = StylizedARParams.from_call(params, overrides)
    img = check_image(image)
    h, w = img.shape[:2]
    lab = rgb_to_lab(img)
    small = pyramid_level(lab, p.levels)
    diameter = 2 * int(np.ceil(2 * p.spatial_sigma)) + 1
    for i in range(p.iterations):
        small = cv2.bilateralFilter(small, diameter, p.range_sigma, p.spatial_sigma,
                                    borderType=cv2.BORDER_REPLICATE)
        report(i + 1, p.iterations + 1, "stylized-ar")
    debug.view("filtered-low-resolution", small, "lab")
    colour = expand_to(small, (h, w))
    out = lab_to_rgb(np.ascontiguousarray(colour))
    if p.edges:
        gray = luma(img)
        if p.canny_sigma > 0:
            gray = cv2.GaussianBlur(gray, (0, 0), p.canny_sigma, borderType=cv2.BORDER_REPLICATE)
        gray8 = np.round(gray * 255.0).astype(np.uint8)
        edges = cv2.Canny(gray8, p.edge_low * 255.0, p.edge_high * 255.0, L2gradient=True)
        if p.edge_width > 1:
            kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (p.edge_width, p.edge_width))
            edges = cv2.dilate(edges, kernel)
        debug.view("canny-edges", edges.astype(np.float32) / 255.0, "unit")
        out[edges > 0] = 0.0
    report(p.iterations + 1, p.iterations + 1, "stylized-ar")
    return luma(out) if img.ndim == 2 else out
