"""PatchMatch (Barnes, Shechtman, Finkelstein & Goldman 2009): an approximate nearest-neighbour
field between two multi-channel feature images.

For every pixel of the *source* image, :func:`nearest_neighbour_field` finds a pixel of the
*target* image whose patch is close to its own under a weighted sum of squared differences:
channel ``c`` weighs ``w_c``, the window offset ``k`` weighs ``g_k`` (uniform or Gaussian),
and channels past ``window_channels`` are compared at the centre only (they describe a
neighbourhood already, like the coarse-level features of image analogies).  The algorithm is
the paper's: a random initial field (or a given one), then iterations of propagation (a
neighbour's match, shifted, is tried) and random search (targets drawn around the current match
within radii shrinking by alpha = 1/2), coarse to fine over Gaussian pyramids of both images.

Notes
-----
The paper propagates in scanline order over the whole image, alternating direction, which is
sequential.  Here an iteration is two sweeps in the paper's order, but split so that threads
do not race: first along every row (each row one task, pixels in order, each trying the
neighbour it just updated), then down every column (blocks of 16 columns one task, each pixel
trying the one above); odd iterations run right to left and bottom to top.  A task reads only
its own pixels, so the field does not depend on the number of threads, and information still
crosses the whole image in one sweep (the jump-flood schedule of GPU PatchMatch, used here
before, moved it 3 px per iteration for 8 candidates a pixel; the sweeps give the same mean
cost at 640x480 for 2).  The random search follows the paper: candidates ``v0 + w alpha^i R_i``
around the match v0 it starts from.  They are drawn first and each gets a lower bound of its
distance from the weighted patch means and spreads (with the weights summing to 1 the
distance splits into the means' squared difference plus that of the deviations from the
means, and the latter is at least ``(sigma_s - sigma_t)^2`` by Cauchy-Schwarz; exact); the memory reads of the bounds are independent, so the processor overlaps
them, and a candidate whose bound already exceeds the best is never read further.  Patch
distances stop as soon as the partial sum reaches the best so far (the paper's early
termination).  Patches that cross the border are clamped to it (replicated edge), so every
target pixel can be a match.

A uniform window (the paper's) compares the window channels quantized to 16-bit integers,
``round(q (x - c))`` with ``c`` the middle of each channel's range and ``q`` mapping the
largest half-range to 8191 (1/16382 of the range, 64 times finer than 8-bit colour; Barnes et
al. compare 8-bit colour in integers too), so that the patch sums run in integer SIMD lanes,
twice as fast as in float; the distance is that of the quantized features, within
``2 |s - t| / q + 1 / q^2`` of the exact one for each squared difference.  Gaussian windows
are compared in float32.

Speed (neither changes which candidates are tried nor in which order): a patch row is summed
in SIMD with its lanes added in a fixed order (the same bits however the kernel was compiled),
and the random search of a block's row of pixels draws all its candidates and prefetches the
cache lines of their bounds before reading any, since these reads, anywhere in the target,
were two thirds of its time (:mod:`._patchmatch_kernels`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import InputError, ParameterError
from ..fields.pyramid import MIN_LEVEL_SIZE

__all__ = ["NearestNeighbourField", "Window", "window", "features", "Problem", "problem", "solve",
           "nearest_neighbour_field", "field_cost", "brute_force_field"]



class NearestNeighbourField(NamedTuple):
    """A nearest-neighbour field: ``field`` (H, W, 2) int32 target positions (x, y) of every
    source pixel, ``cost`` (H, W) float32 their patch distances."""

    field: np.ndarray
    cost: np.ndarray


class Window(NamedTuple):
    """A patch window: offsets (``oy``, ``ox``) and weights ``g`` summing to 1, heaviest first
    (so that early termination bites soon), and its ``radius``."""

    oy: np.ndarray
    ox: np.ndarray
    g: np.ndarray
    radius: int


def window(radius: int, sigma: float | None = None) -> Window:
    """The ``(2r+1)^2`` window of *radius*: uniform weights, or Gaussian of *sigma* pixels."""
    if not isinstance(radius, (int, np.integer)) or not 0 <= radius <= 16:
        raise ParameterError(f"patch radius must be an integer in [0, 16], got {radius!r}")
    if sigma is not None and not sigma > 0:
        raise ParameterError(f"patch sigma must be > 0 (or None for uniform), got {sigma!r}")
    r = int(radius)
    oy, ox = (a.ravel() for a in np.mgrid[-r:r + 1, -r:r + 1])
    g = np.ones(oy.size) if sigma is None else np.exp(-(oy**2 + ox**2) / (2.0 * sigma * sigma))
    order = np.lexsort((ox, oy, -g))  # heaviest first, ties in raster order
    g = g[order] / g.sum()
    return Window(oy[order].astype(np.int64), ox[order].astype(np.int64), g.astype(np.float32), r)


def features(image: np.ndarray, *, name: str) -> np.ndarray:
    """*image* as a C-contiguous ``(H, W, C)`` float32 feature image (a plane gets C = 1)."""
    arr = np.asarray(image)
    if arr.dtype.kind != "f":
        raise InputError(f"{name} must be a float feature image, got dtype {arr.dtype}")
    if arr.ndim == 2:
        arr = arr[..., None]
    if arr.ndim != 3 or min(arr.shape) < 1:
        raise InputError(f"{name} must be (H, W) or (H, W, C), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError(f"{name} holds NaN or infinite values")
    return np.ascontiguousarray(arr, dtype=np.float32)


def _weights(weights, channels: int) -> np.ndarray:
    if weights is None:
        return np.ones(channels, np.float32)
    w = np.asarray(weights, dtype=np.float64).ravel()
    if w.size != channels or not np.isfinite(w).all() or (w < 0).any():
        raise ParameterError(f"weights must be {channels} finite values >= 0 (one per channel), "
                             f"got {np.asarray(weights).shape} values")
    return w.astype(np.float32)


class Problem(NamedTuple):
    """A matching problem in the kernels' layout: the window channels of source and target
    ``(H, W, nw)`` flattened to 1-D (``sw``, ``tw``), the centre-only channels
    ``(H, W, n_pt)`` (``sp``, ``tp``), all scaled by the square roots of their weights, the
    window channels' weighted patch means and their spread ``(H, W, nw + 1)`` (``sm``,
    ``tm``, for a lower bound of the distance; ``(H, W, 0)`` when ``nw`` is 0), the window
    weight of every value of a patch row, ``(2r+1, (2r+1) nw)`` flattened (``g``), the radius
    ``r`` and ``nw``.

    A uniform window's window channels are int16 instead, quantized by :func:`problem`, and
    ``g`` is one value: the factor that turns their integer sum of squared differences into
    the distance."""

    sw: np.ndarray
    tw: np.ndarray
    sp: np.ndarray
    tp: np.ndarray
    sm: np.ndarray
    tm: np.ndarray
    g: np.ndarray
    r: int
    nw: int


QUANTA = 8191  # a uniform window's window channels: integers in [-QUANTA, QUANTA]


def problem(source: np.ndarray, target: np.ndarray, weights, window_channels: int | None,
            win: "Window") -> Problem:
    """The :class:`Problem` of two checked feature images (see
    :func:`nearest_neighbour_field` for the arguments).

    With a uniform window the window channels (after their weights) are quantized to
    integers, ``round(q (x - c))``, ``c`` the middle of each channel's range over both images
    and ``q = QUANTA / h``, ``h`` the largest half-range, so that the kernels sum squared
    differences in 16- and 32-bit integer lanes (at most 8 squares of at most
    ``(2 QUANTA)^2`` a lane: no overflow); the distance is then ``g0 / q^2`` times that sum,
    ``g0`` the window's weight.  The step, ``1 / q``, is 1/8191 of the half-range whatever
    the features' offset (features around 1000 are matched as finely as around 0).  The
    patch means and spreads of the bound are those of the quantized values, so the bound
    stays exact."""
    channels = source.shape[2]
    nw = channels if window_channels is None else int(window_channels)
    if not 0 <= nw <= channels:
        raise ParameterError(f"window_channels must be in [0, {channels}], got {window_channels}")
    root = np.sqrt(_weights(weights, channels))

    def split(img):
        def scaled(part, w):
            return np.ascontiguousarray(part if (w == 1).all() else part * w)
        return scaled(img[..., :nw], root[:nw]), scaled(img[..., nw:], root[nw:])

    (sw, sp), (tw, tp) = split(source), split(target)
    r = win.radius
    g = np.zeros((2 * r + 1, 2 * r + 1), np.float32)
    g[win.oy + r, win.ox + r] = win.g
    uniform = bool(np.all(win.g == win.g[0]))
    if uniform:
        # per channel, plane by plane (a reduction over the first two axes is 30 times slower)
        lo = np.array([min(sw[..., c].min(), tw[..., c].min()) for c in range(nw)], np.float64)
        hi = np.array([max(sw[..., c].max(), tw[..., c].max()) for c in range(nw)], np.float64)
        centre = ((lo + hi) / 2).astype(np.float32)  # differences do not see an offset
        half = float(((hi - lo) / 2).max(initial=0.0))
        q = QUANTA / half if half > 0 else 1.0
        sw, tw = (np.rint((rows - centre) * q).astype(np.int16) for rows in (sw, tw))
        factor = np.array([win.g[0] / (q * q)], np.float32)
        from . import _patchmatch_kernels as K

        sm, tm = (np.empty(rows.shape[:2] + (nw + (nw > 0),), np.float32) for rows in (sw, tw))
        if nw:
            K.box_statistics(sw, r, q, sm)
            K.box_statistics(tw, r, q, tm)
        return Problem(sw.reshape(-1), tw.reshape(-1), sp, tp, sm, tm, factor, r, nw)
    sm, tm = (_patch_means(rows, g) for rows in (sw, tw))
    g = np.ascontiguousarray(np.repeat(g, nw, axis=1)).reshape(-1)
    return Problem(sw.reshape(-1), tw.reshape(-1), sp, tp, sm, tm, g, r, nw)


def _patch_means(img: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The *g*-weighted mean of every window channel over each pixel's (clamped) window, and
    one more plane (when there are window channels): the spread ``sigma``, the square root of
    the *g*-weighted sum over the window and its channels of the squared deviations from the
    means (in float64, so that ``E[x^2] - m^2`` does not cancel)."""
    import cv2

    c = img.shape[2]
    out = np.empty(img.shape[:2] + (c + (c > 0),), np.float32)
    var = np.zeros(img.shape[:2], np.float64)
    g = g.astype(np.float64)
    ky, kx = g.sum(axis=1), g.sum(axis=0)  # the window's factors when it is separable
    if np.allclose(np.outer(ky, kx), g, rtol=1e-6, atol=1e-9):  # uniform and Gaussian are
        def smooth(a):
            return cv2.sepFilter2D(a, cv2.CV_64F, kx, ky, borderType=cv2.BORDER_REPLICATE)
    else:
        def smooth(a):
            return cv2.filter2D(a, cv2.CV_64F, g, borderType=cv2.BORDER_REPLICATE)
    for i in range(c):
        plane = img[..., i].astype(np.float64)
        m = smooth(plane)
        var += smooth(plane * plane) - m * m
        out[..., i] = m
    if c:
        out[..., c] = np.sqrt(np.maximum(var, 0.0))
    return out


