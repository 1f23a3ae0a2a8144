"""Part I of the tutorial: stroke-based rendering.

The stroke model every painter shares, and what turns it into pictures and vector files:

* :class:`StrokeSet` (:mod:`.model`): ragged control points, radius, colour, opacity, order and
  id as parallel arrays, with exact JSON save/load;
* :func:`bezier_segments`, :func:`sample_curves` (:mod:`.curves`): polyline, centripetal
  Catmull-Rom and cubic B-spline strokes, as Bezier segments and as polylines;
* :func:`render_strokes`, :func:`rasterize`, :class:`RenderParams` (:mod:`.render`): the numba
  rasterizer (anti-aliased, round caps, ordered "over" compositing, bristle texture);
* :func:`paint_texture` (:mod:`.texture`): Hertzmann's Fast Paint Texture bump mapping;
* :func:`to_svg`, :func:`svg_text` (:mod:`.svg`): SVG export with a pen-plotter mode.

The painters (Haeberli, Litwinowicz, moments, Hertzmann 1998, relaxation, pen and ink) are
modules of this package too; each registers its technique.  Importing this package is cheap:
numba kernels load on the first render.
"""

from .curves import CURVES, bezier_segments, sample_curves, stroke_lengths
from .model import StrokeSet
from .render import Raster, RenderParams, rasterize, render_strokes
from .svg import svg_text, to_svg
from .texture import paint_texture

__all__ = [
    "CURVES",
    "StrokeSet",
    "bezier_segments",
    "sample_curves",
    "stroke_lengths",
    "RenderParams",
    "Raster",
    "rasterize",
    "render_strokes",
    "paint_texture",
    "svg_text",
    "to_svg",
]
