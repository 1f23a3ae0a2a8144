"""numba kernels of the bilateral family: full kernel, orientation-aligned and flow-based passes.

The public functions in :mod:`brushwork.filters.bilateral` and
:mod:`brushwork.filters.oriented_bilateral` validate, pad and allocate; nothing here checks its
arguments.  Colour images are planar ``(3, H, W)`` float32 arrays padded by ``P`` replicated
pixels on every side, so that every neighbour a kernel reads lies inside the array: no clamping
in the inner loops, and all indices are unsigned (numba then emits no negative-index
wraparound and LLVM keeps loads contiguous or uses plain gathers, see DESIGN.md).

Every kernel is parallel over rows and runs its inner loop over the pixels of one row, so the
loop vectorizes: per-pixel state that must survive from one tap to the next lives in one
``(k, W)`` scratch array.  Range and direction-dependent spatial weights are evaluated with
:func:`exp_neg`, a polynomial that vectorizes (a lookup table costs a gather per sample and
numba's ``exp`` is scalar); like the lookup table of
:func:`~brushwork.filters.bilateral.range_weight_table`, range weights are cut to 0 from a
Lab distance of ``4 sigma_r`` on.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel, parallel_kernel, prange
from ._separable_bilateral_kernels import normalize_padded_row, normalize_row


@kernel(inline="always")
def exp_neg(z):
    """``exp(z)`` for float32 ``z <= 0``, relative error below 1e-4 (0 below ``z = -16``).

    ``(p(z / 32))^32`` with ``p`` the degree-6 Taylor polynomial of ``exp`` on [-0.5, 0]:
    a dozen vector operations, where a lookup table costs a gather and numba's ``exp`` is
    scalar.
    """
    u = max(z, np.float32(-16.0)) * np.float32(1.0 / 32.0)
    p = np.float32(1.0) + u * (np.float32(1.0) + u * (np.float32(0.5) + u * (
        np.float32(1.0 / 6.0) + u * (np.float32(1.0 / 24.0) + u * (
            np.float32(1.0 / 120.0) + u * np.float32(1.0 / 720.0))))))
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    return p if z > np.float32(-16.0) else np.float32(0.0)


@kernel(inline="always")
def range_weight(d2, inv_2sr2):
    """``exp(-d2 / (2 sigma_r^2))``, cut to 0 from ``d = 4 sigma_r`` on (as the lookup table
    of :func:`~brushwork.filters.bilateral.range_weight_table`)."""
    z = -d2 * inv_2sr2
    return exp_neg(z) if z > np.float32(-8.0) else np.float32(0.0)


@parallel_kernel
def bilateral_full(src, dst, spatial, inv_2sr2):
    """Full-kernel bilateral filter over the disk ``dx^2 + dy^2 <= r^2``.

    ``src`` is ``(3, H + 2r, W + 2r)`` (padded by ``r``), ``dst`` is ``(3, H, W)``,
    ``spatial`` is the ``(2r + 1, 2r + 1)`` table of spatial weights with zeros outside the
    disk (those taps are skipped); ``inv_2sr2 = 1 / (2 sigma_r^2)``.
    """
    _, h, w = dst.shape
    r = (spatial.shape[0] - 1) // 2
    for y in prange(h):
        acc = np.zeros((4, w), dtype=np.float32)
        cy = np.uint64(y + r)
        for i in range(2 * r + 1):
            ny = np.uint64(y + i)
            for j in range(2 * r + 1):
                sk = spatial[i, j]
                if sk == 0.0:
                    continue
                for x in range(w):
                    nx = np.uint64(x + j)
                    cx = np.uint64(x + r)
                    n0 = src[0, ny, nx]
                    n1 = src[1, ny, nx]
                    n2 = src[2, ny, nx]
                    d0 = n0 - src[0, cy, cx]
                    d1 = n1 - src[1, cy, cx]
                    d2 = n2 - src[2, cy, cx]
                    wgt = sk * range_weight(d0 * d0 + d1 * d1 + d2 * d2, inv_2sr2)
                    acc[0, x] += wgt * n0
                    acc[1, x] += wgt * n1
                    acc[2, x] += wgt * n2
                    acc[3, x] += wgt
        normalize_row(acc, dst, y)


@parallel_kernel
def oriented_pass(src, dst, step, r, inv_2sd2, inv_2sr2, pad):
    """One 1-D bilateral pass along a per-pixel straight line (Kyprianidis & Döllner 2008).

    ``step[:, y, x] = (ux, uy)`` is the unit direction divided by ``max(|dx|, |dy|)``: the
    major component is exactly +-1, so samples ``x +- k (ux, uy)`` (``k = 1 .. r``) sit on a
    pixel row or column and are interpolated linearly between the two pixels along the other
    axis.  Sample ``k`` lies at distance ``k |u|`` and has spatial weight
    ``exp(-k^2 |u|^2 inv_2sd2)``.  ``src`` and ``dst`` are padded by ``pad >= r + 1``; only
    the interior of ``dst`` is written.

    Per row and ``k``, a first loop fetches the two interpolated samples of every pixel into a
    buffer and a second computes the weights and accumulates: split this way both loops
    vectorize well (fused, the gathers and the weight arithmetic ran 2.5x slower here).  The
    sample addresses are formed as offsets from the centre pixel in float arithmetic (small
    exact integers), which avoids 64-bit vector multiplies.
    """
    _, hp, wp = src.shape
    h = hp - 2 * pad
    w = wp - 2 * pad
    flat = src.reshape(src.size)
    plane = np.uint64(hp * wp)
    plane2 = np.uint64(2 * hp * wp)
    fwp = np.float32(wp)
    one = np.float32(1.0)
    for y in prange(h):
        acc = np.empty((4, w), dtype=np.float32)
        buf = np.empty((6, w), dtype=np.float32)  # the samples at +k and at -k
        cy = np.uint64(y + pad)
        rowbase = np.int64((y + pad) * wp + pad)
        for x in range(w):
            cx = np.uint64(x + pad)
            acc[0, x] = src[0, cy, cx]
            acc[1, x] = src[1, cy, cx]
            acc[2, x] = src[2, cy, cx]
            acc[3, x] = 1.0
        for k in range(1, r + 1):
            fk = np.float32(k)
            fk2 = np.float32(k * k)
            for x in range(w):
                ux = step[0, y, x]
                uy = step[1, y, x]
                xmajor = abs(ux) >= abs(uy)
                minor = uy if xmajor else ux
                major = one if (ux if xmajor else uy) > 0.0 else -one  # the unit step's sign
                ms = fwp if xmajor else one  # address step along the minor axis
                mj = major if xmajor else major * fwp  # and along the major axis
                c = np.int64(rowbase + x)
                m = fk * minor
                fl = np.floor(m)
                f = m - fl
                g = one - f
                i0 = np.uint64(c + np.int64(fl * ms + fk * mj))
                i1 = i0 + np.uint64(ms)
                buf[0, x] = g * flat[i0] + f * flat[i1]
                buf[1, x] = g * flat[i0 + plane] + f * flat[i1 + plane]
                buf[2, x] = g * flat[i0 + plane2] + f * flat[i1 + plane2]
                m = -m
                fl = np.floor(m)
                f = m - fl
                g = one - f
                i0 = np.uint64(c + np.int64(fl * ms - fk * mj))
                i1 = i0 + np.uint64(ms)
                buf[3, x] = g * flat[i0] + f * flat[i1]
                buf[4, x] = g * flat[i0 + plane] + f * flat[i1 + plane]
                buf[5, x] = g * flat[i0 + plane2] + f * flat[i1 + plane2]
            for x in range(w):
                ux = step[0, y, x]
                uy = step[1, y, x]
                cx = np.uint64(x + pad)
                c0 = src[0, cy, cx]
                c1 = src[1, cy, cx]
                c2 = src[2, cy, cx]
                sk = exp_neg(-fk2 * (ux * ux + uy * uy) * inv_2sd2)
                n0 = buf[0, x]
                n1 = buf[1, x]
                n2 = buf[2, x]
                d0 = n0 - c0
                d1 = n1 - c1
                d2 = n2 - c2
                wa = sk * range_weight(d0 * d0 + d1 * d1 + d2 * d2, inv_2sr2)
                m0 = buf[3, x]
                m1 = buf[4, x]
                m2 = buf[5, x]
                d0 = m0 - c0
                d1 = m1 - c1
                d2 = m2 - c2
                wb = sk * range_weight(d0 * d0 + d1 * d1 + d2 * d2, inv_2sr2)
                acc[0, x] += wa * n0 + wb * m0
                acc[1, x] += wa * n1 + wb * m1
                acc[2, x] += wa * n2 + wb * m2
                acc[3, x] += wa + wb
        normalize_padded_row(acc, dst, cy, pad, w)


@parallel_kernel
def trace_stream_lines(tangent, r, pad, offsets):
    """The stream lines of a tangent field through every pixel, as nearest-pixel offsets.

    From each pixel centre the line is traced both ways with ``r`` Euler steps of unit
    length: the tangent is read at the nearest pixel and flipped to agree with the previous
    step (the field is defined up to sign).  ``offsets[side, k - 1, :, y, x]`` receives the
    int8 ``(dx, dy)`` from the pixel to the nearest pixel of step ``k`` (``side`` 0 follows
    ``+t``, 1 follows ``-t``).  ``tangent`` is a unit field ``(2, H + 2 pad, W + 2 pad)``
    with replicated borders, ``pad >= r + 1``.  The field does not change between the
    iterations of the flow-based filter, so the lines are traced once.
    """
    _, hp, wp = tangent.shape
    h = hp - 2 * pad
    w = wp - 2 * pad
    fpad = np.float32(pad)
    half = np.float32(0.5)
    for y in prange(h):
        state = np.empty((4, w), dtype=np.float32)  # px, py, vx, vy of each pixel's walker
        cy = np.uint64(y + pad)
        for side in range(2):
            sgn = np.float32(1.0) if side == 0 else np.float32(-1.0)
            for x in range(w):
                cx = np.uint64(x + pad)
                state[0, x] = np.float32(x) + fpad
                state[1, x] = np.float32(y) + fpad
                state[2, x] = sgn * tangent[0, cy, cx]
                state[3, x] = sgn * tangent[1, cy, cx]
            for k in range(r):
                for x in range(w):
                    px = state[0, x]
                    py = state[1, x]
                    vx = state[2, x]
                    vy = state[3, x]
                    ix = np.uint64(px + half)
                    iy = np.uint64(py + half)
                    tx = tangent[0, iy, ix]
                    ty = tangent[1, iy, ix]
                    if tx * vx + ty * vy < 0.0:
                        tx = -tx
                        ty = -ty
                    px += tx
                    py += ty
                    state[0, x] = px
                    state[1, x] = py
                    state[2, x] = tx
                    state[3, x] = ty
                    offsets[side, k, 0, y, x] = np.int8(np.floor(px + half) - (np.float32(x) + fpad))
                    offsets[side, k, 1, y, x] = np.int8(np.floor(py + half) - (np.float32(y) + fpad))


@parallel_kernel
def flow_pass(src, dst, offsets, spatial, inv_2sr2, pad):
    """One 1-D bilateral pass along the stream lines of :func:`trace_stream_lines` (Kang et
    al. 2009).

    Step ``k`` of each line lies at arc length ``k`` and has spatial weight ``spatial[k]``;
    its colour is that of the nearest pixel, as in Kang's code (bilinear interpolation
    across a one- or two-pixel line would blur it a little more on every iteration).
    ``src`` and ``dst`` are padded by ``pad >= r + 1``; only the interior of ``dst`` is
    written.  Addresses are the centre's plus ``dy * W' + dx`` formed in float arithmetic
    (small exact integers: no 64-bit vector multiplies).
    """
    _, hp, wp = src.shape
    h = hp - 2 * pad
    w = wp - 2 * pad
    r = spatial.shape[0] - 1
    flat = src.reshape(src.size)
    plane = np.uint64(hp * wp)
    plane2 = np.uint64(2 * hp * wp)
    fwp = np.float32(wp)
    for y in prange(h):
        acc = np.empty((4, w), dtype=np.float32)
        buf = np.empty((3, w), dtype=np.float32)
        idx = np.empty(w, dtype=np.uint64)
        cy = np.uint64(y + pad)
        rowbase = np.int64((y + pad) * wp + pad)
        for x in range(w):
            cx = np.uint64(x + pad)
            acc[0, x] = src[0, cy, cx]
            acc[1, x] = src[1, cy, cx]
            acc[2, x] = src[2, cy, cx]
            acc[3, x] = 1.0
        for side in range(2):
            for k in range(r):
                sk = spatial[k + 1]
                for x in range(w):
                    dx = np.float32(offsets[side, k, 0, y, x])
                    dy = np.float32(offsets[side, k, 1, y, x])
                    idx[x] = np.uint64(rowbase + x + np.int64(dy * fwp + dx))
                # a loop of nothing but the gathers: fused with the weights they ran 2x slower
                for x in range(w):
                    i0 = idx[x]
                    buf[0, x] = flat[i0]
                    buf[1, x] = flat[i0 + plane]
                    buf[2, x] = flat[i0 + plane2]
                for x in range(w):
                    cx = np.uint64(x + pad)
                    n0 = buf[0, x]
                    n1 = buf[1, x]
                    n2 = buf[2, x]
                    d0 = n0 - src[0, cy, cx]
                    d1 = n1 - src[1, cy, cx]
                    d2 = n2 - src[2, cy, cx]
                    wgt = sk * range_weight(d0 * d0 + d1 * d1 + d2 * d2, inv_2sr2)
                    acc[0, x] += wgt * n0
                    acc[1, x] += wgt * n1
                    acc[2, x] += wgt * n2
                    acc[3, x] += wgt
        normalize_padded_row(acc, dst, cy, pad, w)


@parallel_kernel
def replicate_border(a, pad):
    """Fill the ``pad``-wide frame of a padded planar ``(C, H + 2 pad, W + 2 pad)`` array by
    replicating its interior's edge pixels."""
    c, hp, wp = a.shape
    h = hp - 2 * pad
    w = wp - 2 * pad
    for row in prange(hp):
        yy = np.int64(row)
        ys = min(max(yy, pad), pad + h - 1)
        for ch in range(c):
            if ys != yy:
                for xx in range(pad, pad + w):
                    a[ch, yy, xx] = a[ch, ys, xx]
            for xx in range(pad):
                a[ch, yy, xx] = a[ch, ys, pad]
                a[ch, yy, pad + w + xx] = a[ch, ys, pad + w - 1]


