"""Orientation fields for the painters: from strong edges, interpolated into flat regions.

Litwinowicz (1997) orients each stroke normal to the gradient of the blurred image, and where
the gradient magnitude is near zero he discards the gradient and interpolates the directions of
the surrounding "good" values with a thin-plate spline.  The tutorial (Part II, "Tips on
reducing flicker") suggests interpolating from strong edges only, with a Poisson fill as the
fast alternative.  That is what :func:`fill_orientation` does:

* an orientation is an angle mod pi, so it is represented by its *doubled-angle* vector
  ``(cos 2t, sin 2t)``: opposite tangents ``t`` and ``-t`` map to the same vector and averaging
  is meaningful;
* both components solve the Laplace equation ``Delta u = 0`` on the unknown pixels, with the
  known pixels as Dirichlet constraints and a zero normal derivative at the image border;
* the result is normalised and halved back to a unit tangent.

The solver is a cascadic multigrid: the constraints are averaged down a pyramid of 2x2 blocks
to a grid of at most 32 pixels a side, solved there to convergence by SOR, and each finer level
starts from the bilinear upsampling of the coarser solution and is smoothed by a few damped
Jacobi sweeps (the coarse grid has already settled the low frequencies, which plain relaxation
would take thousands of sweeps to propagate).  On a photo's strong edges it agrees with a direct
sparse solve to about 1.5 degrees on average, far below the painters' angle perturbation, and
costs 0.05-0.1 s for a megapixel on two busy cores.

The harmonic fill (a membrane) is less smooth than the paper's thin-plate spline (a plate) at
isolated constraints, where it has a cusp; with constraints along whole edges the difference is
slight, and it needs no dense linear system.  This deviation is named in the painters' Notes.

User guidance (issue 4, item 6) enters through :func:`guide_field`: an angle image or a vector
field replaces the image's own orientation, and its unknown pixels (NaN angles, zero vectors:
e.g. a few guide curves drawn into an empty field) are filled by the same interpolation.

Conventions: tangents are ``(H, W, 2)`` float32 unit vectors, component 0 = x (columns),
1 = y (rows, down); angles are radians measured from +x towards +y (as in
:func:`brushwork.fields.lic.orientation_to_color`), taken mod pi.
"""

from __future__ import annotations

import numpy as np

from .. import debug
from ..errors import InputError
from ..jit import sized

__all__ = ["guide_field", "guide_tangent", "fill_orientation", "gradient_tangent",
           "stroke_orientation"]

_COARSEST = 32      # px: the pyramid stops when both sides are at most this
_OMEGA = np.float32(0.9)  # damping of the Jacobi sweeps on the finer levels
_FINE_SWEEPS = 8    # Jacobi sweeps on the finest level; each coarser level gets twice as many
_MAX_SWEEPS = 64


