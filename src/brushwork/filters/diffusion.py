"""PDE-based filters (Part III of the tutorial, "Shape-simplifying Image Abstraction"), technique
``diffusion``.

Four evolutions ``u_t = F(u)``, each solved with an explicit scheme, one numba kernel per step
(:mod:`brushwork.filters._diffusion_kernels`):

* **Perona-Malik** anisotropic diffusion (1990): ``u_t = div(g(|grad u|) grad u)``,
  ``g = exp(-(|grad u| / K)^2)`` or ``1 / (1 + (|grad u| / K)^2)``, with the paper's
  4-neighbour scheme ``u += lambda sum_{N,S,E,W} g(|d|) d`` (``d`` the difference to the
  neighbour, ``lambda <= 1/4``);
* **mean curvature flow** (Alvarez, Lions & Morel 1992): ``u_t = kappa |grad u| =
  (u_xx u_y^2 - 2 u_x u_y u_xy + u_yy u_x^2) / (u_x^2 + u_y^2)``: level lines move along
  their normal with speed equal to their curvature, so shapes round off and shrink;
* **shock filter** (Osher & Rudin 1990; Alvarez & Mazorra 1994):
  ``u_t = -sign(Laplacian(G_sigma * u)) |grad u|``: dilation in the influence zone of a
  maximum, erosion in that of a minimum, which turns blurred edges into steps;
* **constrained mean curvature flow** (Kang & Lee 2008): ``u_t = s kappa |grad u|`` with
  ``s = |n . grad u| / |grad u|``, ``n`` the normal of the edge tangent flow: the flow runs at
  full speed where the level line follows the smooth ETF and stops where it turns away from it
  (corners, junctions), so shapes simplify while corners stay.

The Kang & Lee abstraction loop that alternates CMCF and shock steps is technique
``shape-simplify`` (:mod:`brushwork.filters.shape_simplify`).
"""

from __future__ import annotations

from typing import Annotated, Literal, Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..errors import ParameterError
from ..fields.etf import EtfIterations, EtfRadius
from ..image import REC709, check_image
from ..jit import for_thread  # (Hertzmann's Perona-Malik prefilter may paint beside: registry)
from ..params import Params, param
from ..progress import report
from ..registry import register

__all__ = ["DiffusionParams", "diffusion", "perona_malik", "mean_curvature_flow",
           "constrained_mean_curvature_flow", "shock_filter", "etf_normal", "TimeStep",
           "DiffusionContrast", "ShockSigma", "Constraint"]


EPS = np.float32(1e-6)  # |grad u|^2 (intensity^2 per pixel^2) below which MCF becomes heat flow
MAX_DT_DIFFUSION = 0.25  # Perona-Malik's lambda <= 1/4; also the MCF/CMCF bound
MAX_DT_SHOCK = 0.5  # the shock step is a convex combination up to 1/sqrt(2); 0.5 keeps a margin
_TABLE_SIZE = 16384
_TABLE_REACH = 6.0  # exp(-(|d|/K)^2) is tabulated up to |d| = 6 K, then 0 (exp(-36) ~ 2e-16)

Method = Literal["perona-malik", "mean-curvature", "shock", "constrained-mean-curvature"]

# The PDE passes' parameters, declared once for ``diffusion``, ``shape-simplify`` and Hertzmann's
# Perona-Malik prefilter.  A technique whose flows allow less than the declared time step (all
# but the shock filter: 0.25) checks it in a model validator.
TimeStep = Annotated[float, param(0.25, "Time step of the explicit scheme (at most 0.25 for diffusion "
                                  "and curvature flow, 0.5 for the shock filter).", symbol="dt",
                                  gt=0.0, le=MAX_DT_SHOCK)]
DiffusionContrast = Annotated[float, param(0.05, "Perona-Malik edge threshold: colour differences (RMS over "
                                           "channels, intensity per pixel) well above K stop the "
                                           "diffusion.", symbol="K", ge=0.001, le=1.0)]
ShockSigma = Annotated[float, param(1.0, "Scale of the Gaussian before the shock filter's Laplacian, in "
                                    "pixels.", symbol="sigma", ge=0.3, le=10.0, unit="px")]
