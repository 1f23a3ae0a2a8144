"""Bristle tables and Fast Paint Texture lighting (Hertzmann 2002)."""

import numpy as np
import pytest

from brushwork.errors import InputError, ParameterError
from brushwork.image import luma
from brushwork.strokes import StrokeSet, paint_texture, rasterize, render_strokes
from brushwork.strokes.texture import (N_BINS, N_PROFILES, SUB_BINS, bristle_table, light_vectors,
                                       stroke_texture_keys, texture_table)


def _ridge():
    """One wide horizontal stroke (centre row 30) on a grey canvas, with its height field."""
    s = StrokeSet.from_lists([[(10, 30), (70, 30)]], 10.0, (0.5, 0.5, 0.5), shape=(60, 80), curve="polyline")
    return rasterize(s, canvas=0.5, height=True, brush_texture=False)


def test_flat_height_field_leaves_the_colours_alone(astronaut):
    out = paint_texture(astronaut, np.full(astronaut.shape[:2], 0.7, np.float32), height_scale=3.0,
                        specular=0.8, light_azimuth=20.0, light_elevation=30.0)
    np.testing.assert_allclose(out, astronaut, atol=2e-6)


@pytest.mark.parametrize("azimuth, lit", [(90.0, "top"), (270.0, "bottom")])
def test_a_stroke_is_lit_on_the_side_facing_the_light(azimuth, lit):
    r = _ridge()
    out = luma(paint_texture(r.image, r.height, light_azimuth=azimuth, specular=0.0))
    top, bottom = out[19:24, 20:60].mean(), out[36:41, 20:60].mean()  # the stroke's upper and lower rims
    assert (top > bottom + 0.03) if lit == "top" else (bottom > top + 0.03)
    np.testing.assert_allclose(out[30, 20:60], 0.5, atol=1e-4)  # the flat top is not shaded


def test_specular_only_adds_highlights():
    r = _ridge()
    matte = paint_texture(r.image, r.height, specular=0.0, light_azimuth=90.0)
    shiny = paint_texture(r.image, r.height, specular=0.8, light_azimuth=90.0)
    assert (shiny >= matte - 1e-6).all() and (shiny - matte).max() > 0.1


def test_no_relief_without_height_scale():
    r = _ridge()
    np.testing.assert_allclose(paint_texture(r.image, r.height, height_scale=0.0), r.image, atol=2e-6)


def test_render_with_paint_texture_is_raster_then_lighting():
    rng = np.random.default_rng(0)
    s = StrokeSet.from_lists([rng.uniform(0, 40, (4, 2)) for _ in range(20)], 3, rng.random((20, 3)),
                             shape=(40, 40))
    kw = dict(height_scale=2.0, light_azimuth=45.0, light_elevation=60.0, specular=0.3, shininess=20.0)
    r = rasterize(s, seed=2, height=True)
    np.testing.assert_allclose(render_strokes(s, seed=2, paint_texture=True, **kw),
                               paint_texture(r.image, r.height, **kw), atol=1e-6)
    assert r.height.max() > 0.5 and r.height.min() == 0


def test_light_vectors():
    L, H = light_vectors(0.0, 45.0)
    np.testing.assert_allclose(L, [np.sqrt(0.5), 0, np.sqrt(0.5)], atol=1e-12)
    L, H = light_vectors(90.0, 30.0)  # from the top of the picture: -y in image rows
    assert L[1] < 0 and abs(L[0]) < 1e-12
    assert np.linalg.norm(H) == pytest.approx(1.0) and H[2] > L[2]


def test_bristle_tables():
    a, b = bristle_table(1), bristle_table(2)
    assert a.shape == (N_PROFILES, N_BINS) and a.dtype == np.float32
    assert 0 <= a.min() and a.max() <= 1 and a.std() > 0.1
    np.testing.assert_array_equal(a, bristle_table(1))
    assert not np.array_equal(a, b)
    t = texture_table(1, strength=0.6, shade=0.1, ridge=0.5)
    assert t.shape == (N_PROFILES, N_BINS * SUB_BINS, 4)
    np.testing.assert_allclose(t[:, ::SUB_BINS, 2], 0.5 * a, atol=1e-6)  # interpolated between bristles
    assert 0.4 - 1e-6 <= t[..., 0].min() and t[..., 0].max() <= 1 + 1e-6
    assert 0.75 - 5e-3 <= t[..., 1].min() and t[..., 1].max() <= 1.25 + 5e-3  # clipped tones, re-centred
    np.testing.assert_allclose(t[..., 1].mean(axis=1), 1.0, atol=1e-5)  # streaks average to the paint
    assert 0 <= t[..., 3].min() and t[..., 3].max() <= 1 and (t[..., 3] > 0).mean() > 0.1  # dryness


def test_texture_keys_are_a_function_of_id_and_seed():
    p, o = stroke_texture_keys(np.arange(1000), 3)
    assert p.min() >= 0 and p.max() < N_PROFILES and len(np.unique(p)) > 200
    assert o.min() >= 0 and o.max() < N_BINS * SUB_BINS
    p2, _ = stroke_texture_keys(np.arange(1000), 4)
    assert not np.array_equal(p, p2)
    np.testing.assert_array_equal(stroke_texture_keys(np.array([17]), 3)[0], p[17:18])


def test_bad_lighting_arguments(astronaut):
    h = np.zeros(astronaut.shape[:2], np.float32)
    with pytest.raises(InputError, match="height must be a float array of shape"):
        paint_texture(astronaut, h[:10])
    with pytest.raises(InputError, match="height must be finite"):
        paint_texture(astronaut, np.full_like(h, np.nan))
    with pytest.raises(ParameterError, match="shininess"):
        paint_texture(astronaut, h, shininess=0.0)
    with pytest.raises(InputError, match=r"image has shape \(96, 96\); expected \(H, W, 3\)"):
        paint_texture(astronaut[..., 0], h)  # colours are RGB
