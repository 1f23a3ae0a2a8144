"""Dense motion between consecutive frames: optical flow both ways and where it can be trusted.

Conventions
-----------
A flow is ``(H, W, 2)`` float32 in pixels, component 0 = x (columns), 1 = y (rows), defined
on the grid of one frame and pointing into the other (OpenCV's convention).  For a pair
``prev`` (frame t-1) and ``curr`` (frame t), :class:`Motion` holds

``forward``
    on *prev*'s grid: the content at pixel x of prev is at ``x + forward[x]`` in curr;
``backward``
    on *curr*'s grid: the content at pixel x of curr was at ``x + backward[x]`` in prev;
``valid``
    on *curr*'s grid: True where curr's content was visible in prev (the backward flow is
    reliable there); False where it was occluded, came in across the border, or the two flows
    disagree;
``valid_forward``
    on *prev*'s grid: True where prev's content is still visible in curr.

:func:`warp` samples an image at ``x + flow[x]``, so the flow is always the one defined on the
grid you want the result on:

- ``warp(prev_output, motion.backward)`` carries the previous (stylized) frame onto the
  current frame; trust it where ``motion.valid`` (flow-guided filtering, warping error);
- ``warp(curr, motion.forward)`` brings the current frame back onto the previous one
  (reliable where ``motion.valid_forward``);
- a point (stroke centre) p of frame t-1 moves to ``p + forward[p]`` in frame t.

Reliability follows Sundaram, Brox and Keutzer (2010): a pixel is consistent if following
the flow and coming back lands within ``|w + w'|^2 < 0.01 (|w|^2 + |w'|^2) + 0.5`` of where it
started (*w* the flow at x, *w'* the opposite flow at ``x + w``, sampled bilinearly), and its
target lies inside the frame.  :func:`motion_boundaries` gives their second test (large flow
gradients) separately, for the metrics that want it.

Flow is estimated on the original frames (never on stylized output), once per pair, by
OpenCV's DIS (Kroeger et al. 2016, preset "medium") or Farneback (2003) on Rec. 709 luma as
8-bit gray (OpenCV's flows take uint8).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from .. import debug
from ..errors import InputError, ParameterError
from ..image import REC709, check_image

__all__ = ["Motion", "FlowMethod", "estimate_motion", "warp", "consistency_mask", "motion_boundaries",
           "METHODS"]

FlowMethod = Literal["dis", "dis-fast", "farneback"]
"""Optical flow methods of :func:`estimate_motion`, declared once for every parameter that
chooses one: DIS (Kroeger et al. 2016) at OpenCV's "medium" preset, DIS at its "fast" preset
(about 3x faster at 320 x 180, less accurate: flow-blend's warping error on abstraction rose from
0.28 to 0.42 of per-frame's on Big Buck Bunny), Farneback (2003)."""
METHODS = get_args(FlowMethod)

_local = threading.local()  # one DIS object per thread (not thread-safe, cheap to keep)


@dataclass(frozen=True, eq=False)
class Motion:
    """Motion from frame t-1 (*prev*) to frame t (*curr*); see the module's conventions.

    Attributes
    ----------
    forward : numpy.ndarray
        ``(H, W, 2)`` float32 on prev's grid, pointing into curr.
    backward : numpy.ndarray
        ``(H, W, 2)`` float32 on curr's grid, pointing into prev.
    valid : numpy.ndarray
        ``(H, W)`` bool on curr's grid: curr's content was visible in prev.
    valid_forward : numpy.ndarray
        ``(H, W)`` bool on prev's grid: prev's content is visible in curr.

    The arrays of a Motion from :func:`estimate_motion` or :meth:`translation` are read-only.
    """

    forward: np.ndarray
    backward: np.ndarray
    valid: np.ndarray
    valid_forward: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` of the frames."""
        return self.forward.shape[:2]

    @classmethod
    def from_flows(cls, forward, backward) -> "Motion":
        """Motion from a forward and a backward flow; the masks by consistency."""
        f, b = _check_flow(forward, "forward"), _check_flow(backward, "backward")
        if f.shape != b.shape:
            raise InputError(f"forward flow is {f.shape}, backward flow is {b.shape}")
        return cls(f, b, consistency_mask(b, f), consistency_mask(f, b))

    @classmethod
    def zero(cls, height: int, width: int) -> "Motion":
        """No motion: a static pair."""
        return cls.translation(height, width, 0.0, 0.0)

    @classmethod
    def translation(cls, height: int, width: int, dx: float, dy: float) -> "Motion":
        """Exact motion of content shifted by (*dx*, *dy*) pixels from prev to curr, for
        testing stylizers without a codec or a flow estimator."""
        f = np.empty((height, width, 2), np.float32)
        f[..., 0], f[..., 1] = dx, dy
        return cls.from_flows(f, -f)._frozen()

    def move_points(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Carry points of frame t-1 into frame t: ``p + forward[p]``, sampled bilinearly.

        Parameters
        ----------
        points : array_like
            ``(N, 2)`` positions (x, y) in pixels on prev's grid (stroke centres, control
            points); points outside the frame take the flow of the nearest border pixel.

        Returns
        -------
        moved : numpy.ndarray
            ``(N, 2)`` float32 positions in curr.
        visible : numpy.ndarray
            ``(N,)`` bool: the point's content is still visible in curr (``valid_forward`` at
            its nearest pixel) and it landed inside the frame.
        """
        p = np.asarray(points, dtype=np.float32).reshape(-1, 2)
        h, w = self.shape
        x = np.clip(p[:, 0], 0, w - 1)
        y = np.clip(p[:, 1], 0, h - 1)
        x0 = np.minimum(x.astype(np.intp), w - 2) if w > 1 else np.zeros(len(p), np.intp)
        y0 = np.minimum(y.astype(np.intp), h - 2) if h > 1 else np.zeros(len(p), np.intp)
        fx, fy = (x - x0)[:, None], (y - y0)[:, None]
        x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
        f = self.forward
        top = f[y0, x0] * (1 - fx) + f[y0, x1] * fx
        bottom = f[y1, x0] * (1 - fx) + f[y1, x1] * fx
        moved = (p + top * (1 - fy) + bottom * fy).astype(np.float32)
        near = self.valid_forward[np.rint(y).astype(np.intp), np.rint(x).astype(np.intp)]
        inside = (moved[:, 0] >= 0) & (moved[:, 0] <= w - 1) & (moved[:, 1] >= 0) & \
            (moved[:, 1] <= h - 1)
        return moved, near & inside

    def _frozen(self) -> "Motion":
        """Make the arrays read-only: one Motion is shared by everything that needs it."""
        for a in (self.forward, self.backward, self.valid, self.valid_forward):
            a.flags.writeable = False
        return self


def _check_flow(flow, name: str) -> np.ndarray:
    a = np.asarray(flow)
    if a.ndim != 3 or a.shape[2] != 2 or a.dtype.kind != "f":
        raise InputError(f"{name} flow must be a float (H, W, 2) array, got {a.dtype} {a.shape}")
    a = np.ascontiguousarray(a, dtype=np.float32)
    if not np.isfinite(a).all():
        raise InputError(f"{name} flow contains NaN or infinite values")
    return a


def _maps(flow: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Absolute sampling positions ``x + flow[x]``: two (H, W) float32 maps for remap."""
    h, w = flow.shape[:2]
    return (flow[..., 0] + np.arange(w, dtype=np.float32),
            flow[..., 1] + np.arange(h, dtype=np.float32)[:, None])


_INTERP = {"linear": 1, "nearest": 0, "cubic": 2}  # cv2.INTER_*
_BORDER = {"replicate": 1, "constant": 0, "reflect": 4}  # cv2.BORDER_* (reflect = 101)


def warp(image, flow, *, interpolation: str = "linear", border: str = "replicate") -> np.ndarray:
    """Sample *image* at ``x + flow[x]`` (cv2.remap): the result lies on the flow's grid.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W)`` or ``(H, W, C)`` float array (an image, a flow, a mask as float...).
    flow : numpy.ndarray
        ``(H, W, 2)`` float32, x then y, in pixels, defined on the output's grid.
    interpolation : {"linear", "nearest", "cubic"}
    border : {"replicate", "constant", "reflect"}
        What is read outside *image* ("constant" reads 0).

    Returns
    -------
    numpy.ndarray
        float32, the shape of *image*.  Use the validity mask that goes with the flow.
    """
    if interpolation not in _INTERP or border not in _BORDER:
        raise ParameterError(f"interpolation must be one of {', '.join(_INTERP)} and border one "
                             f"of {', '.join(_BORDER)}; got {interpolation!r}, {border!r}")
    img = np.asarray(image)
    if img.dtype.kind != "f" or img.ndim not in (2, 3):
        raise InputError(f"image to warp must be a float (H, W) or (H, W, C) array, got "
                         f"{img.dtype} {img.shape}")
    f = _check_flow(flow, "warping")
    if img.shape[:2] != f.shape[:2]:
        raise InputError(f"image is {img.shape[:2]}, flow is {f.shape[:2]}")
    return _remap(np.ascontiguousarray(img, dtype=np.float32), *_maps(f),
                  _INTERP[interpolation], _BORDER[border])


def _remap(img, xs, ys, interpolation: int = 1, border: int = 1) -> np.ndarray:
    import cv2

    if img.ndim == 2 or img.shape[2] <= 4:
        return cv2.remap(img, xs, ys, interpolation, None, border).reshape(img.shape)
    return np.ascontiguousarray(np.dstack([
        cv2.remap(np.ascontiguousarray(img[..., c]), xs, ys, interpolation, None, border)
        for c in range(img.shape[2])]))


def consistency_mask(flow, other) -> np.ndarray:
    """Where *flow* (on one frame's grid) agrees with the opposite flow *other*, and points
    inside the frame (Sundaram et al. 2010):
    ``|w + w'(x + w)|^2 < 0.01 (|w|^2 + |w'(x + w)|^2) + 0.5``.

    Returns an ``(H, W)`` bool array on *flow*'s grid.
    """
    w, o = _check_flow(flow, "flow"), _check_flow(other, "opposite")
    if w.shape != o.shape:
        raise InputError(f"flows of shapes {w.shape} and {o.shape} cannot be compared")
    h, wd = w.shape[:2]
    xs, ys = _maps(w)
    back = _remap(o, xs, ys)
    u, v, bu, bv = w[..., 0], w[..., 1], back[..., 0], back[..., 1]
    du, dv = u + bu, v + bv  # (per component: a reduction over the axis of 2 is slow)
    agree = du * du + dv * dv < (u * u + v * v + bu * bu + bv * bv) * np.float32(0.01) + \
        np.float32(0.5)
    return agree & (xs >= 0) & (xs <= wd - 1) & (ys >= 0) & (ys <= h - 1)


def motion_boundaries(flow) -> np.ndarray:
    """Pixels on motion boundaries (Sundaram et al. 2010, also Lai et al. 2018):
    ``|grad u|^2 + |grad v|^2 > 0.01 |w|^2 + 0.002``, central differences.

    Returns an ``(H, W)`` bool array.
    """
    w = _check_flow(flow, "flow")
    gy, gx = np.gradient(w, axis=(0, 1))
    grad2 = sum(g[..., c] * g[..., c] for g in (gx, gy) for c in (0, 1))
    return grad2 > (w[..., 0] * w[..., 0] + w[..., 1] * w[..., 1]) * np.float32(0.01) + \
        np.float32(0.002)


_LUMA8 = (REC709 * 255).reshape(1, 3)


def _gray8(frame: np.ndarray) -> np.ndarray:
    """Rec. 709 luma of a checked frame as uint8 (rounded), what OpenCV's flows take."""
    import cv2

    g = cv2.transform(frame, _LUMA8) if frame.ndim == 3 else frame * np.float32(255)
    return cv2.convertScaleAbs(g)


_MIN_FLOW_SIDE = 16  # px: the smallest side the flow is estimated at


def _flow(a: np.ndarray, b: np.ndarray, method: str) -> np.ndarray:
    import cv2

    if method in ("dis", "dis-fast"):
        made = getattr(_local, method, None)
        if made is None:
            preset = cv2.DISOPTICAL_FLOW_PRESET_MEDIUM if method == "dis" else \
                cv2.DISOPTICAL_FLOW_PRESET_FAST
            dis = cv2.DISOpticalFlow_create(preset)
            made = (dis, dis.getFinestScale())
            setattr(_local, method, made)
        dis, finest = made
        # an image too small for the preset's finest scale lowers it for good (OpenCV keeps
        # it on the object): set again every time, or a flow would depend on the sizes the
        # thread saw before (the fast preset's scale 2 fell to 0 after a 48 x 27 image)
        dis.setFinestScale(finest)
        return dis.calc(a, b, None)
    return cv2.calcOpticalFlowFarneback(a, b, None, pyr_scale=0.5, levels=4, winsize=15,
                                        iterations=3, poly_n=5, poly_sigma=1.2, flags=0)


def estimate_motion(prev, curr, *, method: str = "dis", scale: float = 1.0) -> Motion:
    """Optical flow from *prev* (frame t-1) to *curr* (frame t), both ways, with the masks.

    Parameters
    ----------
    prev, curr : numpy.ndarray
        Original (not stylized) contract frames of the same shape, gray or RGB.
    method : {"dis", "dis-fast", "farneback"}
        DIS at OpenCV's "medium" preset (default), DIS at its "fast" preset, or Farneback's
        polynomial expansion (pyramid of 4 levels, window 15); see :data:`FlowMethod`.
    scale : float
        Estimate on frames resized by this factor in (0, 1] and scale the flow back up:
        about 1/scale^2 times faster, less accurate on fine motion.

    Returns
    -------
    Motion
    """
    import cv2

    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0 < scale <= 1:
        raise ParameterError(f"scale must be a number in (0, 1], got {scale!r}")
    a, b = check_image(prev, name="prev"), check_image(curr, name="curr")
    if a.shape != b.shape:
        raise InputError(f"prev is {a.shape}, curr is {b.shape}; frames must have one shape")
    h, w = a.shape[:2]
    ga, gb = _gray8(a), _gray8(b)
    # (DIS refuses images under 12 px a side: tiny frames are estimated enlarged)
    small = (max(_MIN_FLOW_SIDE, round(w * scale)), max(_MIN_FLOW_SIDE, round(h * scale)))
    resized = small != (w, h)
    if resized:
        shrink = small[0] <= w and small[1] <= h
        ga, gb = (cv2.resize(g, small, interpolation=cv2.INTER_AREA if shrink else
                             cv2.INTER_LINEAR) for g in (ga, gb))
    flows = []
    for x, y in ((ga, gb), (gb, ga)):
        f = _flow(x, y, method)
        if resized:
            f = cv2.resize(f, (w, h), interpolation=cv2.INTER_LINEAR)
            f[..., 0] *= w / small[0]
            f[..., 1] *= h / small[1]
        flows.append(f)
    motion = Motion.from_flows(*flows)._frozen()
    if debug.enabled():
        debug.view("motion-forward", motion.forward, "flow")
        debug.view("motion-valid", motion.valid.astype(np.float32), "unit")
    return motion
