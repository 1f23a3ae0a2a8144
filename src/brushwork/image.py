"""The image contract and colour conversions.

A brushwork image is a ``numpy.ndarray`` of dtype ``float32``, C-contiguous, shaped ``(H, W)``
(gray) or ``(H, W, 3)`` (RGB), with sRGB-encoded values in [0, 1].  Integer arrays are refused
rather than rescaled behind the caller's back; :func:`as_float32` is the explicit converter.
Functions here never modify their input.

Colour conversions follow IEC 61966-2-1 (sRGB) and CIE 1976 L*a*b* with the D65 white, in
float32 numba kernels; the transfer curves and the cube root come from finely sampled tables
(error below 1e-5, see ``brushwork._colour_kernels.tables``).  Lab uses the usual ranges:
L in [0, 100], a and b roughly in [-128, 128].
"""

from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = [
    "check_image",
    "check_channel",
    "as_float32",
    "luma",
    "luminance",
    "srgb_to_linear",
    "linear_to_srgb",
    "rgb_to_lab",
    "lab_to_rgb",
    "to_rgb",
]

# Rec. 709 / sRGB primaries: weights of Y in linear light, also used on encoded values (luma).
REC709 = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
_TOLERANCE = 1e-4  # float rounding in a caller's pipeline may overshoot [0, 1] by a hair


def check_image(image, *, name: str = "image", gray: bool = True, rgb: bool = True) -> np.ndarray:
    """Validate *image* against the contract and return it as float32, C-contiguous.

    Float arrays of any precision are accepted and converted; the result is a new array unless
    *image* already is float32 and C-contiguous (callers must not write into it either way).

    Parameters
    ----------
    image : array_like
        ``(H, W)`` or ``(H, W, 3)`` floating-point array, values in [0, 1].
    name : str
        How the array is called in error messages.
    gray, rgb : bool
        Which layouts the caller accepts.

    Raises
    ------
    InputError
        Integer or boolean dtype (use :func:`as_float32`), wrong shape, NaN or infinite values,
        values outside [0, 1].
    """
    arr = np.asarray(image)
    if arr.dtype.kind in "biu":
        raise InputError(
            f"{name} has dtype {arr.dtype}; brushwork works on float images in [0, 1] — "
            "convert with brushwork.as_float32(image) (integers are divided by their maximum)"
        )
    if arr.dtype.kind != "f":
        raise InputError(f"{name} has dtype {arr.dtype}; expected a float array with values in [0, 1]")
    allowed = [s for s, ok in (("(H, W)", gray), ("(H, W, 3)", rgb)) if ok]
    good_shape = (arr.ndim == 2 and gray) or (arr.ndim == 3 and arr.shape[2] == 3 and rgb)
    if not good_shape:
        extra = ""
        if arr.ndim == 3 and arr.shape[2] == 4:
            extra = " (RGBA: pass image[..., :3] and keep the alpha channel aside)"
        raise InputError(f"{name} has shape {arr.shape}; expected {' or '.join(allowed)}{extra}")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise InputError(f"{name} is empty (shape {arr.shape})")
    out = np.ascontiguousarray(arr, dtype=np.float32)
    lo, hi = float(out.min()), float(out.max())
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise InputError(f"{name} contains NaN or infinite values")
    if lo < -_TOLERANCE or hi > 1.0 + _TOLERANCE:
        raise InputError(
            f"{name} has values in [{lo:.4g}, {hi:.4g}]; expected [0, 1] "
            "(integer data: use brushwork.as_float32)"
        )
    if lo < 0.0 or hi > 1.0:
        out = np.clip(out, 0.0, 1.0)
    return out


def check_channel(channel, *, name: str = "channel") -> np.ndarray:
    """Validate a single float ``(H, W)`` plane of any range (L in [0, 100], a DoG response...)
    and return it as float32, C-contiguous."""
    arr = np.asarray(channel)
    if arr.ndim != 2 or arr.dtype.kind != "f":
        raise InputError(f"{name} must be a float (H, W) array, got {arr.dtype} {arr.shape}")
    return np.ascontiguousarray(arr, dtype=np.float32)


