"""Shape-simplifying image abstraction (Kang & Lee, Pacific Graphics 2008), technique
``shape-simplify``.

The tutorial's Algorithms 1 and 2::

    loop m times
        t <- edge tangent flow of I          (Algorithm 2 only)
        for 1 to k: I <- ConstrainedMeanCurvatureFlow(I, t)   (Algorithm 1: MeanCurvatureFlow(I))
        I <- ShockFiltering(I)

Mean curvature flow rounds and shrinks every level line at the speed of its curvature, so small
and thin shapes vanish and wiggly boundaries straighten; the constraint ``s = |n . grad I| /
|grad I|`` (``n`` the ETF normal) slows the flow where a level line turns away from the smooth
flow field, which protects the tips of elongated, flow-aligned features and slows the rounding
of corners.  Because MCF also blurs edges a little, each round ends with a few shock-filter
steps that turn them back into steps; the result is flat shapes with clean, simplified
boundaries.  The filters themselves are in :mod:`brushwork.filters.diffusion`.
"""

from __future__ import annotations

from typing import Literal, Self

import numpy as np
from pydantic import model_validator

from .. import debug
from ..fields.etf import EtfIterations, EtfRadius
from ..image import check_image
from ..params import Params, param
from ..progress import report
from ..registry import register
from .diffusion import (MAX_DT_DIFFUSION, MAX_DT_SHOCK, Constraint, ShockSigma, TimeStep, etf_normal,
                        guide_of, padded, run_curvature, run_shock, unpadded)

__all__ = ["ShapeSimplifyParams", "shape_simplify"]

SHOCK_TIME_STEP = np.float32(MAX_DT_SHOCK)  # two shock steps move an edge by at most one pixel


class ShapeSimplifyParams(Params):
    """Parameters of Kang & Lee's abstraction loop (defaults: 10 time units of curvature flow)."""

    flow: Literal["constrained", "mean-curvature"] = param(
        "constrained", "Curvature flow of each round: constrained by the ETF (Algorithm 2) or plain MCF "
        "(Algorithm 1).")
    rounds: int = param(4, "Rounds of (curvature flow, shock filter).", symbol="m", ge=1, le=100)
    iterations: int = param(10, "Curvature-flow time steps per round.", symbol="k", ge=1, le=500)
    time_step: TimeStep  # of the curvature flow: at most 0.25, checked below
    constraint: Constraint
    etf_radius: EtfRadius
    etf_iterations: EtfIterations = 2
    shock_sigma: ShockSigma
    shock_iterations: int = param(2, "Shock-filter steps per round (time step 0.5 each; 0 disables it).",
                                  ge=0, le=20)

    @model_validator(mode="after")
    def _stable(self) -> Self:
        if self.time_step > MAX_DT_DIFFUSION:  # the shared declaration allows the shock filter's 0.5
            raise ValueError(f"time_step (dt = {self.time_step:g}) must be at most {MAX_DT_DIFFUSION:g} "
                             "for the curvature flow (explicit scheme stability)")
        return self


@register("shape-simplify", params=ShapeSimplifyParams, kind="image",
          references=["kang2008", "alvarez1992", "osher1990", "kang2007"])
def shape_simplify(image: np.ndarray, params: ShapeSimplifyParams | None = None, /,
                   **overrides) -> np.ndarray:
    """Shape and colour simplification by (constrained) mean curvature flow and shock filtering.

    Notes
    -----
    * Colour: the curvature flow runs on each sRGB channel, the constraint uses each channel's
      own gradient, and the ETF comes from the luma, as in Kang & Lee's implementation; the
      shock filter takes its sign and upwind neighbours from the luma and moves all channels
      alike (see ``diffusion``).
    * The flow field is re-estimated at the start of every round, not before every CMCF step
      as the tutorial's Algorithm 2 prints it: within a round of ``k`` small steps it hardly
      changes, and Kang & Lee's implementation does the same.  The field is the edge tangent
      flow of Kang et al. (2007) (:func:`brushwork.fields.edge_tangent_flow`) of the luma.
    * Kang & Lee's discretisation takes second derivatives as central differences of central
      differences (a stencil of spacing 2), which is stable for one time unit per step; this
      one uses the compact 3x3 stencil (no odd-even decoupling) with ``dt <= 0.25``, so
      their "20 iterations" correspond to ``rounds * iterations * time_step = 20`` here.
    * The shock step is Osher & Rudin's minmod scheme with ``dt = 0.5`` (Kang & Lee use one
      pixel of morphological dilation/erosion selected by the sign of a DoG).

    Debug views (first round): the edge tangent flow, the constraint speed of the luma, the
    image after the curvature flow, the shock filter's smoothed Laplacian and its sign.
    """
    p = ShapeSimplifyParams.from_call(params, overrides)
    img = check_image(image)
    gray = img.ndim == 2
    buf = padded(img)
    spare = np.empty_like(buf)  # the second time-stepping buffer, reused by every round
    dt = np.float32(p.time_step)
    per_round = p.iterations + p.shock_iterations
    total = p.rounds * per_round
    for rnd in range(p.rounds):
        first = rnd == 0
        base = rnd * per_round

        def tick(done: int, base=base) -> None:
            report(base + done, total, "shape-simplify")

        normal = None
        if p.flow == "constrained" and p.constraint > 0.0:
            current = img if first else unpadded(buf, gray)
            normal = etf_normal(current, radius=p.etf_radius, iterations=p.etf_iterations, show=first)
            if first and debug.enabled():
                gy, gx = np.gradient(guide_of(buf)[1:-1, 1:-1])
                s = np.abs(normal[0] * gx + normal[1] * gy) / np.sqrt(gx * gx + gy * gy + 1e-6)
                debug.view("constraint-speed", s, "unit")
        out = run_curvature(buf, p.iterations, dt, normal, p.constraint, tick, scratch=spare)
        buf, spare = out, (spare if out is buf else buf)
        if first and debug.enabled():
            debug.view("after-curvature-flow", unpadded(buf, gray))
        if p.shock_iterations:
            out = run_shock(buf, p.shock_iterations, SHOCK_TIME_STEP, p.shock_sigma,
                            lambda done: tick(p.iterations + done), show=first, scratch=spare)
            buf, spare = out, (spare if out is buf else buf)
    return unpadded(buf, gray)
