"""Hays & Essa (2004), "Image and video based painterly animation": strokes whose attributes
are smoothed over time.

Temporal method ``hays-essa`` (stroke techniques; the default for them).  The strokes move
with the content and are thinned out and born as in Litwinowicz's method
(:mod:`.litwinowicz_video`), with the paper's temporal constraints on every attribute:

Opacity
    A new stroke fades in over ``fade_frames`` frames, and a stroke that dies (too close to
    another, occluded, or a detail stroke whose edge faded) fades out over as many, kept and
    carried meanwhile, so strokes never pop in or out.  Strokes that leave the frame go at once.
Orientation
    Strokes whose centre lies on a strong gradient (Sobel magnitude of the blurred intensity at
    least ``strong_threshold``) are marked *strong*; every stroke's target direction is the
    Gaussian radial-basis interpolation (width ``rbf_sigma`` spacings) of the strong strokes'
    edge directions, ``sum_j w_j m_j e^{2 i theta_j} / sum_j w_j m_j`` over the strong strokes
    near it (doubled angles: a direction and its opposite are one orientation; *m* the
    magnitude), so it follows strokes, not the pixels' codec noise.  Where no strong stroke is
    near, the painter's interpolated field is the target.  The stroke's angle then moves towards
    the target by ``1 - orientation_smoothing`` of the difference per frame (a first-order
    low-pass; a new stroke starts on its target).
Colour
    A stroke's colour is the frame's under its centre (with the painter's perturbations), and
    follows it through a first-order low-pass (``color_smoothing``), so slow lighting changes
    are followed and codec noise is not.
Length
    Each half of a stroke grows from its centre until it is clipped at an edge of the current
    frame (Litwinowicz's test) and the half-lengths are low-passed the same way
    (``length_smoothing``).
Layers
    ``layers`` layers painted coarse to fine: layer l has strokes ``2^-l`` times the painter's
    size and spacing (the first is the painter's own, so the look is the painter's and what a
    per-frame painting shows); the finer layers hold strokes only on strong edges (a detail
    stroke dies, fading, when its edge falls below half the threshold).

For the ``litwinowicz`` painter the strokes are regrown every frame as above; any other stroke
technique is carried by the generic strategy of :mod:`._stroke_video` with the opacity fades
(its strokes' geometry is the technique's own, so orientation and length are carried, not
re-derived).

Notes
-----
Deviations: the paper's RBF interpolation solves for exact weights; here the normalised
Gaussian kernel (a smoothing RBF) over the strong strokes within three widths is used, which
never overshoots, computed by splatting the strong strokes on a grid of half a spacing and
blurring it (normalized convolution: about 2 ms a frame at 640 x 272 where a k-d tree over
the 12 nearest strong strokes cost 45 ms).  The paper paints textured brush images;
the strokes here are the stroke model's bristled strokes.  The paper's strokes move by the
mean flow under them; here by the flow at the centre.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import param
from ..references import cite
from ..strokes.litwinowicz import LitwinowiczParams, grow_lengths, nearest_sample
from ._carried import CarriedPopulation
from ._stroke_video import StrokeMotionParams, StrokeVideo
from .litwinowicz_video import GrownPopulation
from .temporal import register_temporal

__all__ = ["HaysEssa", "HaysEssaParams", "HaysEssaPopulation"]

class HaysEssaParams(StrokeMotionParams):
    """Parameters of Hays and Essa's temporally smoothed strokes."""

    fade_frames: int = param(6, "Frames over which a new stroke fades in and a dying one fades "
                             "out.", ge=1, le=100, unit="frames")
    orientation_smoothing: float = param(0.6, "Share of the previous angle kept each frame "
                                         "(0: follow the current frame at once).", ge=0.0,
                                         le=0.95)
    length_smoothing: float = param(0.5, "Share of the previous half-lengths kept each frame.",
                                    ge=0.0, le=0.95)
    color_smoothing: float = param(0.3, "Share of the previous colour kept each frame (the "
                                   "colour follows the frame under the stroke, low-passed).",
                                   ge=0.0, le=0.95)
    strong_threshold: float = param(0.04, "Gradient magnitude from which a stroke is strong "
                                    "(its edge direction guides the others; detail layers live "
                                    "there), in intensity per pixel.", ge=0.0, le=1.0)
    rbf_sigma: float = param(2.0, "Width of the Gaussian radial basis functions interpolating "
                             "the strong strokes' directions, in stroke spacings.", symbol="sigma",
                             ge=0.25, le=20.0)
    layers: int = param(2, "Layers painted coarse to fine, each half the stroke size of the one "
                        "before; the finer ones only on strong edges.", ge=1, le=4)


def _wrap(d: np.ndarray) -> np.ndarray:
    """Angle differences of orientations (period pi) into [-pi/2, pi/2)."""
    return np.mod(d + math.pi / 2, math.pi) - math.pi / 2


