"""Low-passed colour differences between a stylized frame and its source: the maps under
the fidelity measures (:mod:`brushwork.metrics.fidelity`) and the video painters' tests of
whether a carried painting still shows the frame (:mod:`brushwork.video._carried`).

A style changes colours at the scale of its marks (strokes, lines, grain); what it must keep
is the colour of each region.  So both pictures are low-passed by a Gaussian before they are
compared, and the difference is the largest channel difference (values in [0, 1]).
"""

from __future__ import annotations

import numpy as np

from ..image import REC709

__all__ = ["lowpass", "error_map", "highpass", "largest_channel"]


def lowpass(img: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian low-pass of *sigma* pixels (reflecting borders)."""
    import cv2

    return cv2.GaussianBlur(img, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)


def error_map(original: np.ndarray, stylized: np.ndarray, *, sigma: float = 4.0,
              lowpassed: np.ndarray | None = None) -> np.ndarray:
    """``(H, W)`` float32: the largest channel difference between *stylized* and *original*
    (RGB frames of one size), both low-passed by *sigma* pixels (*lowpassed*: the original's,
    if already made)."""
    lo = lowpass(original, sigma) if lowpassed is None else lowpassed
    return largest_channel(np.abs(lowpass(stylized, sigma) - lo))


def largest_channel(d: np.ndarray) -> np.ndarray:
    """``d.max(axis=-1)`` of a ``(..., 3)`` array: the same values, by two ``np.maximum``
    (NumPy reduces over a last axis of 3 some 20 times slower)."""
    return np.maximum(np.maximum(d[..., 0], d[..., 1]), d[..., 2])


def highpass(img: np.ndarray, sigma: float) -> np.ndarray:
    """The luma of an RGB frame minus its Gaussian blur: the fine texture (the marks)."""
    y = np.ascontiguousarray(img @ REC709, dtype=np.float32)
    return y - lowpass(y, sigma)
