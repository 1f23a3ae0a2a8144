"""Fidelity of a stylized frame to the frame it stylizes: does the painting still show what
the footage shows now?

Temporal coherence alone rewards a video that stops changing: strokes carried through an
occlusion keep the colour of what is no longer there, and a frozen video has no warping
error at all.  The tutorial's coherence has a second half -- the stylization must depict the
current frame -- and these measures make it a number.

Stale share
    Both frames are low-passed by a Gaussian of ``stale_sigma`` pixels (so that strokes,
    lines and grain -- the style -- do not count, only the colour a region is painted in), and
    a pixel is *stale* where the largest channel difference exceeds ``stale_threshold`` (0.1,
    about 25 of 255 levels).  The share of stale pixels is high for any style that changes
    colours on purpose (toon quantization, line drawings): read it against the same
    technique rendered frame by frame (``brushwork coherence --baseline``), whose stale share
    is what the style itself costs.  A carried painting that kept an occluder's colour shows
    as stale share above the baseline's.
Texture energy
    The mean square of the stylized luma's high-pass (minus a Gaussian blur of
    ``highpass_sigma``): how much visible mark-making the frames have.  Fading strokes over a
    blurred underpainting lower it (washed-out frames); compared with the baseline's.

Neither needs optical flow; both are measured on every frame, across cuts too.
"""

from __future__ import annotations

import numpy as np

from ..fields.colour_difference import error_map, highpass, lowpass

__all__ = ["stale_mask", "error_map", "lowpass", "texture_energy", "highpass"]


def stale_mask(original: np.ndarray, stylized: np.ndarray, *, sigma: float = 4.0,
               threshold: float = 0.1) -> np.ndarray:
    """Pixels where the low-passed *stylized* colour is far from the low-passed *original*.

    Parameters
    ----------
    original, stylized : numpy.ndarray
        RGB contract frames of one size.
    sigma : float
        Gaussian sigma of the low-pass, in pixels.
    threshold : float
        Largest channel difference (values in [0, 1]) of a faithful pixel.

    Returns
    -------
    numpy.ndarray of bool, ``(H, W)``
    """
    return error_map(original, stylized, sigma=sigma) > np.float32(threshold)


def texture_energy(hp: np.ndarray) -> float:
    """Mean square of a high-pass image (:func:`highpass`)."""
    v = hp.astype(np.float64).ravel()
    return float(np.dot(v, v)) / max(v.size, 1)
