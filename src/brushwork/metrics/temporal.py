"""Temporal coherence of a stylized video, measured against the original footage.

The tutorial (Part IV, "Challenge of Temporal Coherence") names two requirements of a coherent
stylization, and leaves "an objective measure of coherence" open.  We measure three things,
always with the motion of the *original* frames (never of the stylized ones, whose flow is
what is being judged):

Warping error (Lai et al. 2018)
    For each pair of frames t, t+1: the flow from t to t+1 of the original (here OpenCV's DIS,
    "medium"; the paper used FlowNet 2), the stylized frame t+1 warped back onto frame t with
    it, and the mean squared difference to the stylized frame t over the valid pixels and the
    three channels (values in [0, 1]).  Valid pixels are not occluded and not on a motion
    boundary, with the thresholds of Sundaram et al. (2010) that the paper's code uses:
    forward-backward consistency ``|w + w'|^2 < 0.01 (|w|^2 + |w'|^2) + 0.5`` and flow gradient
    ``|grad u|^2 + |grad v|^2 <= 0.01 |w|^2 + 0.002``.  E is the mean over the T-1 pairs; a pair
    without a valid pixel counts 0, as in the paper's evaluation code.  Lower is more coherent;
    it is 0 for a perfectly warped sequence.  Caveat: it also rewards a video that does not
    change at all, so read it with the shower-door index.
Flicker
    The mean absolute difference (over the channels) between consecutive stylized frames, over
    the pixels where the *original* is static: the largest channel difference of the two
    original frames, box-blurred over 3 x 3 pixels, is below ``static_threshold`` everywhere
    within ``static_radius`` pixels.  A perfectly
    stable stylization of a static region scores 0; per-frame stochastic painting boils there.
Shower-door index
    Whether the stylized video's fine texture (its marks: strokes, grain, lines) moves with the
    content or stays on the screen.  Take the high-pass of the stylized luma (minus a Gaussian
    blur of ``highpass_sigma``).  On pixels where the content moves (valid, off motion
    boundaries, ``|w| >= min_motion`` pixels) compare two explanations of its change from frame
    t-1 to t: *attached*, the residual after warping frame t-1 with the content's motion,
    ``e_move = |H_t - warp(H_{t-1})|^2``; and *glued*, the residual without motion,
    ``e_static = |H_t - H_{t-1}|^2``.  The index is ``sum e_move / (sum e_move + sum e_static)``
    over all pairs: 0 when the texture moves exactly with the content, 1 when it stays glued
    to the screen (a static overlay), about 0.5 when it is redrawn at random each frame
    (boiling: neither explanation holds).  Undefined (None) when nothing moves.

This compares the texture's motion with the content's through the two motion hypotheses
rather than by estimating optical flow on the stylized frames: flow on flat stylized regions
and on random marks is unreliable, while the residuals need only the trusted content flow.

Scene cuts
    A pair of frames across a scene cut has no motion between them: its warping error is that
    of two unrelated pictures (one such pair inflates a 100-frame warping error about ten
    times).  Pairs whose second frame starts a shot are left out of the three pair measures.
    The cuts are found on the original frames by the render's own detector
    (:class:`~brushwork.video.shots.SceneCutDetector`, the same settings give the same cuts),
    or given (the ``resets`` of a render's report).
Fidelity
    Each frame's stale share and texture energy (:mod:`.fidelity`): whether the painting still
    shows what the frame shows.  Coherence without fidelity is a frozen video.

References
----------
.. [1] Lai, Huang, Wang, Shechtman, Yumer, Yang. "Learning Blind Video Temporal Consistency".
   ECCV, 2018.
.. [2] Sundaram, Brox, Keutzer. "Dense Point Trajectories by GPU-Accelerated Large
   Displacement Optical Flow". ECCV, 2010.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InputError
from ..image import check_image, to_rgb
from ..params import Params, param
from ..video.motion import FlowMethod

__all__ = ["CoherenceParams", "Coherence", "CoherenceMeter", "coherence", "warping_error"]


class CoherenceParams(Params):
    """Parameters of the temporal coherence metrics."""

    flow: FlowMethod = param(
        "dis", "Optical flow estimated on the original frames (see brushwork.video.motion).")
    flow_scale: float = param(1.0, "Estimate the flow on frames resized by this factor.",
                              gt=0.0, le=1.0)
    static_threshold: float = param(
        0.01, "A pixel is static when the original changes less than this (3 x 3 mean of the "
        "largest channel difference, values in [0, 1]).", gt=0.0, le=0.5)
    static_radius: int = param(4, "A static pixel also needs a static neighbourhood of this "
                               "radius (so that change spread by a filter's support near "
                               "moving content is not counted as flicker).", ge=0, le=32,
                               unit="px")
    min_motion: float = param(1.0, "Pixels of content motion needed for the shower-door test.",
                              ge=0.1, le=100.0, unit="px")
    highpass_sigma: float = param(2.0, "Gaussian sigma of the blur subtracted to keep the fine "
                                  "texture (the marks).", ge=0.5, le=20.0, unit="px")
    stale_sigma: float = param(4.0, "Gaussian sigma of the low-pass under the stale share (the "
                               "colour a region is painted in, not its strokes).", ge=0.5,
                               le=32.0, unit="px")
    stale_threshold: float = param(0.1, "A pixel is stale when its low-passed colour is this far "
                                   "from the original's (largest channel difference; 0.1 is "
                                   "about 25 of 255 levels).", gt=0.0, le=1.0)


@dataclass(frozen=True)
class Coherence:
    """What :func:`coherence` measured (see the module's definitions).

    Attributes
    ----------
    frames : int
        Frames compared (pairs = frames - 1).
    warping_error : float
        Lai et al. 2018, mean over pairs of the MSE over valid pixels (values in [0, 1]).
    flicker : float or None
        Mean absolute frame difference of the stylized video where the original is static.
    static_fraction : float
        Share of pixels (over all pairs) that were static.
    shower_door : float or None
        0 marks move with the content, 1 glued to the screen, ~0.5 redrawn at random.
    moving_fraction : float
        Share of pixels (over all pairs) used by the shower-door index.
    valid_fraction : float
        Share of pixels (over all pairs) valid for the warping error.
    per_pair : tuple of float
        The warping error of each pair used (those within a shot).
    stale_share : float
        Share of stale pixels over all frames (:mod:`.fidelity`).
    texture_energy : float
        Mean texture energy of the stylized frames (:mod:`.fidelity`).
    cuts : tuple of int
        Frames (counted from the first compared) that start a shot: their pairs are left out.
    """

    frames: int
    warping_error: float
    flicker: float | None
    static_fraction: float
    shower_door: float | None
    moving_fraction: float
    valid_fraction: float
    per_pair: tuple[float, ...]
    stale_share: float = 0.0
    texture_energy: float = 0.0
    cuts: tuple[int, ...] = ()

    def summary(self) -> dict:
        """The figures without the per-pair list, rounded (for reports)."""
        d = self.as_dict()
        d.pop("per_pair")
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in d.items()}

    def as_dict(self) -> dict:
        """Plain values for JSON."""
        d = asdict(self)
        d["per_pair"], d["cuts"] = list(self.per_pair), list(self.cuts)
        return d


def _frame(img, name: str) -> np.ndarray:
    return to_rgb(check_image(img, name=name))


class CoherenceMeter:
    """Streaming accumulator of the coherence metrics: feed frame pairs in order.

    Parameters
    ----------
    params, **overrides
        :class:`CoherenceParams`.
    cuts : iterable of int, optional
        Frames that start a shot (e.g. a render's ``resets``); found on the original frames by
        the scene-cut detector (with *cut_params*) when omitted.
    cut_params : SceneCutParams or mapping, optional
        Settings of that detector (use the render's).

    Attributes
    ----------
    last_motion : Motion or None
        The motion of the last pair (to give another meter of the same footage).

    Examples
    --------
    >>> meter = CoherenceMeter()
    >>> for original, stylized in zip(originals, stylized_frames):   # doctest: +SKIP
    ...     meter.update(original, stylized)
    >>> meter.result().warping_error                                  # doctest: +SKIP
    """

    def __init__(self, params: CoherenceParams | dict | None = None, /, *, cuts=None,
                 cut_params=None, **overrides):
        from ..video.shots import SceneCutDetector

        self.params = CoherenceParams.from_call(params, overrides)
        self._given_cuts = None if cuts is None else {int(c) for c in cuts}
        self._detector = SceneCutDetector(cut_params) if cuts is None else None
        self._cuts: list[int] = []
        self._stale = 0
        self._texture = 0.0
        self.last_motion = None
        self._prev = None  # (original, stylized, high-pass) of frame t-1
        self._frames = 0
        self._pairs: list[float] = []
        self._valid = self._pixels = 0
        self._flicker_sum = 0.0
        self._static = 0
        self._e_move = self._e_static = 0.0
        self._moving = 0

    def update(self, original, stylized, motion=None) -> None:
        """Take the next frame of both videos.

        Parameters
        ----------
        original, stylized : numpy.ndarray
            Contract frames of the same height and width (gray is taken as RGB).
        motion : Motion, optional
            Motion from the previous original frame to this one (e.g. the driver's); estimated
            with the meter's flow settings when omitted.
        """
        from ..video.motion import estimate_motion, motion_boundaries, warp

        o, s = _frame(original, "original frame"), _frame(stylized, "stylized frame")
        if o.shape != s.shape:
            raise InputError(f"frame {self._frames}: the original is {o.shape[1]} x {o.shape[0]}, "
                             f"the stylized video {s.shape[1]} x {s.shape[0]}")
        from .fidelity import highpass, stale_mask, texture_energy

        p = self.params
        hp = highpass(s, p.highpass_sigma)
        prev, self._prev = self._prev, (o, s, hp)
        t, self._frames = self._frames, self._frames + 1
        self._frame_px = o.shape[0] * o.shape[1]
        self._stale += int(stale_mask(o, s, sigma=p.stale_sigma,
                                      threshold=p.stale_threshold).sum())
        self._texture += texture_energy(hp)
        self.last_motion = None
        if prev is not None and prev[0].shape != o.shape:
            raise InputError(f"frame {t} is {o.shape[1]} x {o.shape[0]}, the one before it "
                             f"{prev[0].shape[1]} x {prev[0].shape[0]}")
        cut = self._detector.update(o) if self._detector is not None else \
            t in self._given_cuts and t > 0
        if cut:
            self._cuts.append(t)
        if prev is None or cut:
            return  # no motion across a cut: the pair measures skip it
        o0, s0, hp0 = prev
        m = motion if motion is not None else estimate_motion(o0, o, method=p.flow,
                                                                scale=p.flow_scale)
        self.last_motion = m
        if m.shape != o.shape[:2]:
            raise InputError(f"motion is {m.shape}, frames are {o.shape[:2]}")
        n = o.shape[0] * o.shape[1]
        self._pixels += n

        # Warping error on frame t-1's grid (Lai et al.: warp frame t+1 onto frame t).
        mask = m.valid_forward & ~motion_boundaries(m.forward)
        count = int(mask.sum())
        self._valid += count
        if count:
            d = (warp(s, m.forward) - s0)[mask].astype(np.float64).ravel()
            self._pairs.append(float(np.dot(d, d)) / (3 * count))
        else:
            self._pairs.append(0.0)

        # Flicker where the original does not change.
        import cv2

        change = cv2.blur(np.abs(o - o0).max(axis=2), (3, 3))
        if p.static_radius:
            side = 2 * p.static_radius + 1
            change = cv2.dilate(change, np.ones((side, side), np.uint8))
        static = change < p.static_threshold
        k = int(static.sum())
        if k:
            self._static += k
            self._flicker_sum += float(np.abs(s - s0).mean(axis=2)[static].sum(dtype=np.float64))

        # Shower door: residual of the texture under content motion vs under no motion.
        b = m.backward
        speed2 = b[..., 0] * b[..., 0] + b[..., 1] * b[..., 1]
        moving = m.valid & ~motion_boundaries(b) & (speed2 >= p.min_motion ** 2)
        k = int(moving.sum())
        if k:
            self._moving += k
            dm = (hp - warp(hp0, b))[moving].astype(np.float64)
            ds = (hp - hp0)[moving].astype(np.float64)
            self._e_move += float(np.dot(dm, dm))
            self._e_static += float(np.dot(ds, ds))

    @property
    def frames(self) -> int:
        """Frames taken so far."""
        return self._frames

    def result_cuts(self) -> tuple[int, ...]:
        """The cuts found (or given) so far."""
        return tuple(self._cuts)

    def mark_cut(self, frame: int) -> None:
        """Say that *frame* (the next to be given) starts a shot (when cuts come from
        another meter of the same footage)."""
        if self._given_cuts is None:
            raise ValueError("mark_cut is for a meter made with given cuts")
        self._given_cuts.add(int(frame))

    def result(self) -> Coherence:
        """The metrics so far; needs at least two frames."""
        if self._frames < 2:
            raise InputError(f"coherence needs at least 2 frames, got {self._frames}")
        if not self._pairs:
            raise InputError(f"coherence needs two frames of one shot; every one of the "
                             f"{self._frames} frames starts a shot")
        px = self._pixels
        total = self._e_move + self._e_static
        return Coherence(
            frames=self._frames,
            warping_error=float(np.mean(self._pairs)),
            flicker=self._flicker_sum / self._static if self._static else None,
            static_fraction=self._static / px,
            shower_door=self._e_move / total if self._moving and total > 0 else None,
            moving_fraction=self._moving / px,
            valid_fraction=self._valid / px,
            per_pair=tuple(self._pairs),
            stale_share=self._stale / (self._frame_px * self._frames),
            texture_energy=self._texture / self._frames,
            cuts=tuple(self._cuts),
        )


def coherence(original: Iterable, stylized: Iterable, *, motions: Iterable | None = None,
              params: CoherenceParams | dict | None = None, cuts=None, cut_params=None,
              **overrides) -> Coherence:
    """Warping error, flicker, shower-door index, stale share and texture energy of *stylized*
    against *original* (pairs across scene cuts left out).

    Parameters
    ----------
    original, stylized : iterables of contract frames
        The footage and its stylization, frame for frame (lists, readers...).
    motions : iterable of Motion or None, optional
        Aligned with the frames: item t is the motion from original frame t-1 to frame t (item
        0 is ignored, e.g. None).  Estimated where omitted or None.
    params, **overrides
        :class:`CoherenceParams`.
    cuts, cut_params
        As for :class:`CoherenceMeter`.

    Raises
    ------
    InputError
        The videos differ in frame count or frame size, or have fewer than 2 frames.
    """
    meter = CoherenceMeter(params, cuts=cuts, cut_params=cut_params, **overrides)
    moves = iter(motions) if motions is not None else None
    orig, styl = iter(original), iter(stylized)
    t = 0
    while True:
        a, b = next(orig, None), next(styl, None)
        if a is None or b is None:
            if a is not None or b is not None:
                longer = "original" if a is not None else "stylized"
                raise InputError(f"the videos differ in length: the {longer} video has more "
                                 f"than {t} frames, the other {t}")
            break
        m = next(moves, None) if moves is not None else None
        meter.update(a, b, None if t == 0 else m)
        t += 1
    return meter.result()


def warping_error(original: Iterable, stylized: Iterable, *, motions: Iterable | None = None,
                  **overrides) -> float:
    """The warping error of Lai et al. (2018) alone (see :func:`coherence`)."""
    return coherence(original, stylized, motions=motions, **overrides).warping_error