def as_float32(image) -> np.ndarray:
    """Convert an image of any numeric dtype to the contract's float32 in [0, 1].

    Unsigned and signed integers are divided by their dtype's maximum (``uint8`` by 255,
    ``uint16`` by 65535); booleans become 0 and 1; floats are only cast.  The result is then
    checked with :func:`check_image`.
    """
    arr = np.asarray(image)
    if arr.dtype == np.bool_:
        arr = arr.astype(np.float32)
    elif arr.dtype.kind in "iu":
        info = np.iinfo(arr.dtype)
        arr = np.clip(arr.astype(np.float64) / info.max, 0.0, 1.0).astype(np.float32)
    return check_image(arr)


def to_rgb(image: np.ndarray) -> np.ndarray:
    """Return a contract image as ``(H, W, 3)``: gray is repeated over three channels."""
    img = check_image(image)
    if img.ndim == 2:
        return np.repeat(img[:, :, None], 3, axis=2)
    return img


def luma(image: np.ndarray) -> np.ndarray:
    """Rec. 709 luma Y' of the sRGB-encoded values, ``(H, W)`` float32 in [0, 1].

    This is the perceptual gray most image filters want.  Gray input is returned as a copy.
    """
    img = check_image(image)
    if img.ndim == 2:
        return img.copy()
    return np.ascontiguousarray(img @ REC709, dtype=np.float32)


def luminance(image: np.ndarray) -> np.ndarray:
    """Relative luminance Y (CIE XYZ, linear light) of an sRGB image, ``(H, W)`` float32."""
    lin = srgb_to_linear(image)
    if lin.ndim == 2:
        return lin
    return np.ascontiguousarray(lin @ REC709, dtype=np.float32)


def srgb_to_linear(image: np.ndarray) -> np.ndarray:
    """Decode sRGB values to linear light (IEC 61966-2-1), float32, same shape."""
    return _map(check_image(image), "decode")


def linear_to_srgb(image: np.ndarray) -> np.ndarray:
    """Encode linear-light values in [0, 1] as sRGB, float32, same shape."""
    return _map(check_image(image, name="linear image"), "encode")


def _map(img: np.ndarray, table: str) -> np.ndarray:
    from . import _colour_kernels  # numba loads lazily so `brushwork --help` stays instant

    out = np.empty_like(img)
    _colour_kernels.map_table(img, out, _colour_kernels.tables()[table])
    return out


def rgb_to_lab(image: np.ndarray, *, planar: bool = False) -> np.ndarray:
    """CIE L*a*b* (D65) of an sRGB image, float32, L in [0, 100].

    Gray input is treated as R = G = B.  The result is ``(H, W, 3)``, or ``(3, H, W)`` with
    ``planar=True`` (the layout the filters' kernels work in).
    """
    from . import _colour_kernels

    img = check_image(image)
    if img.ndim == 2:
        rgb = np.repeat(img[None], 3, axis=0)
    else:
        rgb = np.ascontiguousarray(img.transpose(2, 0, 1))
    out = np.empty_like(rgb)
    t = _colour_kernels.tables()
    _colour_kernels.rgb_to_lab(rgb, out, t["decode"], t["lab_f"], t["to_xyz_n"])
    return out if planar else _interleave(out)


def lab_to_rgb(lab: np.ndarray, *, planar: bool = False) -> np.ndarray:
    """sRGB ``(H, W, 3)`` image of CIE L*a*b* (D65) values; out-of-gamut colours are clipped.

    *lab* is ``(H, W, 3)``, or ``(3, H, W)`` with ``planar=True``.
    """
    from . import _colour_kernels

    arr = np.asarray(lab)
    shape_ok = arr.ndim == 3 and arr.shape[0 if planar else 2] == 3
    if not shape_ok or arr.dtype.kind != "f":
        layout = "(3, H, W)" if planar else "(H, W, 3)"
        raise InputError(f"Lab array must be float {layout}, got {arr.dtype} {arr.shape}")
    view = np.ascontiguousarray(arr if planar else arr.transpose(2, 0, 1), dtype=np.float32)
    if not np.isfinite(view).all():
        raise InputError("Lab array contains NaN or infinite values")
    out = np.empty_like(view)
    t = _colour_kernels.tables()
    _colour_kernels.lab_to_rgb(view, out, t["encode"], t["from_xyz_n"])
    return _interleave(out)


def _interleave(planar: np.ndarray) -> np.ndarray:
    """(3, H, W) -> C-contiguous (H, W, 3)."""
    import cv2  # merge is the fastest interleaving copy at hand

    return cv2.merge([planar[0], planar[1], planar[2]])