def _reduce(img: np.ndarray) -> np.ndarray:
    """One Gaussian pyramid level of a feature image of any number of channels."""
    import cv2

    planes = [cv2.pyrDown(np.ascontiguousarray(img[..., c:c + 4]))
              for c in range(0, img.shape[2], 4)]  # OpenCV filters take up to 4 channels
    planes = [p[..., None] if p.ndim == 2 else p for p in planes]
    return np.ascontiguousarray(np.concatenate(planes, axis=2))


def nearest_neighbour_field(source, target, *, weights=None, patch_radius: int = 3,
                            patch_sigma: float | None = None, window_channels: int | None = None,
                            iterations: int = 5, scales: int = 1, seed: int = 0,
                            initial: np.ndarray | None = None,
                            fine_search: int | None = None) -> NearestNeighbourField:
    """For every pixel of *source*, an approximate nearest neighbour in *target*.

    Parameters
    ----------
    source, target : numpy.ndarray
        Feature images ``(H, W)`` or ``(H, W, C)``, float, the same C; any sizes.
    weights : array_like, optional
        ``C`` channel weights ``w_c >= 0`` (default all 1).
    patch_radius : int
        Window radius r: patches of ``(2r+1)^2`` pixels (the paper's 7x7 is r = 3).
    patch_sigma : float, optional
        Gaussian window weights of this sigma in pixels; None: uniform.
    window_channels : int, optional
        The first this many channels are compared over the window, the rest at the centre
        only (default: all over the window).
    iterations : int
        Propagation + random search iterations at each scale (the paper: 4-5).
    scales : int
        Pyramid levels, coarse to fine (1: full resolution only).  Ignored with *initial*.
    seed : int
        Seed of the random initialisation and search; the same seed gives the same field.
    initial : numpy.ndarray, optional
        A starting field ``(H, W, 2)`` of integer (x, y) target positions (clamped into the
        target), e.g. the last frame's or last iteration's.
    fine_search : int, optional
        The largest random-search radius in pixels at the levels finer than the coarsest
        (default: the target's larger side at every level, as in the paper; a few pixels
        trade some accuracy for speed, since the coarser level has searched widely).

    Returns
    -------
    NearestNeighbourField
        ``field`` (H, W, 2) int32 (x, y) and ``cost`` (H, W) float32.
    """
    src, tgt = features(source, name="source"), features(target, name="target")
    if src.shape[2] != tgt.shape[2]:
        raise InputError(f"source and target need the same channels, got {src.shape[2]} and "
                         f"{tgt.shape[2]}")
    for name, value, lo, hi in (("iterations", iterations, 0, 64), ("scales", scales, 1, 12)):
        if not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
            raise ParameterError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    win = window(patch_radius, patch_sigma)
    if initial is not None:
        init = np.asarray(initial)
        if init.shape != src.shape[:2] + (2,) or init.dtype.kind not in "iu":
            raise InputError(f"initial field must be integer {src.shape[:2] + (2,)}, got "
                             f"{init.dtype} {init.shape}")
        nnf = np.empty(src.shape[:2] + (2,), np.int32)
        nnf[..., 0] = np.clip(init[..., 0], 0, tgt.shape[1] - 1)
        nnf[..., 1] = np.clip(init[..., 1], 0, tgt.shape[0] - 1)
        return solve(problem(src, tgt, weights, window_channels, win), iterations, seed, nnf)
    pyramid = [(src, tgt)]
    while len(pyramid) < scales and min(pyramid[-1][0].shape[:2] + pyramid[-1][1].shape[:2]) \
            >= 2 * MIN_LEVEL_SIZE:
        pyramid.append((_reduce(pyramid[-1][0]), _reduce(pyramid[-1][1])))
    from . import _patchmatch_kernels as K

    result = None
    for level, (s, t) in enumerate(reversed(pyramid)):
        nnf = None
        if result is not None:
            nnf = np.empty(s.shape[:2] + (2,), np.int32)
            K.upsample_field(result.field, t.shape[0], t.shape[1], nnf)
        result = solve(problem(s, t, weights, window_channels, win), iterations,
                       seed + 7919 * level, nnf,
                       search_radius=None if nnf is None else fine_search)
    return result


