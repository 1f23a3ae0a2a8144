"""The lower bounds PatchMatch rejects candidates with (the statistics of the window's quarters,
:func:`brushwork.analogies.patchmatch.problem`): never above the patch distance, so they change
no field, and tighter than the whole window's means."""

import numpy as np
import pytest
from skimage import data

from brushwork.analogies import field_cost
from brushwork.analogies.patchmatch import features, problem, window
from brushwork.errors import ParameterError


@pytest.fixture(scope="module")
def pair():
    """Two 40x48 crops of the astronaut (face and background) and a random field between them."""
    img = data.astronaut().astype(np.float32) / 255
    b, a = np.ascontiguousarray(img[100:140, 150:198]), np.ascontiguousarray(img[260:300, 20:68])
    rng = np.random.default_rng(3)
    field = np.stack([rng.integers(0, a.shape[1], b.shape[:2]),
                      rng.integers(0, a.shape[0], b.shape[:2])], axis=-1).astype(np.int32)
    return b, a, field


def _stat_distance(prob, field, part=slice(None)):
    tm = prob.tm[field[..., 1], field[..., 0]]
    return ((prob.sm[..., part].astype(np.float64) - tm[..., part]) ** 2).sum(axis=-1)


def _rows_cost(b, a, field, win, rows, weights):
    """The patch distance over the window rows *rows* only (NumPy, clamped to the border)."""
    h, w = b.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    total = np.zeros((h, w))
    for oy, ox, g in zip(win.oy, win.ox, win.g):
        if oy + win.radius not in rows:
            continue
        s = b[np.clip(yy + oy, 0, h - 1), np.clip(xx + ox, 0, w - 1)]
        t = a[np.clip(field[..., 1] + oy, 0, a.shape[0] - 1),
              np.clip(field[..., 0] + ox, 0, a.shape[1] - 1)]
        total += g * ((s.astype(np.float64) - t) ** 2 * weights).sum(axis=-1)
    return total


@pytest.mark.parametrize("radius, sigma, weights", [(3, None, [1, 1, 1]), (2, 1.5, [1, 2, 0.5]),
                                                    (0, None, [1, 1, 1])])
def test_the_quarters_bound_is_a_lower_bound(pair, radius, sigma, weights):
    b, a, field = pair
    win = window(radius, sigma)
    prob = problem(features(b, name="b"), features(a, name="a"), weights, None, win)
    assert prob.sm.shape == b.shape[:2] + ((4 if radius else 1) * 4,)
    exact = field_cost(b, a, field, patch_radius=radius, patch_sigma=sigma, weights=weights)
    bound = _stat_distance(prob, field)
    assert (bound <= exact * (1 + 1e-5) + 1e-9).all()  # border pixels included
    assert np.median(bound / np.maximum(exact, 1e-12)) > 0.3  # and not trivially small
    if radius:  # the lower quarters bound what rows r+1..2r add
        lower = _stat_distance(prob, field, slice(prob.sm.shape[2] // 2, None))
        rows = _rows_cost(b, a, field, win, range(radius + 1, 2 * radius + 1), np.array(weights))
        assert (lower <= rows * (1 + 1e-5) + 1e-9).all()
        assert (lower > 0).mean() > 0.9


def test_the_quarters_bound_is_tighter_than_the_whole_windows(pair):
    """The whole window's means are the quarters' weighted sum: their bound is at most the
    quarters' one (Cauchy-Schwarz), and much lower for near candidates (a few pixels from
    the pixel itself in the same image: similar means, other structure)."""
    b = pair[0]
    h, w = b.shape[:2]
    rng = np.random.default_rng(5)
    yy, xx = np.mgrid[0:h, 0:w]
    field = np.stack([np.clip(xx + rng.integers(-3, 4, (h, w)), 0, w - 1),
                      np.clip(yy + rng.integers(-3, 4, (h, w)), 0, h - 1)], -1).astype(np.int32)
    prob = problem(features(b, name="b"), features(b, name="b"), None, None, window(3))
    win = window(3)
    g = np.zeros((7, 7))
    g[win.oy + 3, win.ox + 3] = win.g
    roots = np.sqrt([g[:4, :4].sum(), g[:4, 4:].sum(), g[4:, :4].sum(), g[4:, 4:].sum()])

    def whole(stats):
        return (stats.reshape(stats.shape[:2] + (4, 4))[..., :3] * roots[:, None]).sum(axis=2)

    tm = prob.tm[field[..., 1], field[..., 0]]
    coarse = ((whole(prob.sm).astype(np.float64) - whole(tm)) ** 2).sum(axis=-1)
    fine = _stat_distance(prob, field, slice(None))
    assert (coarse <= fine * (1 + 1e-5) + 1e-9).all()
    assert np.median(fine / np.maximum(coarse, 1e-12)) > 1.5  # much tighter on most pairs


def test_a_window_that_is_not_separable_is_refused(pair):
    b, a, _ = pair
    win = window(2)
    g = win.g.copy()
    g[0], g[-1] = g[0] * 3, g[-1] / 3  # no longer row weights times column weights
    with pytest.raises(ParameterError, match="separable"):
        problem(features(b, name="b"), features(a, name="a"), None, None,
                win._replace(g=(g / g.sum()).astype(np.float32)))
