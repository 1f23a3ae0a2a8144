"""Gaussian pyramids: filter an image at a reduced resolution and bring the result back.

A filter applied to a level of the image's Gaussian pyramid reaches ``2^levels`` times as far
for the same cost, and the upsampled result is smooth (Fischer et al. 2005 filter colour this
way; tutorial Part III).  :func:`pyramid_level` walks down with OpenCV's ``pyrDown`` (the 5-tap
binomial kernel, then every second pixel); :func:`expand_to` brings a level back to full size
by bilinear interpolation.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np

from ..params import param

__all__ = ["pyramid_level", "expand_to", "MIN_LEVEL_SIZE", "PyramidLevels"]

MIN_LEVEL_SIZE = 8  # px: a level with a side below this is not reduced further

PyramidLevels = Annotated[int, param(1, "Gaussian pyramid levels below full resolution where the "
                                     "filter works (each halves the resolution; 0: full).", ge=0, le=4)]
"""The pyramid pass's parameter, ``levels``."""


def pyramid_level(image: np.ndarray, levels: int) -> np.ndarray:
    """*image* reduced *levels* times (each halves both sides), stopping early at a side below
    :data:`MIN_LEVEL_SIZE`.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W)`` or ``(H, W, C)`` float32; not modified.
    levels : int
        Number of reductions, >= 0 (0 returns *image* itself).

    Returns
    -------
    numpy.ndarray
        The pyramid level, float32, ``ceil``-halved sides per level.
    """
    import cv2  # lazily: keeps `brushwork --help` instant

    small = image
    for _ in range(levels):
        if min(small.shape[:2]) < MIN_LEVEL_SIZE:
            break
        small = cv2.pyrDown(small)
    return small


def expand_to(level: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """A pyramid *level* brought to ``shape = (H, W)`` by bilinear interpolation (itself when it
    already has that size)."""
    import cv2

    h, w = shape
    if level.shape[:2] == (h, w):
        return level
    return cv2.resize(level, (w, h), interpolation=cv2.INTER_LINEAR)