def solve(prob: Problem, iterations: int, seed: int, nnf: np.ndarray | None = None,
          tangents=None, search_radius: int | None = None) -> NearestNeighbourField:
    """PatchMatch iterations at one scale from *nnf* (random when None; a valid int32 field
    of target positions otherwise, not modified).  *tangents*, unit ``(H, W, 2)`` tangent
    fields of source and target, turn the propagated offsets (for features sampled in each
    pixel's own frame, :mod:`.directional`).  *search_radius* is the largest random-search
    radius (default: the target's larger side, as in the paper)."""
    from . import _patchmatch_kernels as K

    shape = prob.sp.shape[:2]
    cost = np.empty(shape, np.float32)
    if nnf is None:
        nnf = np.empty(shape + (2,), np.int32)
        K.random_init(*prob, np.uint64(seed), nnf, cost)
    else:
        nnf = np.array(nnf, dtype=np.int32, order="C")  # a copy: the sweeps work in place
        K.evaluate(*prob, nnf, cost)
    radius = max(prob.tp.shape[:2]) if search_radius is None else int(search_radius)
    none = np.zeros((0, 0, 2), np.float32)
    src_t, tgt_t = (none, none) if tangents is None else (
        np.ascontiguousarray(t, dtype=np.float32) for t in tangents)
    import numba  # loaded by the kernels above

    # the tasks (rows, blocks of columns) handed to the threads one at a time rather than in
    # two contiguous halves: their work varies with the content (10 % less wall at 640x480)
    with numba.parallel_chunksize(1):
        for it in range(iterations):
            direction = 1 if it % 2 == 0 else -1
            for axis in (0, 1):
                K.sweep(*prob, nnf, cost, axis, direction, radius if axis == 1 else 0,
                        np.uint64(seed), 2 * it + axis, src_t, tgt_t)
    return NearestNeighbourField(nnf, cost)


