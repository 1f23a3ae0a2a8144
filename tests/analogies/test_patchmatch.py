"""PatchMatch (Barnes et al. 2009): against the exact nearest-neighbour field, seeded, and
free of races between threads."""

import numba
import numpy as np
import pytest
from skimage import data

from brushwork.analogies import brute_force_field, field_cost, nearest_neighbour_field
from brushwork.errors import InputError, ParameterError


@pytest.fixture(scope="module")
def pair():
    """Two overlapping 32x32 crops of the astronaut (B shifted by (8, 10) against A)."""
    img = data.astronaut().astype(np.float32) / 255
    return (np.ascontiguousarray(img[110:142, 158:190]),
            np.ascontiguousarray(img[100:132, 150:182]))


def _quantization(b, a):
    """The centres and the scale a uniform window quantizes features with (see
    :func:`brushwork.analogies.patchmatch.problem`): ``round(q (x - c))``."""
    from brushwork.analogies.patchmatch import QUANTA

    lo = np.minimum(b.min(axis=(0, 1)), a.min(axis=(0, 1))).astype(np.float64)
    hi = np.maximum(b.max(axis=(0, 1)), a.max(axis=(0, 1))).astype(np.float64)
    return (lo + hi) / 2, QUANTA / ((hi - lo) / 2).max()


def _share_at_least_as_good(result, exact):
    return float(np.mean(result.cost <= exact * (1 + 1e-4) + 1e-7))


@pytest.mark.parametrize("seed", [1, 2])
def test_converges_to_the_exact_field(pair, seed):
    b, a = pair
    exact = field_cost(b, a, brute_force_field(b, a, patch_radius=2).field, patch_radius=2)
    shares = [_share_at_least_as_good(nearest_neighbour_field(b, a, patch_radius=2, iterations=n,
                                                              scales=2, seed=seed), exact)
              for n in (1, 4, 20)]
    assert shares[0] < shares[1] < shares[2]  # more iterations, closer to the exact field
    assert shares[2] > 0.95                   # the bar: same cost on > 95 % of pixels


def test_the_cost_it_reports_is_the_cost_of_its_field(pair):
    b, a = pair
    r = nearest_neighbour_field(b, a, patch_radius=3, iterations=3, seed=4)
    np.testing.assert_allclose(r.cost, field_cost(b, a, r.field, patch_radius=3), rtol=1e-5,
                               atol=1e-7)
    assert r.field.dtype == np.int32 and r.field.shape == b.shape[:2] + (2,)
    assert (r.field[..., 0] < a.shape[1]).all() and (r.field[..., 1] < a.shape[0]).all()


def test_a_shifted_copy_is_found_exactly():
    """Where B is A moved by (dx, dy) = (5, 3), the exact match is B(q) -> q + (5, 3)."""
    img = data.coffee().astype(np.float32)[150:214, 200:264] / 255
    a, b = np.ascontiguousarray(img[:48, :48]), np.ascontiguousarray(img[3:51, 5:53])
    r = nearest_neighbour_field(b, a, patch_radius=3, iterations=5, scales=2, seed=0)
    inner = r.field[8:-8, 8:-8 - 5]  # away from the border and inside A
    yy, xx = np.mgrid[8:40, 8:35]
    assert np.mean((inner[..., 0] == xx + 5) & (inner[..., 1] == yy + 3)) > 0.98


def test_channel_weights_and_centre_only_channels_are_honoured(pair):
    b, a = pair
    # a zero weight removes a channel: matching R+G equals matching with B dropped
    w = [1.0, 1.0, 0.0]
    full = brute_force_field(b, a, patch_radius=1, weights=w).field
    dropped = brute_force_field(b[..., :2], a[..., :2], patch_radius=1).field
    rg = (b[..., :2], a[..., :2])
    np.testing.assert_allclose(field_cost(b, a, full, patch_radius=1, weights=w),
                               field_cost(*rg, full, patch_radius=1), rtol=1e-6, atol=0)
    assert np.mean((full == dropped).all(axis=2)) > 0.99  # the same matches, but for near ties
    # centre-only channels: the kernel's cost equals the NumPy reference's
    r = nearest_neighbour_field(b, a, patch_radius=2, window_channels=1, weights=[1, 2, 3],
                                patch_sigma=1.0, iterations=2, seed=3)
    ref = brute_force_field(b, a, patch_radius=2, window_channels=1, weights=[1, 2, 3],
                            patch_sigma=1.0)
    got = field_cost(b, a, ref.field, patch_radius=2, window_channels=1, weights=[1, 2, 3],
                     patch_sigma=1.0)
    np.testing.assert_allclose(got, ref.cost, rtol=1e-4, atol=1e-6)
    assert (r.cost >= got - 1e-6).all()  # nothing beats the exact field


