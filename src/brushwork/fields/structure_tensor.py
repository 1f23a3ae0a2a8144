"""The smoothed (colour) structure tensor and its eigen-analysis.

For an image ``f`` with channels ``c`` the structure tensor is (tutorial, Part III)::

    E = sum_c (df_c/dx)^2,   F = sum_c (df_c/dx)(df_c/dy),   G = sum_c (df_c/dy)^2

stored as ``(H, W, 3)`` float32 ``[E, F, G]`` and smoothed by a Gaussian of ``sigma_smooth``.
Its eigenvalues are ``lambda_{1,2} = (E + G +- sqrt((E - G)^2 + 4 F^2)) / 2``; the major
eigenvector points across edges (gradient direction), the minor one along them (tangent).

Borders are handled by mirror reflection (``cv2.BORDER_REFLECT_101``) in both the derivatives
and the smoothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np

from ..errors import InputError
from ..jit import for_thread
from ..params import param
from .gradients import BORDER, check_sigma, image_gradients

# numba (and cv2) are imported inside the functions: `import numba` costs ~0.4 s and the CLI
# imports this module to build its --help.

__all__ = ["structure_tensor", "tensor_eigen", "TensorEigen", "TensorSigma"]

TensorSigma = Annotated[float, param(
    2.0, "Smoothing of the structure tensor: standard deviation of its Gaussian, in pixels (0: none).",
    symbol="sigma_c", ge=0.0, le=10.0, unit="px")]
"""The structure tensor pass's parameter, ``tensor_sigma`` in every technique that smooths one
(the symbol is the XDoG paper's; Kyprianidis' papers leave it unnamed)."""


def structure_tensor(
    image: np.ndarray,
    *,
    sigma_smooth: float = 2.0,
    derivative: str = "sobel",
    sigma_derivative: float = 1.0,
) -> np.ndarray:
    """Smoothed structure tensor ``[E, F, G]`` of a gray or RGB image.

    Parameters
    ----------
    image : ndarray
        ``(H, W)`` or ``(H, W, 3)`` float image in [0, 1].  RGB channels are summed into one
        tensor (Di Zenzo's colour gradient), not converted to gray first.
    sigma_smooth : float
        Standard deviation in pixels of the Gaussian that smooths the tensor, in [0, 256];
        0 returns the unsmoothed tensor.
    derivative : {"sobel", "gaussian"}
        Derivative filter (:mod:`brushwork.fields.gradients`); both give intensity per pixel.
    sigma_derivative : float
        Scale of the Gaussian derivative, in (0, 256]; ignored for ``"sobel"``.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 ``[E, F, G]``, positive semi-definite at every pixel.

    Raises
    ------
    InputError
        *image* violates the image contract.
    ParameterError
        Unknown *derivative* or a sigma out of range.

    References
    ----------
    .. [1] J. E. Kyprianidis, "Part III: Anisotropy and Filtering", in J. Collomosse and
       J. E. Kyprianidis, "Artistic Stylization of Images and Video", Eurographics 2011 tutorial.
    .. [2] S. Di Zenzo, "A note on the gradient of a multi-image", Computer Vision, Graphics,
       and Image Processing 33(1), 1986.
    .. [3] J. E. Kyprianidis, H. Kang and J. Döllner, "Image and video abstraction by
       anisotropic Kuwahara filtering", Computer Graphics Forum 28(7), 2009.
    """
    import cv2

    from . import _structure_tensor_kernels

    smooth = check_sigma(sigma_smooth, "sigma_smooth", allow_zero=True)
    gx, gy = image_gradients(image, derivative, sigma_derivative)
    if gx.ndim == 2:
        gx = gx[:, :, None]
        gy = gy[:, :, None]
    tensor = np.empty(gx.shape[:2] + (3,), dtype=np.float32)
    for_thread(_structure_tensor_kernels.tensor_from_gradients)(gx, gy, tensor)
    if smooth > 0.0:
        tensor = cv2.GaussianBlur(tensor, (0, 0), smooth, sigmaY=smooth, borderType=BORDER)
    return np.ascontiguousarray(tensor)


@dataclass(frozen=True, slots=True)
class TensorEigen:
    """Eigen-analysis of a structure tensor field (all float32).

    Attributes
    ----------
    lambda1, lambda2 : ndarray
        ``(H, W)`` major and minor eigenvalue, ``lambda1 >= lambda2 >= 0``.
    tangent : ndarray
        ``(H, W, 2)`` unit minor eigenvector ``(x, y)``: the direction of least change, along
        edges.  ``(1, 0)`` where the tensor is isotropic (``E == G`` and ``F == 0``, e.g. a
        constant region).
    anisotropy : ndarray
        ``(H, W)`` ``A = (lambda1 - lambda2) / (lambda1 + lambda2)`` in [0, 1]; 0 where
        ``lambda1 + lambda2`` vanishes.
    """

    lambda1: np.ndarray
    lambda2: np.ndarray
    tangent: np.ndarray
    anisotropy: np.ndarray

    @property
    def gradient_direction(self) -> np.ndarray:
        """``(H, W, 2)`` unit major eigenvector ``(-t_y, t_x)``: the tutorial's ``v1``."""
        t = self.tangent
        return np.ascontiguousarray(np.stack([-t[..., 1], t[..., 0]], axis=-1))

    @property
    def orientation(self) -> np.ndarray:
        """``(H, W)`` angle of the tangent in radians, in [0, pi).

        Measured from the +x axis (columns) towards +y (rows, pointing down), so it turns
        clockwise on screen.
        """
        t = self.tangent
        angle = np.arctan2(t[..., 1], t[..., 0]).astype(np.float32)
        angle = np.mod(angle, np.float32(np.pi))
        angle[angle >= np.float32(np.pi)] = 0.0  # float32 rounding of mod
        return angle


def tensor_eigen(tensor: np.ndarray) -> TensorEigen:
    """Eigenvalues, tangent and anisotropy of a structure tensor field.

    Parameters
    ----------
    tensor : ndarray
        ``(H, W, 3)`` float ``[E, F, G]``, symmetric positive semi-definite per pixel (as
        returned by :func:`structure_tensor`).  Not modified.

    Returns
    -------
    TensorEigen
        ``lambda1``, ``lambda2``, ``tangent``, ``anisotropy``; ``gradient_direction`` and
        ``orientation`` are derived on access.

    Raises
    ------
    InputError
        Wrong shape, non-float dtype, or NaN/infinite values.

    Notes
    -----
    Closed form per pixel in float64 (a numba kernel): ``lambda1`` as in the tutorial,
    ``lambda2 = det / lambda1`` to avoid cancellation when the tensor is nearly rank one, with
    rounding below 0 clamped to 0.  The tangent is the tutorial's ``v2 = (lambda1 - E, -F)``
    normalised; where that row of ``A - lambda1 I`` is the smaller one (``E > G``) the other row
    is used, with the same sign, so that ``F = 0, E > G`` gives ``(0, +-1)`` instead of a zero
    vector.  Eigenvectors are defined up to sign; no particular sign is promised.

    References
    ----------
    .. [1] J. E. Kyprianidis, "Part III: Anisotropy and Filtering", in J. Collomosse and
       J. E. Kyprianidis, "Artistic Stylization of Images and Video", Eurographics 2011
       tutorial (eigenvalues and eigenvectors of the structure tensor).
    .. [2] J. Bigün and G. H. Granlund, "Optimal orientation detection of linear symmetry",
       ICCV 1987.
    """
    from . import _structure_tensor_kernels

    arr = np.asarray(tensor)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype.kind != "f":
        raise InputError(f"tensor must be a float (H, W, 3) array [E, F, G], got {arr.dtype} {arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.isfinite(arr).all():
        raise InputError("tensor contains NaN or infinite values")
    h, w, _ = arr.shape
    lam1 = np.empty((h, w), dtype=np.float32)
    lam2 = np.empty((h, w), dtype=np.float32)
    tangent = np.empty((h, w, 2), dtype=np.float32)
    aniso = np.empty((h, w), dtype=np.float32)
    for_thread(_structure_tensor_kernels.tensor_eigen)(arr, lam1, lam2, tangent, aniso)
    return TensorEigen(lam1, lam2, tangent, aniso)