def field_cost(source, target, field: np.ndarray, *, weights=None, patch_radius: int = 3,
               patch_sigma: float | None = None,
               window_channels: int | None = None) -> np.ndarray:
    """The patch distance of every entry of *field* (the cost PatchMatch minimises)."""
    src, tgt = features(source, name="source"), features(target, name="target")
    prob = problem(src, tgt, weights, window_channels, window(patch_radius, patch_sigma))
    nnf = np.ascontiguousarray(field, dtype=np.int32)
    cost = np.empty(src.shape[:2], np.float32)
    from . import _patchmatch_kernels as K

    K.evaluate(*prob, nnf, cost)
    return cost


def brute_force_field(source, target, *, weights=None, patch_radius: int = 3,
                      patch_sigma: float | None = None,
                      window_channels: int | None = None) -> NearestNeighbourField:
    """The exact nearest-neighbour field by exhaustive search, in NumPy (small images only:
    it holds a source-by-target cost matrix); the reference PatchMatch is tested against."""
    src, tgt = features(source, name="source"), features(target, name="target")
    if src.shape[0] * src.shape[1] * tgt.shape[0] * tgt.shape[1] > 4_000_000:
        raise ParameterError("brute_force_field is for small images (source x target pixels "
                             "at most 4e6)")
    w = _weights(weights, src.shape[2]).astype(np.float64)
    win = window(patch_radius, patch_sigma)
    n_win = src.shape[2] if window_channels is None else int(window_channels)

    def stacks(img):  # (pixels, offsets, channels) of clamped patches
        h, wd = img.shape[:2]
        yy, xx = np.mgrid[0:h, 0:wd]
        ys = np.clip(yy.ravel()[:, None] + win.oy[None], 0, h - 1)
        xs = np.clip(xx.ravel()[:, None] + win.ox[None], 0, wd - 1)
        return img[ys, xs].astype(np.float64)

    ps, pt = stacks(src), stacks(tgt)
    g = win.g.astype(np.float64)
    ws = (g[:, None] * w[None, :n_win]).ravel()
    a = ps[:, :, :n_win].reshape(len(ps), -1) * np.sqrt(ws)
    b = pt[:, :, :n_win].reshape(len(pt), -1) * np.sqrt(ws)
    pw = np.sqrt(w[n_win:])
    a = np.concatenate([a, src.reshape(len(ps), -1)[:, n_win:] * pw], axis=1)
    b = np.concatenate([b, tgt.reshape(len(pt), -1)[:, n_win:] * pw], axis=1)
    d = (a * a).sum(1)[:, None] + (b * b).sum(1)[None] - 2.0 * a @ b.T
    best = np.argmin(d, axis=1)
    field = np.stack([best % tgt.shape[1], best // tgt.shape[1]], axis=1).astype(np.int32)
    cost = np.maximum(d[np.arange(len(d)), best], 0.0).astype(np.float32)
    return NearestNeighbourField(field.reshape(src.shape[:2] + (2,)), cost.reshape(src.shape[:2]))
