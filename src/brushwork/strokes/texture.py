"""Brush texture (bristle streaks) and Fast Paint Texture (Hertzmann 2002).

**Bristles.**  A flat-coloured stroke reads as a digital blob; a real brush leaves streaks along
its path where bristles carried more or less paint.  Each stroke gets a 1-D *bristle profile*
across its width: one of :data:`N_PROFILES` random profiles of :data:`N_BINS` bristles
(:func:`bristle_table`), drawn once per render seed, picked and offset by a hash of the stroke's
``id``.  A bristle has a *tone* ``z`` (zero-mean, unit variance, no broad bands) and a *load*
``b`` (``0.75 + 0.25 z``).  At a pixel, the bristle is looked up at the signed distance to the
nearest segment's *line* (not to the segment), so streaks run straight along the stroke and on
through its round caps, as the bristles of a flat brush do, instead of curling round the caps in
rings (which read as a tube).  What a bristle does (:func:`texture_table`):

* **tone**: the paint's colour moves by ``shade * z`` times its headroom,
  ``(1 - w) c + w (1 - c)`` per channel with ``w`` the square of the paint's largest channel:
  in proportion to the colour for dark paint (hue kept, black stays black) and to its distance
  from white for light paint (white stays white), scaled down for the rare saturated paint where
  the largest shift would leave [0, 1].  The shift never clips and averages to zero, so a
  textured stroke keeps its flat colour on average, and dark paint shows its streaks at their
  relative contrast, never as grey stripes on black.
* **along the stroke**: the streaks' contrast grows from half at the head (a loaded brush lays
  even paint) to full at the tail, and the driest bristles (``z < -1/2``) run out of paint up to
  ``fray * min(r, L / 2)`` before the tip (``L`` the stroke's length, ``r`` its radius): a ragged
  tail instead of a stamped outline.
* **dry gaps**: the driest bristles thin the paint a little (opacity times ``1 - strength g^2``,
  ``g = max(0, 1 - 2 b)`` over a load blended with its neighbours); on average that is
  ``strength`` times 1/300 of the coverage, so the paint below barely shows and the colour stays.

The profile depends only on the render seed and the stroke id, so editing, reordering or
re-rendering a StrokeSet keeps each stroke's look.

**Fast Paint Texture** (Hertzmann, NPAR 2002).  Every stroke also renders a height map into a
height field of the painting, composited like its colour (the "over" operator with the stroke's
coverage and opacity), so a later stroke covers the relief of those below: a layer of paint that
thins over the outer third of the stroke's radius, plus the bristle ridges (``ridge * b``).  The painting's colours are
then lit by bump mapping (:func:`paint_texture`): normals from the height field's central
differences, one directional light (azimuth, elevation), Lambert diffuse with some ambient light,
and a Blinn-Phong specular term.

Deviations from the paper: Hertzmann texture-maps scanned height and opacity images onto the
stroke's triangle strip; here the height texture is procedural (paint layer and bristles) so that no
image files are needed and every stroke differs.  The lighting is normalised so that a flat
height field leaves the colours unchanged (diffuse divided by its flat value, the flat specular
level subtracted), so paint texture only adds relief and never tints or greys the painting.

The bristle texture before this one thinned the paint by ``1 - 0.6 (1 - b)^2`` everywhere and
multiplied its colour by the tone, looked up at the signed distance to the curve: dark paint on
a light canvas let the canvas through every streak (dark paint turned into grey-striped "tar",
its mean 6 to 25/255 lighter than flat paint) and the streaks ran round the caps parallel to the
border, so that every stroke was outlined like a tube.  ``tests/strokes/test_paint_look.py``
measures both.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..errors import InputError, ParameterError
from ..image import check_image
from ..jit import for_thread

__all__ = ["N_PROFILES", "N_BINS", "SUB_BINS", "bristle_table", "texture_table",
           "stroke_texture_keys", "light_vectors", "light_planar", "paint_texture"]

N_PROFILES = 256
N_BINS = 64  # bristles per profile (a power of two: indices wrap with a mask)
SUB_BINS = 4  # table entries per bristle: the profile is interpolated once, here, not per pixel
AMBIENT = 0.3
_SALT = np.uint64(0x9E3779B97F4A7C15)


def bristle_table(seed: int) -> np.ndarray:
    """``(N_PROFILES, N_BINS)`` float32 bristle loads in [0, 1] for render *seed*.

    A load is ``0.75 + 0.25 z`` (clipped), ``z`` a bristle's *tone*: white noise blended with its
    neighbours (1-2-1, so a streak is about two bristles wide and never one aliased pixel
    column), high-passed (each bristle minus the mean of the nine around it: no broad light or
    dark band across the brush, which read as a tube's shading) and scaled to unit variance.
    Every row is zero-mean, so a stroke's streaks average to its own colour.
    """
    return _tones_and_loads(seed)[1]


def _tones_and_loads(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng([int(seed), 0xB1A5])
    z = rng.standard_normal((N_PROFILES, N_BINS))
    z = (np.roll(z, 1, axis=1) + 2.0 * z + np.roll(z, -1, axis=1)) / 4.0
    z -= sum(np.roll(z, k, axis=1) for k in range(-4, 5)) / 9.0
    z /= z.std(axis=1, keepdims=True)
    load = np.clip(0.75 + 0.25 * z, 0.0, 1.0)
    return z, np.ascontiguousarray(load, dtype=np.float32)


def texture_table(seed: int, strength: float, shade: float, ridge: float) -> np.ndarray:
    """A copy of :func:`_texture_table` (made once per argument set: every layer of a painting
    and every frame of a video use the same table, and making it costs about 3 ms)."""
    return _texture_table(int(seed), float(strength), float(shade), float(ridge)).copy()


@functools.lru_cache(maxsize=32)
def _texture_table(seed: int, strength: float, shade: float, ridge: float) -> np.ndarray:
    """``(N_PROFILES, N_BINS * SUB_BINS, 4)`` float32 per-entry factors for the rasterizer.

    For bristle tone ``z`` and load ``b`` (see :func:`bristle_table`; linearly interpolated at
    ``SUB_BINS`` points per bristle): opacity factor ``1 - strength g^2``, with the gap
    ``g = max(0, 1 - 2 b')`` of the load blended with its neighbours (1-2-1; only the driest
    bristles let the paint below show: on average ``strength`` times 1/300 of the coverage),
    tone factor ``1 + shade clip(z, -2.5, 2.5)`` (re-centred; the rasterizer moves the paint's colour by
    ``factor - 1`` times its headroom), ridge height ``ridge * b``, and dryness
    ``q = clip(-z / 2 - 1/4, 0, 1)``: the bristle runs out of paint ``q`` times the fray length
    before the stroke's tip.
    """
    z, load = _tones_and_loads(seed)
    t = np.arange(N_BINS * SUB_BINS) / SUB_BINS
    i0 = np.floor(t).astype(np.int64)
    fr = t - i0
    i1 = (i0 + 1) % N_BINS
    b = load[:, i0] * (1 - fr) + load[:, i1] * fr
    tone = z[:, i0] * (1 - fr) + z[:, i1] * fr
    # dry gaps from the load blended once more with its neighbours: a gap a single bristle wide
    # would alias into a dotted line on a curved stroke
    bs = (np.roll(b, SUB_BINS, axis=1) + 2.0 * b + np.roll(b, -SUB_BINS, axis=1)) / 4.0
    gap = np.maximum(0.0, 1.0 - 2.0 * bs)
    dryness = np.clip(-0.5 * tone - 0.25, 0.0, 1.0)
    tone = np.clip(tone, -2.5, 2.5)
    tone -= tone.mean(axis=1, keepdims=True)  # the clipping's bias: streaks average to the paint exactly
    out = np.stack([1 - strength * gap ** 2, 1 + shade * tone, ridge * b, dryness], axis=2)
    return np.ascontiguousarray(out, dtype=np.float32)


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64 finaliser on uint64 arrays (wrapping arithmetic)."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def stroke_texture_keys(ids: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Profile row ``(n,)`` int64 and offset into it ``(n,)`` float32 (in table entries, see
    :func:`texture_table`) of each stroke id."""
    with np.errstate(over="ignore"):
        h = _mix(np.asarray(ids, dtype=np.uint64) * _SALT + np.uint64(int(seed) & (2**64 - 1)))
    profile = (h % np.uint64(N_PROFILES)).astype(np.int64)
    offset = ((h >> np.uint64(16)) % np.uint64(N_BINS * SUB_BINS)).astype(np.float32)
    return profile, offset


def light_vectors(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit light direction L and Blinn half vector H (viewer on +z) in image axes.

    x points right, y down (image rows), z towards the viewer.  *azimuth* is in degrees
    counter-clockwise from the right as seen on screen (90: light from the top), *elevation*
    in degrees above the canvas.
    """
    az, el = math.radians(azimuth), math.radians(elevation)
    L = np.array([math.cos(el) * math.cos(az), -math.cos(el) * math.sin(az), math.sin(el)])
    Hv = L + np.array([0.0, 0.0, 1.0])
    return L, Hv / np.linalg.norm(Hv)


def paint_texture(image: np.ndarray, height: np.ndarray, *, height_scale: float = 1.0,
                  light_azimuth: float = 135.0, light_elevation: float = 45.0,
                  specular: float = 0.25, shininess: float = 12.0) -> np.ndarray:
    """Light a painting's colours with its paint height field (Hertzmann 2002's bump mapping).

    Parameters
    ----------
    image : numpy.ndarray
        Contract RGB image ``(H, W, 3)``: the unlit colours; not modified.
    height : numpy.ndarray
        ``(H, W)`` float height field (a stroke paints heights of about 0.4 to 1), e.g. from
        :func:`~brushwork.strokes.render.rasterize` with ``height=True``.
    height_scale : float
        Multiplies the height field's slopes (0 turns the relief off).
    light_azimuth, light_elevation : float
        Light direction in degrees (see :func:`light_vectors`).
    specular, shininess : float
        Strength (0..1) and Phong exponent of the highlights.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` float32 in [0, 1]; equal to *image* where the height field is flat.
    """
    img = check_image(image, gray=False)
    h = np.asarray(height)
    if h.shape != img.shape[:2] or h.dtype.kind != "f":
        raise InputError(f"height must be a float array of shape {img.shape[:2]}, "
                         f"got {h.dtype} {h.shape}")
    if not np.isfinite(h).all():
        raise InputError("height must be finite")
    for name, v, lo, hi in (("height_scale", height_scale, 0, 100), ("specular", specular, 0, 1),
                            ("shininess", shininess, 1, 1024), ("light_elevation", light_elevation, 1, 90)):
        if not lo <= v <= hi:
            raise ParameterError(f"{name} must be in [{lo}, {hi}], got {v!r}")
    rgb = np.ascontiguousarray(np.moveaxis(img, 2, 0))
    return light_planar(rgb, np.ascontiguousarray(h, dtype=np.float32), height_scale, light_azimuth,
                        light_elevation, specular, shininess)


def light_planar(rgb, height, height_scale, azimuth, elevation, specular, shininess) -> np.ndarray:
    """Bump-map planar ``(3, H, W)`` colours; the kernel call behind :func:`paint_texture`."""
    from . import _texture_kernels

    L, Hv = light_vectors(azimuth, elevation)
    f = np.float32
    lut = (np.linspace(0.0, 1.0, 2049) ** float(shininess)).astype(f)
    flat = lut[int(min(f(Hv[2]) * f(lut.size - 1) + f(0.5), lut.size - 1))]  # as the kernel indexes
    out = np.empty((rgb.shape[1], rgb.shape[2], 3), dtype=f)
    for_thread(_texture_kernels.light)(rgb, height, out, f(height_scale), f(L[0]), f(L[1]),
                                       f(L[2]), f(Hv[0]), f(Hv[1]), f(Hv[2]), f(AMBIENT),
                                       f(specular), lut, f(flat))
    return out
