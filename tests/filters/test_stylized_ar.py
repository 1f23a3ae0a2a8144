"""Fischer et al. 2005 stylized AR, and the `quantize` technique."""

import numpy as np
import pytest

import brushwork
from brushwork import ParameterError
from brushwork.filters.quantize import QuantizationParams, quantize
from brushwork.filters.stylized_ar import stylized_ar
from brushwork.image import rgb_to_lab


def test_constant_image_stays_constant_and_gets_no_edges():
    img = np.full((40, 40, 3), (0.6, 0.3, 0.2), np.float32)
    out = stylized_ar(img)
    np.testing.assert_allclose(out, img, atol=2e-3)
    assert not (out.max(axis=2) < 0.05).any()  # no (black) edge pixel anywhere


def test_edges_are_black_lines_along_a_step(step_edge):
    rgb = np.repeat(step_edge[..., None], 3, axis=2)
    out = stylized_ar(rgb, edge_width=3)
    black = out.max(axis=2) == 0
    cols = np.where(black.any(axis=0))[0]
    assert cols.size and np.all(np.abs(cols - 31.5) <= 3)
    assert black[:, 31:33].mean() > 0.9  # a continuous line down the edge
    assert not black[:, :26].any() and not black[:, 38:].any()


def test_edge_width_thickens_lines(astronaut):
    thin = (stylized_ar(astronaut, edge_width=1).max(axis=2) == 0).mean()
    thick = (stylized_ar(astronaut, edge_width=4).max(axis=2) == 0).mean()
    assert thick > 1.5 * thin > 0


def test_colour_is_simplified_but_step_kept(noisy_step_edge):
    out = stylized_ar(noisy_step_edge, edges=False, levels=1)
    L_in, L_out = rgb_to_lab(noisy_step_edge)[..., 0], rgb_to_lab(out)[..., 0]
    assert L_out[:, 4:24].std() < 0.5 * L_in[:, 4:24].std()
    assert L_out[:, 40:60].mean() - L_out[:, 4:24].mean() > 0.9 * (L_in[:, 40:60].mean() - L_in[:, 4:24].mean())


def test_more_pyramid_levels_simplify_more(coffee):
    tv = [np.abs(np.diff(stylized_ar(coffee, edges=False, levels=n), axis=1)).mean() for n in (0, 1, 2)]
    assert tv[0] > tv[1] > tv[2]


def test_thresholds_validated():
    with pytest.raises(ParameterError, match="edge_low"):
        stylized_ar(np.zeros((8, 8), np.float32), edge_low=0.5, edge_high=0.2)


def test_quantize_technique_keeps_chroma_and_bands_lightness(chelsea):
    out = quantize(chelsea, bins=5, sharpness_min=40, sharpness_max=40)
    lab_in, lab_out = rgb_to_lab(chelsea), rgb_to_lab(out)
    centres = (np.arange(5) + 0.5) * 20
    near = np.min(np.abs(lab_out[..., 0][..., None] - centres), axis=-1)
    assert (near < 1.5).mean() > 0.9
    # chroma is carried over (up to gamut clipping)
    assert np.median(np.abs(lab_out[..., 1:] - lab_in[..., 1:])) < 2.0


def test_quantization_fields_are_declared_once():
    from brushwork.filters.abstraction import AbstractionParams

    assert issubclass(AbstractionParams, QuantizationParams)  # inherited, not copied
    own = AbstractionParams.__dict__.get("__annotations__", {})
    for name in QuantizationParams.model_fields:
        assert name in AbstractionParams.model_fields and name not in own, name
        assert AbstractionParams.info(name) == QuantizationParams.info(name)
    # the two presets of `quantize` are settings of that one model: sharp gives flat bands,
    # smooth gives soft shading between them (on a ramp, L stays nearer the bin centres)
    ramp = np.tile(np.linspace(0, 1, 64, dtype=np.float32), (8, 1))
    centres = (np.arange(8) + 0.5) * 100 / 8
    off = {}
    for preset in ("sharp", "smooth"):
        out = brushwork.stylize(ramp, f"quantize:{preset}")
        assert out.shape == ramp.shape and out.dtype == np.float32
        L = rgb_to_lab(np.repeat(out[..., None], 3, axis=2))[..., 0]
        off[preset] = np.abs(L[..., None] - centres).min(axis=-1).mean()
    assert off["sharp"] < 0.5 * off["smooth"]
