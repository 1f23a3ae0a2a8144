"""The Kuwahara family of edge-preserving smoothing filters (tutorial Part III), technique ``kuwahara``.

Four members, one ``method`` each, from the blocky original to the oil-paint look:

``classic``
    Kuwahara et al. (1976): the four (r+1) x (r+1) squares that meet at the pixel; the output
    is the mean of the one with the least variance.  Constant time per pixel (running box sums).
``weighted``
    The tutorial's "Kuwahara filter with weighting functions": the same four squares, each
    weighted by a Gaussian (sigma = r/2), and instead of the hard minimum the smooth
    combination ``sum_i s_i^-q m_i / sum_i s_i^-q`` of the generalized filter.
``generalized``
    Papari, Petkov & Campisi (2007): N = 8 overlapping sectors of a disc of radius r with
    smooth weights ``K_i`` that sum to a Gaussian, combined with the same formula.
``anisotropic``
    Kyprianidis, Kang & Döllner (2009): the disc becomes an ellipse aligned with the local
    edge tangent of the smoothed structure tensor, with semi-axes ``a = r (alpha + A) / alpha``
    along the tangent and ``b = r alpha / (alpha + A)`` across it (A is the anisotropy).

The sector weights of ``generalized`` and ``anisotropic`` are the polynomial weights of
Kyprianidis et al. (2010) by default (``weights="polynomial"``, computed on the fly) or the
convolution weights ``(chi_i * G_sigma_s) . G_sigma_r`` of the 2009 paper
(``weights="convolution"``, sampled into a table); :mod:`.kuwahara_weights` defines both.

Conventions (all methods): values are filtered as given, in sRGB (the papers filter RGB);
the variance of a colour sector is the sum of its channels' variances; images are extended
beyond the border by mirror reflection without repeating the edge pixel (OpenCV's
``BORDER_REFLECT_101``, as in :mod:`brushwork.fields`).  Gray images are filtered as one
channel.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .. import debug
from ..fields.structure_tensor import TensorSigma
from ..image import check_image
from ..params import Params, param
from ..registry import register

__all__ = ["KuwaharaParams", "kuwahara", "classic_kuwahara", "weighted_kuwahara",
           "generalized_kuwahara", "anisotropic_kuwahara"]


Method = Literal["classic", "weighted", "generalized", "anisotropic"]
Weights = Literal["polynomial", "convolution"]
_BORDER = 4  # cv2.BORDER_REFLECT_101
_VSCALE = np.float32(255.0 * 255.0)  # s_i is measured in 8-bit units (see _sharpness_args)


class KuwaharaParams(Params):
    """Parameters of the Kuwahara family (defaults: the anisotropic filter as in the papers)."""

    method: Method = param("anisotropic", "Member of the family: classic (hard minimum over four "
                           "squares), weighted (Gaussian squares, smooth combination), generalized "
                           "(8 sectors of a disc) or anisotropic (8 sectors of an ellipse along "
                           "the edges).")
    radius: int = param(6, "Window radius: squares of r+1 pixels, or the radius of the disc that "
                        "the anisotropic filter stretches into an ellipse.", symbol="r",
                        ge=1, le=24, unit="px")
    sharpness: float = param(8.0, "Exponent of the sector weights 1/(1+s^q): higher values give "
                             "crisper colour boundaries (not used by classic).", symbol="q",
                             ge=1.0, le=16.0)
    alpha: float = param(1.0, "Eccentricity control of the anisotropic ellipse: smaller values "
                         "stretch it more along the edges.", symbol="alpha", ge=0.1, le=10.0)
    weights: Weights = param("polynomial", "Sector weighting functions of generalized and "
                             "anisotropic: polynomial (fast, Kyprianidis 2010) or convolution "
                             "(sampled (chi * G_sigma_s) . G_sigma_r, Papari 2007).")
    tensor_sigma: TensorSigma  # anisotropic only


def _sharpness_args(q: float) -> tuple[int, np.float32]:
    """(integer exponent or -1, float exponent) for the kernels' s^q."""
    qi = int(round(q))
    return (qi if abs(q - qi) < 1e-9 else -1), np.float32(q)