Constraint = Annotated[float, param(1.0, "Weight of the ETF constraint of the constrained mean curvature "
                                    "flow (0 makes it plain MCF).", symbol="r", ge=0.0, le=1.0)]


# ----------------------------------------------------------------------------- plumbing

def padded(img: np.ndarray) -> np.ndarray:
    """A contract image as planar ``(C, H + 2, W + 2)`` float32 with replicated borders."""
    from . import _diffusion_kernels as k

    h, w = img.shape[:2]
    inter = img.reshape(h, w, -1)
    out = np.empty((inter.shape[2], h + 2, w + 2), dtype=np.float32)
    for_thread(k.to_padded)(inter, out)
    return out


def refresh_border(buf: np.ndarray) -> None:
    """Copy the outermost interior pixels of a padded buffer into its border ring, in place."""
    buf[:, 0, :] = buf[:, 1, :]
    buf[:, -1, :] = buf[:, -2, :]
    buf[:, :, 0] = buf[:, :, 1]
    buf[:, :, -1] = buf[:, :, -2]


def unpadded(buf: np.ndarray, gray: bool) -> np.ndarray:
    """Back to the contract layout, clipped to [0, 1] (explicit MCF may overshoot by rounding)."""
    from . import _diffusion_kernels as k

    nc, hp, wp = buf.shape
    out = np.empty((hp - 2, wp - 2, nc), dtype=np.float32)
    for_thread(k.from_padded)(buf, out)
    return out[..., 0] if gray else out


def guide_of(buf: np.ndarray) -> np.ndarray:
    """The gray guide of a padded buffer: the channel itself, or the Rec. 709 luma of RGB."""
    if buf.shape[0] == 1:
        return buf[0]
    r, g, b = (np.float32(v) for v in REC709)
    out = buf[0] * r
    out += buf[1] * g
    out += buf[2] * b
    return out


def _check_steps(iterations, time_step, max_dt: float) -> tuple[int, np.float32]:
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise ParameterError(f"iterations must be an integer >= 0, got {iterations!r}")
    if not (isinstance(time_step, (int, float, np.floating)) and 0.0 < time_step <= max_dt):
        raise ParameterError(f"time_step must be in (0, {max_dt:g}], got {time_step!r}")
    return int(iterations), np.float32(time_step)


def _ticker(label: str, total: int):
    def tick(done: int) -> None:
        report(done, total, label)
    return tick


# ----------------------------------------------------------------------------- the flows

def run_perona_malik(buf, iterations: int, dt, contrast: float, conductance: str, tick,
                     scratch=None) -> np.ndarray:
    """*iterations* Perona-Malik steps on a padded buffer.

    Like every ``run_*`` function it overwrites *buf* and *scratch* (a second buffer of the same
    shape, allocated when None) and returns whichever of the two holds the result.
    """
    from . import _diffusion_kernels as k

    d2_max = (_TABLE_REACH * contrast) ** 2
    scale = (_TABLE_SIZE - 1) / d2_max
    d2 = (np.arange(_TABLE_SIZE, dtype=np.float64) + 0.5) / scale  # bin centres: unbiased lookup
    table = np.exp(-d2 / contrast ** 2).astype(np.float32)
    table[0], table[-1] = 1.0, 0.0
    inv_k2 = np.float32(1.0 / contrast ** 2)
    other = np.empty_like(buf) if scratch is None else scratch
    for i in range(iterations):
        for_thread(k.perona_malik_step)(buf, other, dt, table, np.float32(scale), inv_k2, conductance == "rational")
        refresh_border(other)
        buf, other = other, buf
        tick(i + 1)
    return buf


def run_curvature(buf, iterations: int, dt, normal, weight: float, tick, scratch=None) -> np.ndarray:
    """*iterations* (constrained) MCF steps; *normal* is ``(nx, ny)`` or None (plain MCF)."""
    from . import _diffusion_kernels as k

    if normal is None or weight <= 0.0:
        dummy = np.zeros((buf.shape[1] - 2, 1), dtype=np.float32)
        nx = ny = dummy
        weight = 0.0
    else:
        nx, ny = normal
    other = np.empty_like(buf) if scratch is None else scratch
    for i in range(iterations):
        k.curvature_step(buf, other, dt, EPS, nx, ny, np.float32(weight))
        refresh_border(other)
        buf, other = other, buf
        tick(i + 1)
    return buf