def test_long_patch_rows_cost_what_the_reference_says(pair):
    """Patch rows longer than one SIMD call (7 pixels x 6 channels = 42 values: a full call
    and a masked one), with Gaussian weights, inside and across the border."""
    b, a = pair
    b6, a6 = np.concatenate([b, b[..., ::-1]], axis=2), np.concatenate([a, a[..., ::-1]], axis=2)
    kw = dict(patch_radius=3, patch_sigma=2.0, weights=[1, 2, 3, 1, 0.5, 2])
    ref = brute_force_field(b6, a6, **kw)
    np.testing.assert_allclose(field_cost(b6, a6, ref.field, **kw), ref.cost, rtol=1e-4,
                               atol=1e-7)


@pytest.mark.parametrize("channels", [3, 12])  # 12: patch rows of 84 values, three calls
def test_a_uniform_windows_quantized_distance_is_within_its_rounding_of_the_exact_one(
        pair, channels):
    """Uniform windows compare integers ``round(q (x - c))`` (:func:`_quantization`): each of the
    two values of a difference is off by at most 1 / (2q), so each squared difference by at
    most ``2 |s - t| / q + 1 / q^2``; the distance (weighted by 1/49) is within that sum of
    the exact one, inside and across the border, and the bound of the random search holds."""
    from brushwork.analogies import _patchmatch_kernels as K
    from brushwork.analogies.patchmatch import QUANTA, features, problem, window

    b, a = pair
    reps = channels // 3
    b, a = (np.ascontiguousarray(np.concatenate([x * (1 + k) for k in range(reps)], axis=2))
            for x in (b, a))
    rng = np.random.default_rng(5)
    field = np.stack([rng.integers(0, 32, (32, 32)), rng.integers(0, 32, (32, 32))],
                     axis=2).astype(np.int32)
    got = field_cost(b, a, field, patch_radius=3)
    q = _quantization(b, a)[1]
    ys, xs = np.mgrid[0:32, 0:32]
    exact, slack = np.zeros((32, 32)), np.zeros((32, 32))
    for oy in range(-3, 4):
        for ox in range(-3, 4):
            s = b[np.clip(ys + oy, 0, 31), np.clip(xs + ox, 0, 31)].astype(np.float64)
            t = a[np.clip(field[..., 1] + oy, 0, 31), np.clip(field[..., 0] + ox, 0, 31)]
            e = np.abs(s - t)
            exact += (e * e).sum(axis=2) / 49
            slack += (2 * e / q + 1 / q**2).sum(axis=2) / 49
    assert (np.abs(got - exact) <= slack * 1.0001 + 1e-7).all()
    assert np.abs(got - exact).max() > 0  # quantized indeed
    prob = problem(features(b, name="b"), features(a, name="a"), None, None, window(3))
    assert prob.sw.dtype == np.int16 and np.abs(prob.sw).max() <= QUANTA
    lb = (prob.sm[ys, xs] - prob.tm[field[..., 1], field[..., 0]]) ** 2
    assert (lb.sum(axis=2) * 0.9999 <= got + 1e-7).all()
    cost = np.empty((32, 32), np.float32)
    K.evaluate(*prob, field, cost)
    np.testing.assert_array_equal(cost, got)


def test_an_offset_of_the_features_changes_nothing(pair):
    """Differences do not see an offset, nor does the quantization of a uniform window (it
    centres each channel's range): features around 1000 get the field and the costs of
    features around 0."""
    b, a = pair
    base = nearest_neighbour_field(b, a, iterations=2, seed=7)
    moved = nearest_neighbour_field(b + 1000, a + 1000, iterations=2, seed=7)
    assert np.mean((base.field == moved.field).all(axis=2)) > 0.98  # float32 rounds 1000 + x
    np.testing.assert_allclose(moved.cost, base.cost, rtol=0.02, atol=2e-5)