def gradient_tangent(gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
    """Unit tangents normal to the gradient ``(gx, gy)``: ``(-gy, gx) / |g|``, ``(1, 0)`` where
    the gradient vanishes.  Returns ``(H, W, 2)`` float32."""
    mag = np.hypot(gx, gy)
    safe = np.where(mag > 0, mag, 1.0).astype(np.float32)
    t = np.empty(gx.shape + (2,), np.float32)
    t[..., 0] = np.where(mag > 0, -gy / safe, 1.0)
    t[..., 1] = gx / safe
    return t


def guide_field(orientation, shape: tuple[int, int], *, name: str = "orientation"):
    """Read a user orientation guide: ``(tangent, known)`` for a canvas of *shape*.

    Parameters
    ----------
    orientation : array_like
        ``(H, W)`` angles in radians (stroke direction from +x towards +y, mod pi; NaN where
        unknown) or ``(H, W, 2)`` vectors ``(x, y)`` of any length (zero where unknown; the sign
        does not matter).
    shape : (int, int)
        The canvas ``(H, W)``; the guide must have this size.
    name : str
        How the argument is called in error messages.

    Returns
    -------
    tangent : numpy.ndarray
        ``(H, W, 2)`` float32 unit vectors (``(1, 0)`` at unknown pixels).
    known : numpy.ndarray
        ``(H, W)`` bool: where the guide gives a direction.

    Raises
    ------
    InputError
        Wrong shape or dtype, infinite values, or no known pixel at all.
    """
    arr = np.asarray(orientation)
    h, w = shape
    if arr.dtype.kind not in "fiu":
        raise InputError(f"{name} must be a float array of angles or vectors, got dtype {arr.dtype}")
    arr = arr.astype(np.float64)
    if arr.shape == (h, w):
        known = np.isfinite(arr)
        if np.isinf(arr).any():
            raise InputError(f"{name} contains infinite angles (use NaN for unknown pixels)")
        a = np.where(known, arr, 0.0)
        vx, vy = np.cos(a), np.sin(a)
    elif arr.shape == (h, w, 2):
        if not np.isfinite(arr).all():
            raise InputError(f"{name} vectors must be finite (use zero vectors for unknown pixels)")
        vx, vy = arr[..., 0], arr[..., 1]
        length = np.hypot(vx, vy)
        known = length > 1e-12
        safe = np.where(known, length, 1.0)
        vx, vy = np.where(known, vx / safe, 1.0), np.where(known, vy / safe, 0.0)
    else:
        raise InputError(f"{name} must have shape ({h}, {w}) (angles in radians) or ({h}, {w}, 2) "
                         f"(vectors), got {arr.shape}")
    if not known.any():
        raise InputError(f"{name} gives no direction anywhere (all NaN or zero vectors)")
    t = np.stack([vx, vy], axis=-1).astype(np.float32)
    t[~known] = (1.0, 0.0)
    return np.ascontiguousarray(t), known


def guide_tangent(orientation, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """A user orientation guide as a whole field: :func:`guide_field` with its unknown pixels
    filled by :func:`fill_orientation`.  Returns ``(tangent, known)``: ``(H, W, 2)`` float32
    unit tangents and where the guide gave them."""
    raw, known = guide_field(orientation, shape)
    return (raw if known.all() else fill_orientation(raw, known)), known


def _restrict(K, c, s, known):
    hh, ww = (c.shape[0] + 1) // 2, (c.shape[1] + 1) // 2
    oc = np.empty((hh, ww), np.float32)
    os_ = np.empty((hh, ww), np.float32)
    ok = np.empty((hh, ww), np.bool_)
    sized(K.restrict, c.size)(c, s, known, oc, os_, ok)
    return oc, os_, ok


def _smooth(K, c, s, known, sweeps):
    """*sweeps* damped Jacobi iterations (ping-pong buffers); returns the result planes."""
    free = (~known).astype(np.float32)
    oc, os_ = np.empty_like(c), np.empty_like(s)
    step = sized(K.jacobi_step, c.size)  # (a sweep of a coarse level is less than a launch)
    for _ in range(sweeps):
        step(c, s, free, _OMEGA, oc, os_)
        c, oc, s, os_ = oc, c, os_, s
    return c, s


def fill_orientation(tangent: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Interpolate the orientation of the *known* pixels into all others (harmonic fill).

    Parameters
    ----------
    tangent : numpy.ndarray
        ``(H, W, 2)`` unit vectors; only the known pixels are read.
    known : numpy.ndarray
        ``(H, W)`` bool, the Dirichlet constraints.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 2)`` float32 unit tangents, equal to *tangent* at the known pixels.  Without any
        known pixel, a copy of *tangent*.

    Notes
    -----
    Solves ``Delta (cos 2t, sin 2t) = 0`` with the known pixels fixed and zero normal derivative
    at the image border (see the module docstring for the cascadic multigrid solver).
    """
    from . import _orientation_kernels as K

    t = np.ascontiguousarray(tangent, dtype=np.float32)
    known = np.ascontiguousarray(known, dtype=bool)
    if known.all() or not known.any():
        return t.copy()
    h, w = known.shape
    c0, s0 = np.empty((h, w), np.float32), np.empty((h, w), np.float32)
    sized(K.doubled_angle, h * w)(t, known, c0, s0)
    levels = [(c0, s0, known)]
    while max(levels[-1][0].shape) > _COARSEST:
        levels.append(_restrict(K, *levels[-1]))
    c, s, k = (a.copy() for a in levels[-1])
    c[~k] = c[k].mean()
    s[~k] = s[k].mean()
    n = max(c.shape)
    K.sor_solve(c, s, k, 2.0 / (1.0 + np.pi / n), 6 * n + 20)  # near-optimal SOR: converged
    for depth in range(len(levels) - 2, -1, -1):
        lc, ls, lk = levels[depth]
        fc, fs = lc.copy(), ls.copy()
        K.prolong(c, lk, fc)
        K.prolong(s, lk, fs)
        c, s = _smooth(K, fc, fs, lk, min(_FINE_SWEEPS << depth, _MAX_SWEEPS))
    out = np.empty_like(t)
    sized(K.tangent_from_doubled, h * w)(c, s, t, known, out)
    return out


def stroke_orientation(gx: np.ndarray, gy: np.ndarray, *, threshold: float, interpolate: bool = True,
                       orientation=None) -> tuple[np.ndarray, np.ndarray]:
    """The painters' tangent field: the image's edge tangents, or the user's guide.

    Parameters
    ----------
    gx, gy : numpy.ndarray
        ``(H, W)`` gradient of the (blurred) intensity.
    threshold : float
        Gradient magnitude (intensity per pixel) from which an edge is *strong*: its tangent is
        kept and, with *interpolate*, the others are filled from the strong ones.
    interpolate : bool
        Fill the orientation of the weak pixels from the strong ones (:func:`fill_orientation`);
        otherwise every pixel keeps its own gradient's tangent.
    orientation : array_like, optional
        User guide (:func:`guide_field`); it replaces the image's orientation, its unknown pixels
        are always filled.

    Returns
    -------
    tangent : numpy.ndarray
        ``(H, W, 2)`` float32 unit tangents.
    known : numpy.ndarray
        ``(H, W)`` bool: the pixels the field was constrained by (strong edges or guide).
    """
    if orientation is not None:
        tangent, known = guide_tangent(orientation, gx.shape)
    else:
        raw = gradient_tangent(gx, gy)
        known = np.hypot(gx, gy) >= threshold
        debug.view("gradient-orientation", raw, "orientation")
        debug.view("strong-edges", known.astype(np.float32), "unit")
        if not interpolate:
            return raw, known
        tangent = fill_orientation(raw, known)
    debug.view("orientation", tangent, "orientation")
    return tangent, known
