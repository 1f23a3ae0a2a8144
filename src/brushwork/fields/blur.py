"""Gaussian blur, the smoothing every room shares (DoG edges, the painters' references and
gradients, the pen-and-ink tone, the shock filter's Laplacian).

One definition, so that all of them blur alike: a kernel of radius ``ceil(3 sigma)`` (99.7 %
of the Gaussian's mass) with replicated borders, by OpenCV (separable and vectorized).  Blurs
that need another border or support (the structure tensor's mirrored smoothing, Canny's
pre-smoothing in ``stylized-ar``) call OpenCV themselves and say why.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

__all__ = ["gaussian_blur"]


def gaussian_blur(channel: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur of a float32 array ``(H, W)`` (or ``(H, W, C)``, each channel alike).

    Parameters
    ----------
    channel : numpy.ndarray
        float32 image; not modified.
    sigma : float
        Standard deviation in pixels, > 0; the kernel reaches ``ceil(3 sigma)`` pixels.

    Returns
    -------
    numpy.ndarray
        The blurred array, float32, same shape; borders replicate the edge pixel.

    Raises
    ------
    ParameterError
        *sigma* is not > 0.
    """
    import cv2  # lazily: keeps `brushwork --help` instant

    if not sigma > 0:
        raise ParameterError(f"sigma must be > 0, got {sigma!r}")
    r = max(1, int(math.ceil(3.0 * sigma)))
    return cv2.GaussianBlur(channel, (2 * r + 1, 2 * r + 1), sigmaX=sigma, sigmaY=sigma,
                            borderType=cv2.BORDER_REPLICATE)
