"""PDE filters (technique ``diffusion``) and Kang & Lee's ``shape-simplify``.

Each ``diffusion`` case runs ``ITERATIONS`` explicit steps, so its time / ITERATIONS / megapixels
is the cost of one step per megapixel.  Peer for Perona-Malik: OpenCV's
``cv2.ximgproc.anisotropicDiffusion`` (8-bit BGR only; 8 neighbours, conductance
``exp(-(sum_c |d_c| / (3 * 255 K))^2)``), with the same K, the same number of iterations and
its own largest stable step (``alpha = 1/8`` for 8 neighbours, ours ``lambda = 1/4`` for 4).
scikit-image has no Perona-Malik, no mean curvature flow and no shock filter.

The 2048x2048 cases check that the time grows linearly with the pixel count (4x the pixels:
at most 4.5x the time).
"""

from __future__ import annotations

import pathlib
import sys

import cv2
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))

import brushwork  # noqa: E402
from run import photo  # noqa: E402

ITERATIONS = 20
K = 0.05
METHODS = ("perona-malik", "mean-curvature", "shock", "constrained-mean-curvature")


def _u8_bgr(img: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray((img * 255 + 0.5).astype(np.uint8)[..., ::-1])


def _cases_at(size_name: str, size: tuple[int, int], names: tuple[str, ...], methods=METHODS):
    for name in names:
        img = photo(name, size)
        for method in methods:
            dt = 0.5 if method == "shock" else 0.25
            ours = (lambda img=img, m=method, dt=dt: brushwork.stylize(
                img, "diffusion", method=m, iterations=ITERATIONS, time_step=dt, diffusion_contrast=K))
            peer_name = peer = None
            if method == "perona-malik":
                u8 = _u8_bgr(img)
                peer_name = "cv2.ximgproc.anisotropicDiffusion"
                peer = lambda u8=u8: cv2.ximgproc.anisotropicDiffusion(u8, 0.125, K, ITERATIONS)
            yield (f"diffusion {method}, {ITERATIONS} iterations", size_name, name, ours, peer_name, peer)
        yield ("shape-simplify (defaults: 4 rounds x 10 CMCF + 2 shock steps)", size_name, name,
               lambda img=img: brushwork.stylize(img, "shape-simplify"), None, None)


def cases():
    yield from _cases_at("1024x1024", (1024, 1024), ("astronaut", "coffee"))
    yield from _cases_at("2048x2048", (2048, 2048), ("astronaut",),
                         methods=("perona-malik", "mean-curvature"))
