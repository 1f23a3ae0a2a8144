"""numba kernels behind :mod:`brushwork.image` (colour conversions), parallel over rows.

The transfer curves (sRGB decode/encode) and the CIE Lab cube root are evaluated from lookup
tables with linear interpolation: ``pow`` and ``cbrt`` are scalar library calls in numba, a table
lookup vectorizes.  Tables are fine enough that the error is far below what 16-bit output can
show (see :func:`tables`).  Indices are unsigned so numba emits no negative-index wraparound,
which would turn every load into a gather.

The kernels work on planar ``(3, H, W)`` arrays so that every load and store is contiguous; the
public functions in :mod:`brushwork.image` convert from and to ``(H, W, 3)``.
"""

from __future__ import annotations

import functools

import numpy as np

from .jit import kernel, parallel_kernel, prange

# sRGB primaries, D65 white (IEC 61966-2-1); rows give X, Y, Z from linear R, G, B.
M_RGB_TO_XYZ = np.array(
    [[0.412456439, 0.357576077, 0.180437483],
     [0.212672851, 0.715151892, 0.072175],
     [0.019333895, 0.119192032, 0.950304082]],
    dtype=np.float64,
)
WHITE = M_RGB_TO_XYZ.sum(axis=1)  # XYZ of RGB = (1, 1, 1): D65 normalised to Y = 1
M_XYZ_TO_RGB = np.linalg.inv(M_RGB_TO_XYZ)
TABLE_SIZE = 16384


def _decode(v):
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _encode(v):
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.maximum(v, 0) ** (1 / 2.4) - 0.055)


def _lab_f(t):
    return np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)


@functools.cache
def tables() -> dict[str, np.ndarray]:
    """The interpolation tables over [0, 1] and the matrices, as float32.

    With 16384 entries the interpolation error is below 2e-6 for the transfer curves and below
    3e-5 L* units for the cube root (its steep part near 0 lies in the linear segment).
    """
    x = np.linspace(0.0, 1.0, TABLE_SIZE, dtype=np.float64)
    # Fold the white point into the matrices: rows of M / white give X/Xn, Y/Yn, Z/Zn directly.
    return {
        "decode": _decode(x).astype(np.float32),
        "encode": _encode(x).astype(np.float32),
        "lab_f": _lab_f(x).astype(np.float32),
        "to_xyz_n": (M_RGB_TO_XYZ / WHITE[:, None]).astype(np.float32),
        "from_xyz_n": (M_XYZ_TO_RGB * WHITE[None, :]).astype(np.float32),
    }


@kernel(inline="always")
def _lookup(table, v):
    """Linear interpolation of *table* (samples of [0, 1]) at v, v clamped to [0, 1]."""
    top = np.float32(table.size - 1)
    s = min(max(v, np.float32(0.0)), np.float32(1.0)) * top
    i = np.uint64(min(s, top - np.float32(1.0)))
    f = s - np.float32(i)
    a = table[i]
    return a + f * (table[i + np.uint64(1)] - a)


@parallel_kernel
def map_table(src, out, table):
    """out = table(src) elementwise, for arrays of any shape (flattened)."""
    a = src.reshape(-1)
    b = out.reshape(-1)
    n = a.size
    chunks = 64
    step = (n + chunks - 1) // chunks
    for c in prange(chunks):
        for i in range(c * step, min(n, (c + 1) * step)):
            b[i] = _lookup(table, a[i])


@parallel_kernel
def rgb_to_lab(rgb, lab, decode, lab_f, m):
    """Planar sRGB (3, H, W) -> planar L*a*b* (3, H, W)."""
    _, h, w = rgb.shape
    for y in prange(h):
        for x in range(w):
            r = _lookup(decode, rgb[0, y, x])
            g = _lookup(decode, rgb[1, y, x])
            b = _lookup(decode, rgb[2, y, x])
            fx = _lookup(lab_f, m[0, 0] * r + m[0, 1] * g + m[0, 2] * b)
            fy = _lookup(lab_f, m[1, 0] * r + m[1, 1] * g + m[1, 2] * b)
            fz = _lookup(lab_f, m[2, 0] * r + m[2, 1] * g + m[2, 2] * b)
            lab[0, y, x] = np.float32(116.0) * fy - np.float32(16.0)
            lab[1, y, x] = np.float32(500.0) * (fx - fy)
            lab[2, y, x] = np.float32(200.0) * (fy - fz)


@parallel_kernel
def lab_to_rgb(lab, rgb, encode, m_inv):
    """Planar L*a*b* (3, H, W) -> planar sRGB (3, H, W), clipped to [0, 1]."""
    _, h, w = lab.shape
    k = np.float32(6.0 / 29.0)
    lin = np.float32(3.0 * (6.0 / 29.0) ** 2)
    off = np.float32(4.0 / 29.0)
    for y in prange(h):
        for x in range(w):
            fy = (lab[0, y, x] + np.float32(16.0)) / np.float32(116.0)
            fx = fy + lab[1, y, x] / np.float32(500.0)
            fz = fy - lab[2, y, x] / np.float32(200.0)
            X = fx * fx * fx if fx > k else lin * (fx - off)
            Y = fy * fy * fy if fy > k else lin * (fy - off)
            Z = fz * fz * fz if fz > k else lin * (fz - off)
            rgb[0, y, x] = _lookup(encode, m_inv[0, 0] * X + m_inv[0, 1] * Y + m_inv[0, 2] * Z)
            rgb[1, y, x] = _lookup(encode, m_inv[1, 0] * X + m_inv[1, 1] * Y + m_inv[1, 2] * Z)
            rgb[2, y, x] = _lookup(encode, m_inv[2, 0] * X + m_inv[2, 1] * Y + m_inv[2, 2] * Z)