def _pad(img3: np.ndarray, pad: int, extra_right: int = 0, norm: bool = False) -> np.ndarray:
    """Planar (C [+1], H + 2 pad, W + 2 pad + extra) copy mirrored beyond the border.

    With *norm*, one more plane holds the squared norm |f|^2 of each pixel.
    """
    from . import _kuwahara_kernels as K

    h, w, c = img3.shape
    ymap = np.pad(np.arange(h), pad, mode="reflect")
    xmap = np.pad(np.arange(w), (pad, pad + extra_right), mode="reflect")
    out = np.empty((c + int(norm), ymap.size, xmap.size), dtype=np.float32)
    K.pad_planar(img3, ymap, xmap, out)
    return out


def _classic(img: np.ndarray, r: int) -> tuple[np.ndarray, np.ndarray]:
    from numba import get_num_threads

    from . import _kuwahara_kernels as K

    img3 = img if img.ndim == 3 else img[:, :, None]
    h, w, c = img3.shape
    ymap = np.pad(np.arange(h), r, mode="reflect")
    xmap = np.pad(np.arange(w), r, mode="reflect")
    out = np.empty((h, w, c), dtype=np.float32)
    idx = np.empty((h, w), dtype=np.uint8)
    K.classic_bands(img3, r, xmap, ymap, max(1, min(h, get_num_threads())), out, idx)
    return out.reshape(img.shape), idx


def _fixed(img: np.ndarray, entries, pad: int, q: float) -> np.ndarray:
    from . import _kuwahara_kernels as K

    img3 = img if img.ndim == 3 else img[:, :, None]
    Q = _pad(img3, pad, norm=True)
    out = np.empty(img3.shape, dtype=np.float32)
    dy, dx, sec, wgt, inv = entries
    K.sector_filter(Q, pad, dy, dx, sec, wgt, inv, *_sharpness_args(q), _VSCALE, out)
    return out.reshape(img.shape)


def _anisotropic(img: np.ndarray, p: KuwaharaParams) -> np.ndarray:
    from ..fields import structure_tensor, tensor_eigen
    from . import _kuwahara_kernels as K
    from .kuwahara_weights import ETA, ZETA, convolution_table, gaussian_polynomial

    eig = tensor_eigen(structure_tensor(img, sigma_smooth=p.tensor_sigma))
    debug.view("tangent", eig.tangent, "orientation")
    debug.view("tangent-flow", eig.tangent, "flow")
    debug.view("anisotropy", eig.anisotropy, "unit")
    pad = 2 * p.radius + 1  # the ellipse's semi-major axis is at most 2 r
    if img.ndim == 3:
        P = _pad(img, pad, K.CH)
    else:  # one channel: the kernels' planes 1 and 2 stay zero
        one = _pad(img[:, :, None], pad, K.CH)
        P = np.zeros((3,) + one.shape[1:], dtype=np.float32)
        P[0] = one[0]
    out = np.empty(img.shape[:2] + (img.shape[2] if img.ndim == 3 else 1,), dtype=np.float32)
    common = (P, pad, eig.tangent, eig.anisotropy, np.float32(p.radius), np.float32(p.alpha))
    tail = (*_sharpness_args(p.sharpness), _VSCALE, out)
    if p.weights == "polynomial":
        K.aniso_poly(*common, np.float32(ZETA), np.float32(ETA), gaussian_polynomial(), *tail)
    else:
        K.aniso_table(*common, convolution_table(), *tail)
    return out.reshape(img.shape)


def _run(img: np.ndarray, p: KuwaharaParams) -> np.ndarray:
    from .kuwahara_weights import disc_entries, quadrant_entries

    if p.method == "classic":
        out, idx = _classic(img, p.radius)
        debug.view("subregion", idx.astype(np.float32), "scalar")
    elif p.method == "weighted":
        out = _fixed(img, quadrant_entries(p.radius), p.radius, p.sharpness)
    elif p.method == "generalized":
        out = _fixed(img, disc_entries(p.radius, p.weights), p.radius, p.sharpness)
    else:
        out = _anisotropic(img, p)
    return out  # means of values in [0, 1]; the kernels clip the rounding


