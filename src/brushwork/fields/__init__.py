"""Shared image analysis: gradients, structure tensor, edge tangent flow, orientation fields
interpolated from strong edges, Gaussian blur and pyramids, LIC debug views.

Importing this package is cheap: numba and OpenCV are loaded on the first call that needs them.
"""

from __future__ import annotations

from .blur import gaussian_blur
from .etf import ETF, edge_tangent_flow, initial_tangents
from .gradients import gaussian_gradients, gradient_magnitude, sobel_gradients
from .lic import line_integral_convolution, orientation_to_color
from .orientation import (fill_orientation, gradient_tangent, guide_field, guide_tangent,
                          stroke_orientation)
from .pyramid import expand_to, pyramid_level
from .structure_tensor import TensorEigen, structure_tensor, tensor_eigen

__all__ = [
    "sobel_gradients",
    "gaussian_gradients",
    "gradient_magnitude",
    "gaussian_blur",
    "pyramid_level",
    "expand_to",
    "structure_tensor",
    "tensor_eigen",
    "TensorEigen",
    "edge_tangent_flow",
    "initial_tangents",
    "ETF",
    "gradient_tangent",
    "fill_orientation",
    "guide_field",
    "guide_tangent",
    "stroke_orientation",
    "line_integral_convolution",
    "orientation_to_color",
]
