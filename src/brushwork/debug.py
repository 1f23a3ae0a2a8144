"""Debug views: the intermediate fields of a pipeline as pictures a person can read.

As in Kyprianidis' demos, a pipeline shows what it computed on the way — the structure tensor's
orientation as colour, the anisotropy, the edge tangent flow as a line-integral-convolution
image, the raw DoG response, the quantized colour.  An algorithm calls :func:`view` with a name,
the array and its kind; nothing happens (and nothing is computed) unless a front end collects
views with :func:`collecting` — ``brushwork run ... --debug-dir DIR`` writes each as
``DIR/<step>-<name>.png``.

Kinds and how they are drawn (:func:`render`):

``image``        a contract image, as is;
``scalar``       any ``(H, W)`` array, stretched from its minimum to its maximum;
``unit``         an ``(H, W)`` array already in [0, 1] (anisotropy, a DoG threshold), clipped;
``signed``       ``(H, W)`` around 0 (a raw DoG response): 0 is mid-gray, +- max|v| white/black;
``lab``          CIE Lab, ``(H, W, 3)`` or planar ``(3, H, W)``, converted to sRGB;
``orientation``  an ``(H, W, 2)`` unit vector field, hue = angle mod pi;
``flow``         an ``(H, W, 2)`` vector field drawn by line integral convolution;
``motion``       an ``(H, W, 2)`` optical flow in pixels: hue = direction, brightness = speed
                 (the largest speed white-bright).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np

__all__ = ["KINDS", "view", "enabled", "collecting", "render"]

KINDS = ("image", "scalar", "unit", "signed", "lab", "orientation", "flow", "motion")
Sink = Callable[[str, np.ndarray], None]
_sink: ContextVar[Sink | None] = ContextVar("brushwork_debug", default=None)
_counter: ContextVar[list[int] | None] = ContextVar("brushwork_debug_counter", default=None)


def enabled() -> bool:
    """True while a front end collects debug views (compute optional views only then)."""
    return _sink.get() is not None


def view(name: str, value, kind: str = "image") -> None:
    """Offer an intermediate result as debug view *name*; a no-op unless collecting."""
    sink = _sink.get()
    if sink is None:
        return
    if kind not in KINDS:
        raise ValueError(f"debug view kind must be one of {KINDS}, got {kind!r}")
    counter = _counter.get()
    counter[0] += 1
    sink(f"{counter[0]:02d}-{name}", render(value, kind))


@contextmanager
def collecting(sink: Sink) -> Iterator[None]:
    """Send every view offered inside the block to ``sink(name, rgb_or_gray_image)``."""
    token = _sink.set(sink)
    token_c = _counter.set([0])
    try:
        yield
    finally:
        _sink.reset(token)
        _counter.reset(token_c)


def render(value, kind: str) -> np.ndarray:
    """Turn *value* of *kind* into a contract image (float32 in [0, 1])."""
    arr = np.asarray(value, dtype=np.float32)
    if kind == "image":
        return np.clip(arr, 0.0, 1.0)
    if kind == "unit":
        return np.clip(arr, 0.0, 1.0)
    if kind == "scalar":
        lo, hi = float(arr.min()), float(arr.max())
        return np.zeros_like(arr) if hi <= lo else (arr - lo) / (hi - lo)
    if kind == "signed":
        m = float(np.abs(arr).max())
        return np.full_like(arr, 0.5) if m == 0 else np.clip(0.5 + 0.5 * arr / m, 0.0, 1.0)
    if kind == "lab":
        from .image import lab_to_rgb

        planar = arr.ndim == 3 and arr.shape[0] == 3 and arr.shape[2] != 3
        return lab_to_rgb(arr, planar=planar)
    if kind == "orientation":
        from .fields import orientation_to_color

        return np.clip(orientation_to_color(arr), 0.0, 1.0).astype(np.float32)
    if kind == "flow":
        from .fields import line_integral_convolution

        return line_integral_convolution(arr, length=12, seed=0)
    if kind == "motion":
        import cv2

        speed = np.hypot(arr[..., 0], arr[..., 1])
        top = max(float(speed.max()), 1e-6)
        hsv = np.empty(arr.shape[:2] + (3,), np.float32)
        hsv[..., 0] = (np.degrees(np.arctan2(arr[..., 1], arr[..., 0])) + 360.0) % 360.0
        hsv[..., 1] = 1.0
        hsv[..., 2] = speed / top
        return np.clip(cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB), 0.0, 1.0)
    raise ValueError(f"debug view kind must be one of {KINDS}, got {kind!r}")