def smoothed_laplacian(guide: np.ndarray, sigma: float) -> np.ndarray:
    """``Laplacian(G_sigma * guide)`` (5-point stencil) of a padded guide's interior."""
    import cv2

    from ..fields.blur import gaussian_blur

    blurred = gaussian_blur(np.ascontiguousarray(guide[1:-1, 1:-1]), sigma)
    return cv2.Laplacian(blurred, cv2.CV_32F, ksize=1, borderType=cv2.BORDER_REPLICATE)


def laplacian_noise(lap: np.ndarray) -> float:
    """Robust noise level of a smoothed Laplacian: ``1.4826 median |lap - median(lap)|``.

    Flat regions dominate a photo, so this measures the Laplacian of its noise and fine
    texture; edges, a few per cent of the pixels, leave the median alone.
    """
    med = np.median(lap)
    return float(1.4826 * np.median(np.abs(lap - med)))


def run_shock(buf, iterations: int, dt, sigma: float, tick, show: bool = True,
              scratch=None, softness: float = 0.0) -> np.ndarray:
    """*iterations* shock-filter steps; the sign is re-evaluated on the current image each step.

    With *softness* ``kappa > 0`` the sign is soft, with a dead zone: the speed is
    ``clip(|L| / lambda - 1, 0, 1)`` with ``lambda = kappa`` times the robust noise level of the
    input's smoothed Laplacian ``L`` (:func:`laplacian_noise`, measured once, before the first
    step): where the Laplacian is within noise nothing moves, from ``2 lambda`` on the full
    step is taken.
    """
    from . import _diffusion_kernels as k

    other = np.empty_like(buf) if scratch is None else scratch
    inv_soft = np.float32(0.0)
    for i in range(iterations):
        guide = guide_of(buf)
        lap = smoothed_laplacian(guide, sigma)
        if i == 0 and softness > 0.0:
            lam = softness * laplacian_noise(lap)
            inv_soft = np.float32(1.0 / lam) if lam > 0.0 else np.float32(0.0)
        if i == 0 and show and debug.enabled():
            debug.view("shock-laplacian", lap, "signed")
            debug.view("shock-direction", -np.sign(lap), "signed")  # white dilates, black erodes
        k.shock_step(buf, guide, lap, other, dt, inv_soft)
        refresh_border(other)
        buf, other = other, buf
        tick(i + 1)
    return buf


