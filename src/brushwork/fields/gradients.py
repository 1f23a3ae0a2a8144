"""Image derivatives: Sobel and Gaussian-derivative gradients, gradient magnitude.

Scale
-----
All derivatives are in intensity units per pixel: a linear ramp ``f(x, y) = s * x`` gives
``gx = s`` and ``gy = 0`` exactly (away from the border).  For Sobel this means OpenCV's 3x3
kernel divided by 8; the Gaussian-derivative kernel is normalised so that its first moment is 1.

Orientation
-----------
``gx`` is the derivative along the columns (x, to the right), ``gy`` along the rows (y, down):
the OpenCV convention of the project's vector fields.

Borders
-------
Every filter here extends the image by mirror reflection without repeating the edge pixel
(``cv2.BORDER_REFLECT_101``: ``dcb|abcd|cba``), so the derivative normal to the border is zero
on the outermost row/column.

RGB images are differentiated per channel (shape ``(H, W, 3)`` in, ``(H, W, 3)`` out), which is
what the colour structure tensor needs (:mod:`brushwork.fields.structure_tensor`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, suggest
from ..image import check_image

# cv2 is imported inside the functions: importing it costs ~0.1 s, and the CLI imports this
# module to build its --help.

__all__ = ["sobel_gradients", "gaussian_gradients", "gradient_magnitude", "image_gradients",
           "check_sigma", "BORDER"]

BORDER = 4  # cv2.BORDER_REFLECT_101, written as a number so this module needs no cv2 at import
_DERIVATIVES = ("sobel", "gaussian")


def check_sigma(sigma, name: str = "sigma", *, allow_zero: bool = False) -> float:
    """*sigma* as a float in (0, 256] (or [0, 256] with *allow_zero*), else ParameterError."""
    try:
        value = float(sigma)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {sigma!r}") from None
    bound_ok = value >= 0.0 if allow_zero else value > 0.0
    if not (math.isfinite(value) and bound_ok and value <= 256.0):
        rng = "[0, 256]" if allow_zero else "(0, 256]"
        raise ParameterError(f"{name} must be in {rng}, got {sigma!r}")
    return value


def _check_derivative(derivative) -> str:
    if derivative not in _DERIVATIVES:
        raise ParameterError(
            f"derivative must be one of {', '.join(map(repr, _DERIVATIVES))}, got {derivative!r}"
            + suggest(str(derivative), _DERIVATIVES)
        )
    return derivative


def sobel_gradients(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sobel derivatives of an image, scaled to intensity per pixel.

    Parameters
    ----------
    image : ndarray
        ``(H, W)`` or ``(H, W, 3)`` float image in [0, 1] (see :func:`brushwork.check_image`).

    Returns
    -------
    gx, gy : ndarray
        float32 arrays of the input's shape: derivative along x (columns) and y (rows).
        A ramp of slope ``s`` per pixel gives ``s``.

    Raises
    ------
    InputError
        *image* violates the image contract (integer dtype, bad shape, NaN, out of [0, 1]).

    Notes
    -----
    The 3x3 Sobel kernel ``[-1, 0, 1]^T [1, 2, 1] / 8``, borders by ``BORDER_REFLECT_101``.

    References
    ----------
    .. [1] I. Sobel and G. Feldman, "A 3x3 isotropic gradient operator for image processing",
       Stanford Artificial Intelligence Project, 1968.
    """
    import cv2

    img = check_image(image)
    gx = cv2.Sobel(img, cv2.CV_32F, 1, 0, ksize=3, scale=0.125, borderType=BORDER)
    gy = cv2.Sobel(img, cv2.CV_32F, 0, 1, ksize=3, scale=0.125, borderType=BORDER)
    return np.ascontiguousarray(gx), np.ascontiguousarray(gy)


def _gaussian_kernels(sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Sampled Gaussian (sum 1) and its derivative (first moment 1), radius ceil(4 sigma)."""
    radius = max(1, int(math.ceil(4.0 * sigma)))
    u = np.arange(-radius, radius + 1, dtype=np.float64)
    g = np.exp(-0.5 * (u / sigma) ** 2)
    smooth = g / g.sum()
    d = u * g
    deriv = d / np.sum(u * d)  # correlation with deriv on f = s*u gives s
    return smooth.astype(np.float32), deriv.astype(np.float32)


def gaussian_gradients(image: np.ndarray, sigma: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian-derivative gradients at scale *sigma*.

    Parameters
    ----------
    image : ndarray
        ``(H, W)`` or ``(H, W, 3)`` float image in [0, 1].
    sigma : float
        Standard deviation of the Gaussian in pixels, in (0, 256].

    Returns
    -------
    gx, gy : ndarray
        float32 arrays of the input's shape (per channel for RGB).  A ramp of slope ``s`` per
        pixel gives ``s``.

    Raises
    ------
    InputError
        *image* violates the image contract.
    ParameterError
        *sigma* is not a finite number in (0, 256].

    Notes
    -----
    Separable filters (``cv2.sepFilter2D``) of radius ``ceil(4 sigma)``: the sampled Gaussian
    normalised to sum 1 across the derivative, and ``u G(u)`` normalised to first moment 1 along
    it.  Borders by ``BORDER_REFLECT_101``.

    References
    ----------
    .. [1] J. J. Koenderink, "The structure of images", Biological Cybernetics 50, 1984.
    """
    import cv2

    img = check_image(image)
    s = check_sigma(sigma)
    smooth, deriv = _gaussian_kernels(s)
    gx = cv2.sepFilter2D(img, cv2.CV_32F, deriv, smooth, borderType=BORDER)
    gy = cv2.sepFilter2D(img, cv2.CV_32F, smooth, deriv, borderType=BORDER)
    return np.ascontiguousarray(gx), np.ascontiguousarray(gy)


def image_gradients(image: np.ndarray, derivative: str = "sobel", sigma: float = 1.0):
    """Dispatch to :func:`sobel_gradients` or :func:`gaussian_gradients` by name."""
    if _check_derivative(derivative) == "sobel":
        return sobel_gradients(image)
    return gaussian_gradients(image, sigma)


def gradient_magnitude(image: np.ndarray, *, derivative: str = "sobel", sigma: float = 1.0) -> np.ndarray:
    """Gradient magnitude ``sqrt(sum_c gx_c^2 + gy_c^2)``, ``(H, W)`` float32.

    Parameters
    ----------
    image : ndarray
        ``(H, W)`` or ``(H, W, 3)`` float image in [0, 1].
    derivative : {"sobel", "gaussian"}
        Which derivative filter: :func:`sobel_gradients` or :func:`gaussian_gradients`.
    sigma : float
        Scale of the Gaussian derivative; ignored for ``"sobel"``.

    Returns
    -------
    ndarray
        ``(H, W)`` float32, intensity per pixel.  For RGB the squared derivatives are summed over
        the channels (the trace of the unsmoothed colour structure tensor, Di Zenzo 1986).

    Raises
    ------
    InputError
        *image* violates the image contract.
    ParameterError
        Unknown *derivative*, or bad *sigma* for ``"gaussian"``.

    References
    ----------
    .. [1] S. Di Zenzo, "A note on the gradient of a multi-image", Computer Vision, Graphics,
       and Image Processing 33(1), 1986.
    """
    gx, gy = image_gradients(image, derivative, sigma)
    sq = gx * gx
    sq += gy * gy
    if sq.ndim == 3:
        sq = sq.sum(axis=2)
    return np.sqrt(sq, dtype=np.float32)