def test_same_seed_same_field_other_seed_other_field(pair):
    b, a = pair
    one = nearest_neighbour_field(b, a, iterations=2, seed=11)
    two = nearest_neighbour_field(b, a, iterations=2, seed=11)
    three = nearest_neighbour_field(b, a, iterations=2, seed=12)
    np.testing.assert_array_equal(one.field, two.field)
    assert (one.field != three.field).any()


def test_threads_do_not_race():
    """One thread and two give the same field bit for bit (double-buffered passes)."""
    img = data.chelsea().astype(np.float32) / 255
    a, b = np.ascontiguousarray(img[:80, :96]), np.ascontiguousarray(img[40:120, 60:156])
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = nearest_neighbour_field(b, a, iterations=3, scales=2, seed=5)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = nearest_neighbour_field(b, a, iterations=3, scales=2, seed=5)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one.field, two.field)
    np.testing.assert_array_equal(one.cost, two.cost)


def test_initial_field_is_refined_never_worsened(pair):
    b, a = pair
    start = nearest_neighbour_field(b, a, iterations=1, seed=0)
    better = nearest_neighbour_field(b, a, iterations=2, seed=1, initial=start.field)
    assert (better.cost <= start.cost + 1e-7).all()
    assert better.cost.mean() < start.cost.mean()


def test_bad_arguments_say_what_is_wrong(pair):
    b, a = pair
    with pytest.raises(InputError, match="same channels"):
        nearest_neighbour_field(b, a[..., :2])
    with pytest.raises(InputError, match="float"):
        nearest_neighbour_field((b * 255).astype(np.uint8), a)
    with pytest.raises(ParameterError, match="weights must be 3"):
        nearest_neighbour_field(b, a, weights=[1, 2])
    with pytest.raises(ParameterError, match="patch radius"):
        nearest_neighbour_field(b, a, patch_radius=-1)
    with pytest.raises(InputError, match="initial field"):
        nearest_neighbour_field(b, a, initial=np.zeros((3, 3, 2), np.int32))


@pytest.mark.parametrize("sigma", [None, 1.5])
def test_the_means_and_spreads_bound_never_exceeds_the_distance(pair, sigma):
    """The random search skips a candidate on a lower bound of its distance (means and spreads
    of the weighted window, _bound): it must hold for every pair, with channel weights, for a
    uniform window (whose weight is folded into the features) and a Gaussian one; and the
    patch statistics are those of the brute-force reference's clamped windows."""
    from brushwork.analogies import _patchmatch_kernels as K
    from brushwork.analogies.patchmatch import features, problem, window

    b, a = pair
    w = [1.0, 2.0, 0.5]
    win = window(2, sigma)
    prob = problem(features(b, name="b"), features(a, name="a"), w, None, win)
    rng = np.random.default_rng(3)
    nnf = np.stack([rng.integers(0, a.shape[1], b.shape[:2]),
                    rng.integers(0, a.shape[0], b.shape[:2])], axis=-1).astype(np.int32)
    cost = np.empty(b.shape[:2], np.float32)
    K.evaluate(*prob, nnf, cost)
    lb = (prob.sm - prob.tm[nnf[..., 1], nnf[..., 0]]) ** 2
    assert (lb.sum(axis=2) * 0.9999 <= cost + 1e-7).all()
    # the statistics against NumPy: weighted means and spread over clamped windows
    y, x = 0, 5  # a window crossing the border
    ys = np.clip(y + win.oy, 0, b.shape[0] - 1)
    xs = np.clip(x + win.ox, 0, b.shape[1] - 1)
    patch = b[ys, xs].astype(np.float64) * np.sqrt(w)
    centre = np.zeros(3)
    if sigma is None:  # a uniform window's statistics are those of its quantized values
        centre, q = _quantization(b * np.sqrt(w), a * np.sqrt(w))
        patch = np.rint((patch - centre) * q) / q
    mean = (win.g[:, None] * patch).sum(axis=0)
    spread = np.sqrt((win.g[:, None] * (patch - mean) ** 2).sum())
    np.testing.assert_allclose(prob.sm[y, x], [*mean, spread], rtol=1e-5, atol=1e-6)