@register("kuwahara", params=KuwaharaParams, kind="image",
          references=["kuwahara1976", "papari2007", "kyprianidis2009", "kyprianidis2010", "kyprianidis2011"])
def kuwahara(image: np.ndarray, params: KuwaharaParams | None = None, /, **overrides) -> np.ndarray:
    """Kuwahara filtering: flat, edge-preserving patches, up to an oil-paint look along the edges.

    Notes
    -----
    The smooth combination uses ``w_i = 1 / (1 + s_i^q)`` with ``s_i`` the sector's standard
    deviation in 8-bit units (255 times the square root of the summed channel variances):
    proportional to ``s_i^-q`` wherever a sector varies by more than one grey level, and
    finite (1) in a flat sector where ``s_i^-q`` would divide by zero; this is the form of
    Kyprianidis' GPU code.  N = 8 sectors.  The ellipse's axis factors are clamped to
    [0.1, 2] as in the authors' implementation, so the window never exceeds 2r.  The
    anisotropic filter sums over the pixels inside the ellipse, each point-symmetric pair
    once.  The structure tensor is the colour (Di Zenzo) tensor of Sobel derivatives of the
    image, smoothed by ``tensor_sigma`` (:func:`brushwork.fields.structure_tensor`).  The
    thresholded weights and the multi-scale scheme of Kyprianidis (2011) are not implemented;
    from that paper only the polynomial weights are used.

    ``weighted`` is read from the tutorial's slide, which writes the classic filter with
    (box) weighting functions before it introduces smooth ones: the Gaussian of sigma = r/2
    over each square and the smooth combination are this module's choices.  With r = 1 the
    diagonal sectors of ``generalized`` and ``anisotropic`` hold only the centre pixel, whose
    zero variance wins: the image barely changes; use r >= 2.

    Debug views: ``subregion`` (classic: index 0-3 of the chosen square), ``tangent``,
    ``tangent-flow`` and ``anisotropy`` (anisotropic: the structure tensor's analysis).
    """
    p = KuwaharaParams.from_call(params, overrides)
    return _run(check_image(image), p)


def _call(method: str, image, **values) -> np.ndarray:
    p = KuwaharaParams.parse(method=method, **values)
    return _run(check_image(image), p)


def _default(name: str):
    return KuwaharaParams.default_of(name)


# The function forms take their defaults from KuwaharaParams (a technique's one declaration).
def classic_kuwahara(image: np.ndarray, radius: int = _default("radius")) -> np.ndarray:
    """Classic Kuwahara filter: mean of the least-variance (r+1) x (r+1) square.

    The function forms take the parameters of :class:`KuwaharaParams` as keywords, with its
    defaults, and raise :class:`~brushwork.errors.ParameterError` for a value out of range
    (here a radius outside [1, 24]); see :func:`kuwahara`.
    """
    return _call("classic", image, radius=radius)


def weighted_kuwahara(image: np.ndarray, radius: int = _default("radius"),
                      sharpness: float = _default("sharpness")) -> np.ndarray:
    """Four Gaussian-weighted squares combined by ``sum s_i^-q m_i / sum s_i^-q``."""
    return _call("weighted", image, radius=radius, sharpness=sharpness)


def generalized_kuwahara(image: np.ndarray, radius: int = _default("radius"),
                         sharpness: float = _default("sharpness"),
                         weights: str = _default("weights")) -> np.ndarray:
    """Generalized Kuwahara filter (Papari et al. 2007): 8 weighted sectors of a disc."""
    return _call("generalized", image, radius=radius, sharpness=sharpness, weights=weights)


def anisotropic_kuwahara(image: np.ndarray, radius: int = _default("radius"),
                         sharpness: float = _default("sharpness"), alpha: float = _default("alpha"),
                         weights: str = _default("weights"),
                         tensor_sigma: float = _default("tensor_sigma")) -> np.ndarray:
    """Anisotropic Kuwahara filter (Kyprianidis et al. 2009): sectors of a tangent-aligned ellipse."""
    return _call("anisotropic", image, radius=radius, sharpness=sharpness, alpha=alpha,
                 weights=weights, tensor_sigma=tensor_sigma)
