"""Haeberli 1990 paint by numbers, and its automatic variant after Haggerty 1991."""

import json

import numpy as np
import pytest

from brushwork.errors import InputError, ParameterError
from brushwork.fields import gradient_magnitude
from brushwork.fields.blur import gaussian_blur
from brushwork.strokes import rasterize, render_strokes
from brushwork.strokes.haeberli import HaeberliParams, haeberli, paint_by_numbers
from brushwork.fields.orientation import gradient_tangent

PLACEMENTS = [
    {"position": [20, 30], "size": 12, "order": 2},
    {"position": [50.0, 40.0], "size": 8, "order": 0, "angle": 30},
    {"position": [60, 60], "size": 20, "order": 1, "angle": 90},
    {"position": [10, 80], "size": 6},
]


def _geometry(strokes):
    p = strokes.points.reshape(-1, 2, 2).astype(np.float64)
    d = p[:, 1] - p[:, 0]
    return p.mean(axis=1), d, np.hypot(d[:, 0], d[:, 1])


def _main(strokes):
    return strokes.select(strokes.order >= 0)


def test_user_list_gives_exactly_those_strokes(astronaut):
    s = paint_by_numbers(astronaut, PLACEMENTS, aspect=4.0)
    assert len(s) == len(PLACEMENTS)
    centre, d, length = _geometry(s)
    np.testing.assert_allclose(centre, [p["position"] for p in PLACEMENTS], atol=1e-4)
    size = np.array([p["size"] for p in PLACEMENTS], float)
    np.testing.assert_allclose(s.radius, size / 8.0, rtol=1e-6)
    np.testing.assert_allclose(length + 2 * s.radius, size, rtol=1e-5)  # brush length = size
    # colours sampled from the photo at the positions: exact without noise
    expect = np.array([astronaut[int(p["position"][1]), int(p["position"][0])] for p in PLACEMENTS])
    np.testing.assert_array_equal(s.color, expect)
    np.testing.assert_array_equal(s.order, [2, 0, 1, 3])  # given keys, else the list index
    np.testing.assert_array_equal(s.painting_order(), [1, 2, 0, 3])
    # given angles in degrees from +x towards +y; missing ones follow the photo's edge
    u = d / length[:, None]
    np.testing.assert_allclose(np.abs(u[1]), [np.cos(np.radians(30)), np.sin(np.radians(30))], atol=1e-5)
    np.testing.assert_allclose(np.abs(u[2]), [0.0, 1.0], atol=1e-5)
    from brushwork.fields import sobel_gradients
    from brushwork.image import luma

    gx, gy = sobel_gradients(gaussian_blur(luma(astronaut), 1.5))
    t = gradient_tangent(gx, gy)[30, 20]
    assert abs(abs(float(u[0] @ t)) - 1.0) < 1e-4


def test_painting_order_is_respected_on_the_canvas(astronaut):
    white_black = np.zeros((40, 40, 3), np.float32)
    white_black[:, 20:] = 1.0
    placements = [{"position": [10, 20], "size": 30, "order": 5, "angle": 0},  # black, on top
                  {"position": [30, 20], "size": 30, "order": 1, "angle": 0}]  # white, below
    s = paint_by_numbers(white_black, placements, aspect=3.0)
    out = render_strokes(s, brush_texture=False)
    assert out[20, 20].max() < 0.01  # the overlap shows the stroke painted last
    swapped = paint_by_numbers(white_black, [dict(p, order=-p["order"]) for p in placements])
    assert render_strokes(swapped, brush_texture=False)[20, 20].min() > 0.99


def test_rgb_noise_is_bounded_and_seeded(coffee):
    pts = [{"position": [x, y], "size": 5} for x in range(5, 90, 7) for y in range(5, 90, 7)]
    exact = paint_by_numbers(coffee, pts)
    noisy = paint_by_numbers(coffee, pts, rgb_noise=0.1, seed=3)
    diff = noisy.color - exact.color
    assert np.abs(diff).max() <= 0.1 + 1e-6 and np.abs(diff).max() > 0.05
    assert paint_by_numbers(coffee, pts, rgb_noise=0.1, seed=3) == noisy


def test_placements_from_a_json_file_and_through_the_technique(tmp_path, chelsea):
    path = tmp_path / "strokes.json"
    path.write_text(json.dumps({"placements": PLACEMENTS}))
    from_file = paint_by_numbers(chelsea, path, aspect=3.0)
    assert from_file == paint_by_numbers(chelsea, PLACEMENTS, aspect=3.0)
    via = haeberli(chelsea, seed=1, placements=str(path), rgb_noise=0.0)
    np.testing.assert_array_equal(via.points, from_file.points)
    np.testing.assert_array_equal(via.color, from_file.color)