def etf_normal(image: np.ndarray, *, radius: int = 5, iterations: int = 2,
               show: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals ``(nx, ny)`` of the edge tangent flow of *image* (the tangent turned by 90°)."""
    from ..fields import edge_tangent_flow

    etf = edge_tangent_flow(image, radius=radius, iterations=iterations, separable=True)
    if show:
        debug.view("edge-tangent-flow", etf.tangent, "flow")
    return (np.ascontiguousarray(-etf.tangent[..., 1]), np.ascontiguousarray(etf.tangent[..., 0]))


# ----------------------------------------------------------------------------- public helpers

def perona_malik(image, *, iterations: int = 20, time_step: float = 0.25, contrast: float = 0.05,
                 conductance: str = "exponential") -> np.ndarray:
    """Perona-Malik diffusion of a contract image (see the module docstring); same layout out."""
    img = check_image(image)
    n, dt = _check_steps(iterations, time_step, MAX_DT_DIFFUSION)
    if not 0.0 < contrast <= 10.0:
        raise ParameterError(f"contrast K must be in (0, 10], got {contrast!r}")
    if conductance not in ("exponential", "rational"):
        raise ParameterError(f"conductance must be 'exponential' or 'rational', got {conductance!r}")
    buf = run_perona_malik(padded(img), n, dt, float(contrast), conductance, _ticker("perona-malik", n))
    return unpadded(buf, img.ndim == 2)


def mean_curvature_flow(image, *, iterations: int = 20, time_step: float = 0.25) -> np.ndarray:
    """Mean curvature flow of each channel of a contract image; same layout out."""
    img = check_image(image)
    n, dt = _check_steps(iterations, time_step, MAX_DT_DIFFUSION)
    buf = run_curvature(padded(img), n, dt, None, 0.0, _ticker("mean curvature flow", n))
    return unpadded(buf, img.ndim == 2)


def constrained_mean_curvature_flow(image, *, iterations: int = 20, time_step: float = 0.25,
                                    constraint: float = 1.0, normal=None, etf_radius: int = 5,
                                    etf_iterations: int = 2) -> np.ndarray:
    """Kang & Lee's constrained MCF; the ETF normal is computed from *image* unless given."""
    img = check_image(image)
    n, dt = _check_steps(iterations, time_step, MAX_DT_DIFFUSION)
    if not 0.0 <= constraint <= 1.0:
        raise ParameterError(f"constraint must be in [0, 1], got {constraint!r}")
    if normal is None:
        normal = etf_normal(img, radius=etf_radius, iterations=etf_iterations)
    buf = run_curvature(padded(img), n, dt, normal, float(constraint),
                        _ticker("constrained mean curvature flow", n))
    return unpadded(buf, img.ndim == 2)


def shock_filter(image, *, iterations: int = 10, time_step: float = 0.5, sigma: float = 1.0,
                 softness: float = 0.0) -> np.ndarray:
    """Osher-Rudin shock filter with the sign of the smoothed Laplacian; same layout out.

    *softness* is the noise floor ``kappa`` of :func:`run_shock`; the default 0 is Osher &
    Rudin's hard sign (the technique ``diffusion`` defaults to 1.5).
    """
    img = check_image(image)
    n, dt = _check_steps(iterations, time_step, MAX_DT_SHOCK)
    if not 0.0 < sigma <= 20.0:
        raise ParameterError(f"sigma must be in (0, 20], got {sigma!r}")
    if not 0.0 <= softness <= 20.0:
        raise ParameterError(f"softness must be in [0, 20], got {softness!r}")
    buf = run_shock(padded(img), n, dt, float(sigma), _ticker("shock filter", n), softness=float(softness))
    return unpadded(buf, img.ndim == 2)


# ----------------------------------------------------------------------------- the technique

class DiffusionParams(Params):
    """Parameters of the PDE filters (defaults: Perona-Malik, 20 steps of the stable maximum)."""

    method: Method = param("perona-malik", "Which evolution to run.")
    iterations: int = param(20, "Number of explicit time steps.", symbol="n", ge=1, le=2000)
    time_step: TimeStep
    diffusion_contrast: DiffusionContrast  # Perona-Malik
    conductance: Literal["exponential", "rational"] = param(
        "exponential", "Perona-Malik conductance: exp(-(|grad I|/K)^2) or 1/(1 + (|grad I|/K)^2).",
        symbol="g")
    shock_sigma: ShockSigma
    shock_softness: float = param(1.5, "Noise floor of the shock filter, in multiples of the robust noise "
                                  "level of its smoothed Laplacian: weaker curvature (noise) is left "
                                  "alone instead of sharpened into crackle, twice as strong moves at "
                                  "full speed; 0 is Osher & Rudin's hard sign.",
                                  symbol="kappa", ge=0.0, le=20.0)
    constraint: Constraint  # constrained MCF
    etf_radius: EtfRadius
    etf_iterations: EtfIterations = 2

    @model_validator(mode="after")
    def _stable(self) -> Self:
        if self.method != "shock" and self.time_step > MAX_DT_DIFFUSION:
            raise ValueError(f"time_step (dt = {self.time_step:g}) must be at most {MAX_DT_DIFFUSION:g} "
                             f"for {self.method} (explicit scheme stability); only shock allows up to "
                             f"{MAX_DT_SHOCK:g}")
        return self


@register("diffusion", params=DiffusionParams, kind="image",
          references=["perona1990", "alvarez1992", "osher1990", "alvarez1994", "kang2008", "kang2007"])
def diffusion(image: np.ndarray, params: DiffusionParams | None = None, /, **overrides) -> np.ndarray:
    """PDE filters: Perona-Malik diffusion, mean curvature flow, shock filter, constrained MCF.

    Notes
    -----
    All schemes are explicit with replicated borders (zero flux).  Colour is handled so that
    edges stay aligned across channels:

    * Perona-Malik diffuses R, G and B with one conductance per neighbour pair, computed from
      the RMS over channels of the colour difference (so a gray image and its RGB copy give
      the same result).  For ``lambda <= 1/4`` the update is a convex combination of the pixel
      and its neighbours: no new extrema (discrete maximum principle).  The exponential
      conductance is read from a 16384-entry table (numba's ``exp`` is scalar).
    * Mean curvature flow evolves each channel with central differences, as Kang & Lee's
      implementation does.  The curvature term is regularised as
      ``(N + eps/2 Laplacian) / (|grad u|^2 + eps)``, ``eps = 1e-6``: the curvature where the
      gradient is meaningful, half the Laplacian at critical points where it is undefined (so
      an isolated dot still shrinks).  Explicit steps are limited to ``dt <= 0.25``.
    * The shock filter uses Osher & Rudin's minmod gradient; on colour, the sign and the
      upwind neighbours come from the Rec. 709 luma and all channels move towards the same
      neighbours (gray in: exactly the minmod scheme).  The sign is re-evaluated every step.
      Deviation: the sign is soft, with a noise floor (``shock_softness``, ``kappa``): the step
      is scaled by ``clip(|L| / lambda - 1, 0, 1)``, ``L`` the smoothed Laplacian and
      ``lambda = kappa`` times its robust noise level in the input (1.4826 times the median
      absolute deviation, measured once).  With the hard sign (``kappa = 0``, Osher & Rudin)
      every noise blob of a flat region becomes a sharp cell: JPEG noise turned into crackle
      (on grey 40/255 noise of 8/255, blurred 2 px, JPEG q75: high-frequency energy 2.4 times
      the input's); with ``kappa = 1.5`` it stays at about the input's while a blurred edge is
      still made a step.  This is in the spirit of the regularised shock filters (Alvarez &
      Mazorra 1994 smooth the sign's argument; Gilboa, Sochen & Zeevi 2002 soften the sign).
    * Constrained MCF computes the edge tangent flow (Kang et al. 2007, separable passes) of
      the input's luma once; the speed factor is ``(1 - r) + r |n . grad u| / |grad u|`` per
      channel, ``n`` the ETF normal.  The tutorial prints ``s = |t . grad I|`` with ``t`` the
      ETF; Kang & Lee's implementation turns the flow vector by 90 degrees and normalises the
      gradient before the dot product, and that is followed here: read literally, with ``t``
      the tangent, ``s`` would vanish on every boundary that follows the flow, so circles would
      not shrink and nothing would be simplified.  Measured (tests): from t = 10 to t = 40
      the tip of a thin spike (20 degree wedge) does not move under CMCF and recedes by 12
      pixels under MCF.  The protection grows with the corner's sharpness, since the level
      line turns against the smoothed flow the harder the more acute the corner; at t = 40
      the share of the first 12 columns of a corner still inside the shape is, MCF against
      CMCF, 0 against 18 % at 40 degrees, 9 against 27 % at 60 degrees and 48 against 55 %
      at a right angle, which therefore only rounds off somewhat slower (the ETF itself
      bends around it).
      ``shape-simplify`` re-estimates the flow every round.

    Debug views: the initial conductance (Perona-Malik), the smoothed Laplacian and its sign
    (shock), the edge tangent flow (constrained MCF).
    """
    p = DiffusionParams.from_call(params, overrides)
    img = check_image(image)
    buf = padded(img)
    dt = np.float32(p.time_step)
    tick = _ticker(p.method, p.iterations)
    if p.method == "perona-malik":
        if debug.enabled():  # conductance towards the right-hand neighbour, before the first step
            d = np.diff(buf[:, 1:-1, 1:], axis=2)
            q = np.mean(d * d, axis=0) / p.diffusion_contrast ** 2
            debug.view("conductance", np.exp(-q) if p.conductance == "exponential" else 1 / (1 + q), "unit")
        buf = run_perona_malik(buf, p.iterations, dt, p.diffusion_contrast, p.conductance, tick)
    elif p.method == "mean-curvature":
        buf = run_curvature(buf, p.iterations, dt, None, 0.0, tick)
    elif p.method == "constrained-mean-curvature":
        normal = etf_normal(img, radius=p.etf_radius, iterations=p.etf_iterations)
        buf = run_curvature(buf, p.iterations, dt, normal, p.constraint, tick)
    else:
        buf = run_shock(buf, p.iterations, dt, p.shock_sigma, tick, softness=p.shock_softness)
    return unpadded(buf, img.ndim == 2)