@parallel_kernel
def direction_steps(field, tangent_steps, gradient_steps, unit, pad):
    """Normalise a ``(H, W, 2)`` direction field and derive the per-pixel steps of
    :func:`oriented_pass`: ``t / max(|t_x|, |t_y|)`` and the same for the gradient
    ``(-t_y, t_x)``, both planar ``(2, H, W)``.  Near-zero vectors count as ``(1, 0)``.

    ``unit`` receives the unit field, planar ``(2, H + 2 pad, W + 2 pad)`` with replicated
    borders (the stream lines of :func:`flow_pass` read it); pass ``pad = -1`` to skip it.
    """
    h, w, _ = field.shape
    for y in prange(h):
        for x in range(w):
            tx = field[y, x, 0]
            ty = field[y, x, 1]
            n = np.sqrt(tx * tx + ty * ty)
            if n > np.float32(1e-6):
                tx = tx / n
                ty = ty / n
            else:
                tx = np.float32(1.0)
                ty = np.float32(0.0)
            # the major component is exactly +-1 (a division could round it: fastmath)
            one = np.float32(1.0)
            if abs(tx) >= abs(ty):
                sx = one if tx >= 0.0 else -one
                sy = ty / abs(tx)
            else:
                sx = tx / abs(ty)
                sy = one if ty >= 0.0 else -one
            tangent_steps[0, y, x] = sx
            tangent_steps[1, y, x] = sy
            gradient_steps[0, y, x] = -sy
            gradient_steps[1, y, x] = sx
            if pad >= 0:
                unit[0, y + pad, x + pad] = tx
                unit[1, y + pad, x + pad] = ty