@pytest.mark.parametrize("bad, match", [
    ([{"position": [1, 2]}], "'size'"),
    ([{"position": [1, 2], "size": 3, "colour": 1}], "optionally"),
    ([{"position": [1], "size": 3}], "position"),
    ([{"position": [500, 2], "size": 3}], "outside"),
    ([{"position": [1, 2], "size": 0}], "size"),
    ([{"position": [1, 2], "size": float("nan")}], "finite"),
    ({"strokes": []}, "list"),
])
def test_placement_errors(bad, match, astronaut):
    with pytest.raises(InputError, match=match):
        paint_by_numbers(astronaut, bad)


def test_placement_file_errors(tmp_path, astronaut):
    bad = tmp_path / "bad.json"
    bad.write_text("[{")
    with pytest.raises(InputError, match="not valid JSON"):
        paint_by_numbers(astronaut, bad)
    with pytest.raises(InputError, match="cannot read"):
        paint_by_numbers(astronaut, tmp_path / "missing.json")


@pytest.mark.parametrize("placement", ["grid", "random"])
def test_smaller_strokes_where_the_edges_are(noisy_step_edge, placement):
    s = _main(haeberli(noisy_step_edge, seed=1, placement=placement, size_jitter=0.0))
    centre, _, length = _geometry(s)
    size = length + 2 * s.radius
    near = np.abs(centre[:, 0] - 31.5) < 2
    far = np.abs(centre[:, 0] - 31.5) > 14
    assert near.sum() > 5 and far.sum() > 5
    assert size[near].mean() < 0.4 * size[far].mean()
    # and more of them per area, so the coverage stays even
    assert near.sum() / 4.0 > 3 * far.sum() / (64 - 28.0 - 3)


def test_size_follows_the_edge_magnitude_on_a_photo(rocket):
    p = HaeberliParams()
    s = _main(haeberli(rocket, p, seed=2))
    centre, _, length = _geometry(s)
    mag = gradient_magnitude(gaussian_blur(np.ascontiguousarray(rocket.mean(axis=2)), p.blur_sigma))
    ix, iy = (np.clip(np.rint(centre[:, k]).astype(int), 0, 95) for k in (0, 1))
    m = mag[iy, ix]
    assert np.corrcoef(m, length + 2 * s.radius)[0, 1] < -0.3


def test_emphasis_mask_makes_small_strokes_where_bright(coffee):
    emph = np.zeros(coffee.shape[:2], np.float32)
    emph[:, :48] = 1.0
    s = _main(haeberli(coffee, seed=4, emphasis=emph, size_jitter=0.0))
    centre, _, length = _geometry(s)
    size = length + 2 * s.radius
    left, right = centre[:, 0] < 44, centre[:, 0] > 52
    np.testing.assert_allclose(size[left], HaeberliParams().size_min, rtol=1e-5)
    np.testing.assert_allclose(size[right], HaeberliParams().size_max, rtol=1e-5)
    assert left.sum() > 5 * right.sum()


def test_orientation_guide_turns_the_strokes(chelsea):
    vertical = np.full(chelsea.shape[:2], np.pi / 2)
    s = _main(haeberli(chelsea, seed=1, orientation=vertical))
    _, d, length = _geometry(s)
    assert np.all(np.abs(d[length > 0, 0]) < 1e-4 * length[length > 0] + 1e-4)
    own = _main(haeberli(chelsea, seed=1))
    _, d2, l2 = _geometry(own)
    assert np.mean(np.abs(d2[:, 0]) > 0.5 * l2) > 0.2


@pytest.mark.parametrize("placement", ["grid", "random"])
def test_canvas_is_covered(photo, placement):
    s = haeberli(photo, seed=3, placement=placement)
    # gaps get dabs; only the anti-aliased rims of the thinnest brushes let a little through
    assert rasterize(s, alpha=True, brush_texture=False).alpha.min() >= 0.9


def test_random_and_coarse_to_fine_order(astronaut):
    s = _main(haeberli(astronaut, seed=6))
    assert np.array_equal(np.sort(s.order), np.arange(len(s)))
    _, _, length = _geometry(s)
    size = (length + 2 * s.radius)[s.painting_order()]
    assert np.corrcoef(np.arange(len(s)), size)[0, 1] > -0.1  # random: no trend
    c2f = _main(haeberli(astronaut, seed=6, order="coarse-to-fine"))
    _, _, length = _geometry(c2f)
    size = (length + 2 * c2f.radius)[c2f.painting_order()]
    assert np.all(np.diff(size) <= 1e-3)  # large strokes first


def test_same_seed_same_strokes(rocket):
    assert haeberli(rocket, seed=8) == haeberli(rocket, seed=8)
    assert haeberli(rocket, seed=8) != haeberli(rocket, seed=9)


def test_parameter_errors(rocket):
    with pytest.raises(ParameterError, match="size_min"):
        haeberli(rocket, size_min=30, size_max=10)
    with pytest.raises(ParameterError, match="placement"):
        haeberli(rocket, placement="hexagonal")