def _at(field: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """*field* at the pixels nearest to the points *xy*."""
    return nearest_sample(field, xy[:, 0], xy[:, 1])


class HaysEssaPopulation(GrownPopulation):
    """Litwinowicz-grown strokes in layers, with RBF orientation and smoothed attributes."""

    def __init__(self, params: LitwinowiczParams, options: HaysEssaParams):
        scales = [2.0 ** -k for k in range(options.layers)]
        super().__init__(params, options, scales, fade_frames=options.fade_frames,
                         color_smoothing=options.color_smoothing)

    allowed_reads_magnitude = True

    def allowed(self, layer, fields, xy, living=False):
        if layer == 0:
            return np.ones(len(xy), bool)
        t = self.options.strong_threshold * (0.5 if living else 1.0)
        return _at(fields.magnitude, xy) >= t

    def extra_columns(self, m):
        return {"theta": np.zeros(m), "tneg": np.zeros(m, np.float32),
                "tpos": np.zeros(m, np.float32), "rgb": np.zeros((m, 3), np.float32)}

    def target_angles(self, fields, xy) -> np.ndarray:
        """The RBF-interpolated orientation (radians, period pi) at the stroke centres *xy*.

        The strong strokes' weighted doubled-angle vectors ``m_j (cos 2 theta_j, sin
        2 theta_j)`` and weights ``m_j`` are splatted (bilinearly) on a grid of half a spacing
        and blurred by the Gaussian of width ``rbf_sigma`` spacings (normalized convolution);
        the sums are read at the centres.  Where no strong stroke lies within three widths
        (the sum of weights below one stroke of the threshold's magnitude at that distance),
        the painter's interpolated field is the target."""
        import cv2

        mag = _at(fields.magnitude, xy).astype(np.float64)
        t = _at(fields.tangent, xy).astype(np.float64)
        angle = np.arctan2(t[:, 1], t[:, 0])  # fallback: the painter's interpolated field
        strong = np.flatnonzero(mag >= self.options.strong_threshold)
        if not len(strong):
            return angle
        gx = _at(fields.gx, xy[strong]).astype(np.float64)
        gy = _at(fields.gy, xy[strong]).astype(np.float64)
        g2 = np.maximum(gx * gx + gy * gy, 1e-30)
        # along the edge (gradient turned by 90 degrees): the doubled angle changes sign
        m = mag[strong]
        chan = np.stack([m, -m * (gx * gx - gy * gy) / g2, -m * 2.0 * gx * gy / g2], axis=1)
        cell = 0.5 * self.p.spacing
        h, w = self.shape
        gh, gw = int(h / cell) + 2, int(w / cell) + 2
        u, v = xy[strong, 0] / cell, xy[strong, 1] / cell
        i0, j0 = np.floor(v).astype(np.intp), np.floor(u).astype(np.intp)
        fy, fx = v - i0, u - j0
        grid = np.zeros((gh * gw, 3))
        for di, dj, wt in ((0, 0, (1 - fy) * (1 - fx)), (0, 1, (1 - fy) * fx),
                           (1, 0, fy * (1 - fx)), (1, 1, fy * fx)):
            idx = np.clip(i0 + di, 0, gh - 1) * gw + np.clip(j0 + dj, 0, gw - 1)
            for c in range(3):
                grid[:, c] += np.bincount(idx, wt * chan[:, c], minlength=gh * gw)
        sig = self.options.rbf_sigma * self.p.spacing / cell
        k = 2 * int(math.ceil(3 * sig)) + 1  # the kernel reaches three widths
        blur = cv2.GaussianBlur(grid.reshape(gh, gw, 3).astype(np.float32), (k, k), sig,
                                borderType=cv2.BORDER_CONSTANT)
        from ._stroke_video import sample_colors

        at = sample_colors(np.ascontiguousarray(blur), xy / cell).astype(np.float64)
        g1 = cv2.getGaussianKernel(k, sig).ravel()
        floor = self.options.strong_threshold * float(g1[0] * g1[k // 2])  # one at 3 widths
        has = at[:, 0] > 0.5 * max(floor, 1e-12)
        angle[has] = 0.5 * np.arctan2(at[has, 2], at[has, 1])
        return angle

    def geometry(self, fields, cols, fresh):
        o = self.options
        x, y = cols["x"].astype(np.float64), cols["y"].astype(np.float64)
        target = self.target_angles(fields, np.stack([x, y], axis=1))
        prev = cols["theta"]
        theta = np.where(fresh, target, prev + (1.0 - o.orientation_smoothing) * _wrap(target - prev))
        cols["theta"] = theta
        dx, dy = np.cos(theta + cols["turn"]), np.sin(theta + cols["turn"])
        t_neg, t_pos = grow_lengths(self.p, fields, x, y, dx, dy, cols["half"])
        a = np.float32(1.0 - o.length_smoothing)
        cols["tneg"] = np.where(fresh, t_neg, cols["tneg"] + a * (t_neg - cols["tneg"]))
        cols["tpos"] = np.where(fresh, t_pos, cols["tpos"] + a * (t_pos - cols["tpos"]))
        pts = np.empty((len(x), 2, 2), np.float32)
        pts[:, 0, 0], pts[:, 0, 1] = x - cols["tneg"] * dx, y - cols["tneg"] * dy
        pts[:, 1, 0], pts[:, 1, 1] = x + cols["tpos"] * dx, y + cols["tpos"] * dy
        return pts.reshape(-1, 2), np.arange(0, 2 * len(x) + 1, 2, dtype=np.int64)


@register_temporal("hays-essa", params=HaysEssaParams, kinds=("strokes",), rank=30,
                   references=cite("hays2004", "litwinowicz1997"))
class HaysEssa(StrokeVideo):
    """Strokes carried by the optical flow with temporally smoothed opacity, orientation and
    length (Hays & Essa 2004)."""

    def _population(self):
        if isinstance(self.params, LitwinowiczParams):
            return HaysEssaPopulation(self.params, self.options)
        return CarriedPopulation(self.technique, self.params, self.options,
                                 fade_frames=self.options.fade_frames,
                                 color_smoothing=self.options.color_smoothing)
