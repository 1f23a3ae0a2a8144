"""Brush texture (bristle streaks) and Fast Paint Texture (Hertzmann 2002).

**Bristles.**  A flat-coloured stroke reads as a digital blob; a real brush leaves streaks along
its path where bristles carried more or less paint.  Each stroke gets a 1-D *bristle profile*
across its width: one of :data:`N_PROFILES` random profiles of :data:`N_BINS` bristles
(:func:`bristle_table`), drawn once per render seed, picked and offset by a hash of the stroke's
``id``.  The profile value ``b`` in [0, 1] at a pixel's signed distance from the stroke's centre
line thins the paint (opacity times ``1 - strength (1 - b)^2``) and shades its colour (lighter and
darker streaks, :func:`texture_table`).
Because ``u`` is the signed distance to the curve, the streaks follow the stroke and curl round
its caps like the tip of a round brush.  The profile depends only on the render seed and the
stroke id, so editing, reordering or re-rendering a StrokeSet keeps each stroke's look.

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
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError, ParameterError
from ..image import check_image

__all__ = ["N_PROFILES", "N_BINS", "SUB_BINS", "bristle_table", "texture_table",
           "stroke_texture_keys", "light_vectors", "light_planar", "paint_texture"]

N_PROFILES = 256
N_BINS = 64  # bristles per profile (a power of two: indices wrap with a mask)
SUB_BINS = 4  # table entries per bristle: the profile is interpolated once, here, not per pixel
AMBIENT = 0.3
_SALT = np.uint64(0x9E3779B97F4A7C15)


def bristle_table(seed: int) -> np.ndarray:
    """``(N_PROFILES, N_BINS)`` float32 bristle profiles in [0, 1] for render *seed*.

    Most bristles of a loaded brush carry their full share of paint and a few carry little:
    each bristle's load is ``1 - 0.9 v^2`` (``v`` uniform), so that thin streaks stand out of
    full paint, times a gentle variation across the brush (a random sinusoid, +-15 %), and
    neighbouring bristles are blended a little (1-6-1) so that a streak is never a single
    aliased pixel column.
    """
    rng = np.random.default_rng([int(seed), 0xB1A5])
    load = 1.0 - 0.9 * rng.random((N_PROFILES, N_BINS)) ** 2
    phase = rng.uniform(0, 2 * np.pi, (N_PROFILES, 1))
    waves = rng.integers(1, 4, (N_PROFILES, 1))
    load *= 0.85 + 0.15 * np.cos(2 * np.pi * waves * np.arange(N_BINS) / N_BINS + phase)
    load = (np.roll(load, 1, axis=1) + 6.0 * load + np.roll(load, -1, axis=1)) / 8.0
    return np.ascontiguousarray(np.clip(load, 0.0, 1.0), dtype=np.float32)


def texture_table(seed: int, strength: float, shade: float, ridge: float) -> np.ndarray:
    """``(N_PROFILES, N_BINS * SUB_BINS, 3)`` float32 per-entry factors for the rasterizer.

    For bristle value ``b`` (the profile linearly interpolated at ``SUB_BINS`` points per
    bristle): opacity factor ``1 - strength (1 - b)^2`` (full bristles opaque, the thin ones
    thin), colour factor ``1 + shade (b - mean) / s``
    (``s`` the profiles' standard deviation: lighter and darker streaks around the paint's colour)
    and ridge height ``ridge * b``.
    """
    prof = bristle_table(seed).astype(np.float64)
    t = np.arange(N_BINS * SUB_BINS) / SUB_BINS
    i0 = np.floor(t).astype(np.int64)
    fr = t - i0
    b = prof[:, i0] * (1 - fr) + prof[:, (i0 + 1) % N_BINS] * fr
    tone = (b - b.mean()) / max(float(b.std()), 1e-6)
    out = np.stack([1 - strength * (1 - b) ** 2, 1 + shade * np.clip(tone, -2.5, 2.5), ridge * b], axis=2)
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
    _texture_kernels.light(rgb, height, out, f(height_scale), f(L[0]), f(L[1]), f(L[2]), f(Hv[0]),
                           f(Hv[1]), f(Hv[2]), f(AMBIENT), f(specular), lut, f(flat))
    return out
