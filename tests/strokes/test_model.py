"""StrokeSet: construction, validation, editing (select/append/concatenate) and exact JSON."""

import json

import numpy as np
import pytest

from brushwork.errors import InputError, ParameterError
from brushwork.strokes import StrokeSet
from brushwork.strokes.model import _short_floats, write_text_atomic


def _random_set(n=50, seed=0, shape=(64, 80)):
    rng = np.random.default_rng(seed)
    pts = [rng.uniform(-5, 85, (rng.integers(1, 7), 2)) for _ in range(n)]
    return StrokeSet.from_lists(
        pts, rng.uniform(0.3, 9, n), rng.random((n, 3)), rng.random(n), shape=shape,
        order=rng.normal(0, 100, n), id=rng.permutation(10 * n)[:n],
        curve=rng.choice(["polyline", "catmull-rom", "bspline"], n).tolist(),
        background=(0.9, 0.85, 0.8), meta={"technique": "test", "seed": 7})


def test_from_lists_builds_parallel_arrays():
    s = StrokeSet.from_lists([[(1, 2), (3, 4), (5, 6)], [(7, 8)]], radius=[2, 3],
                             color=(0.1, 0.2, 0.3), shape=(10, 20))
    assert len(s) == 2 and s.shape == (10, 20)
    assert s.points.dtype == np.float32 and s.points.shape == (4, 2)
    np.testing.assert_array_equal(s.offsets, [0, 3, 4])
    np.testing.assert_array_equal(s.stroke_points(1), [[7, 8]])
    np.testing.assert_array_equal(s.color, np.float32([[0.1, 0.2, 0.3]] * 2))
    np.testing.assert_array_equal(s.opacity, [1, 1])
    np.testing.assert_array_equal(s.order, [0, 1])
    np.testing.assert_array_equal(s.id, [0, 1])
    assert s.curve_names() == ["bspline", "bspline"]
    np.testing.assert_array_equal(s.background, [1, 1, 1])


def test_arrays_are_read_only():
    s = _random_set(3)
    with pytest.raises(ValueError, match="read-only"):
        s.radius[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        s.points[0, 0] = 1.0


@pytest.mark.parametrize("kwargs, match", [
    (dict(offsets=[0, 2]), "offsets must start at 0, end at the number of points"),
    (dict(offsets=[0, 0, 3]), "at least one point"),
    (dict(offsets=[[0, 3]]), "1-D integer"),
    (dict(radius=0.0), "radius must be > 0"),
    (dict(radius=[1, 2]), "radius must be a number or one value per stroke"),
    (dict(color=(1.5, 0, 0)), r"color must be in \[0, 1\]"),
    (dict(opacity=-0.1), r"opacity must be in \[0, 1\]"),
    (dict(id=[4, 5]), "id must be 1 integers"),
    (dict(id=[-1]), "unique non-negative"),
    (dict(curve="spline"), "curve must be one of polyline, catmull-rom, bspline"),
    (dict(shape=(0, 5)), "shape must be positive"),
    (dict(shape=5), r"shape must be \(height, width\)"),
    (dict(points=[[0, 0], [np.nan, 1], [2, 2]]), "points must be finite"),
    (dict(order=[np.inf]), "order must be finite"),
    (dict(background=(0, 0, 2)), "background must be an RGB colour"),
])
def test_validation_errors(kwargs, match):
    args = dict(points=[[0, 0], [1, 1], [2, 2]], offsets=[0, 3], radius=1.0, color=(0, 0, 0),
                shape=(8, 8))
    args.update(kwargs)
    with pytest.raises(ParameterError, match=match):
        StrokeSet(args.pop("points"), args.pop("offsets"), args.pop("radius"), args.pop("color"), **args)


def test_duplicate_ids_refused():
    with pytest.raises(ParameterError, match="unique"):
        StrokeSet.from_lists([[(0, 0)], [(1, 1)]], 1, (0, 0, 0), shape=(4, 4), id=[3, 3])


@pytest.mark.parametrize("big", [0, 10 ** 9])  # counted, or sorted (ids far above their number)
def test_duplicate_ids_refused_in_any_order(big):
    pts = [[(i, i)] for i in range(5)]
    StrokeSet.from_lists(pts, 1, (0, 0, 0), shape=(8, 8), id=[big + k for k in (4, 0, 3, 1, 2)])
    with pytest.raises(ParameterError, match="unique"):
        StrokeSet.from_lists(pts, 1, (0, 0, 0), shape=(8, 8), id=[big + k for k in (4, 0, 3, 0, 2)])


@pytest.mark.parametrize("ids, ok", [([4, 0, 2**40 + 3, 1, 2**40], True),   # both ranges
                                      ([4, 0, 2**40 + 3, 0, 2**40], False),  # among the small
                                      ([4, 0, 2**40, 1, 2**40], False)])     # among the large
def test_duplicate_ids_refused_when_small_and_large_ids_mix(ids, ok):
    # the gap dabs of video (ids from 2^40) joined to a painting's strokes (ids from 0)
    pts = [[(i, i)] for i in range(5)]
    if ok:
        assert len(StrokeSet.from_lists(pts, 1, (0, 0, 0), shape=(8, 8), id=ids)) == 5
    else:
        with pytest.raises(ParameterError, match="unique"):
            StrokeSet.from_lists(pts, 1, (0, 0, 0), shape=(8, 8), id=ids)


def test_append_continues_ids_and_order():
    s = StrokeSet.from_lists([[(0, 0)], [(1, 1)]], 1, (0, 0, 0), shape=(4, 4), id=[5, 9], order=[2.0, 7.0])
    t = s.append([[(2, 2), (3, 3)]], 2, (1, 0, 0), 0.5, curve="polyline")
    assert len(t) == 3 and len(s) == 2
    assert t.id.tolist() == [5, 9, 10] and t.order.tolist() == [2.0, 7.0, 8.0]
    assert t.curve_names()[-1] == "polyline"
    np.testing.assert_array_equal(t.stroke_points(2), [[2, 2], [3, 3]])


def test_concatenate_requires_distinct_ids_unless_renumbered():
    a = _random_set(5, seed=1)
    with pytest.raises(ParameterError, match="share stroke ids"):
        StrokeSet.concatenate([a, a])
    both = StrokeSet.concatenate([a, a], renumber=True)
    assert len(both) == 10 and both.id.tolist() == list(range(10))
    np.testing.assert_array_equal(both.points, np.concatenate([a.points, a.points]))
    with pytest.raises(ParameterError, match="different canvas sizes"):
        StrokeSet.concatenate([a, StrokeSet.empty((3, 3))])


def test_select_by_mask_and_index_keeps_everything_per_stroke():
    s = _random_set(20, seed=2)
    mask = np.arange(20) % 3 == 0
    m = s.select(mask)
    idx = np.flatnonzero(mask)
    assert len(m) == len(idx)
    for j, i in enumerate(idx):
        np.testing.assert_array_equal(m.stroke_points(j), s.stroke_points(i))
        assert m.id[j] == s.id[i] and m.order[j] == s.order[i] and m.curve[j] == s.curve[i]
    r = s.select([4, -1, 7])
    np.testing.assert_array_equal(r.stroke_points(1), s.stroke_points(19))
    with pytest.raises(ParameterError, match="duplicate|unique"):
        s.select([4, 4])  # two strokes with one id
    with pytest.raises(ParameterError, match="out of range"):
        s.select([20])
    with pytest.raises(ParameterError, match="mask must have shape"):
        s.select(np.ones(3, bool))


def test_sorted_is_stable_painting_order():
    s = StrokeSet.from_lists([[(0, 0)]] * 4, 1, (0, 0, 0), shape=(4, 4), order=[2.0, 1.0, 2.0, 0.0])
    assert s.painting_order().tolist() == [3, 1, 0, 2]
    assert s.sorted().id.tolist() == [3, 1, 0, 2]


def test_replace_validates_again():
    s = _random_set(4)
    t = s.replace(color=np.zeros((4, 3)), background=(0, 0, 0))
    assert np.all(t.color == 0) and np.all(t.background == 0) and np.all(s.color == _random_set(4).color)
    with pytest.raises(ParameterError, match="unknown StrokeSet field"):
        s.replace(colour=0)
    with pytest.raises(ParameterError, match="radius must be > 0"):
        s.replace(radius=-1)


@pytest.mark.parametrize("field, bad, message", [
    ("color", 1.5, "color must be in"), ("opacity", -0.1, "opacity must be in"),
    ("id", [0, 1, 1, 2], "id must be unique"), ("curve", "zigzag", "curve must be one of"),
    ("order", np.nan, "order must be finite"), ("points", np.inf, "points must be finite"),
    ("background", (2, 0, 0), "background must be"),
])
def test_replace_checks_what_it_replaces(field, bad, message):
    s = _random_set(4)
    if field == "points":
        bad = np.full(s.points.shape, bad)
    with pytest.raises(ParameterError, match=message):
        s.replace(**{field: bad})


def test_replace_keeps_the_arrays_it_does_not_replace_and_gives_what_the_constructor_gives():
    s = _random_set(4)
    t = s.replace(opacity=0.5)
    assert all(getattr(t, k) is getattr(s, k) for k in ("points", "offsets", "radius", "color",
                                                        "order", "id", "curve"))
    assert not t.opacity.flags.writeable and t.opacity.dtype == np.float32
    made = StrokeSet(s.points, s.offsets, s.radius, s.color, 0.5, shape=s.shape, order=s.order,
                     id=s.id, curve=s.curve, background=s.background, meta=s.meta)
    for k in ("points", "offsets", "radius", "color", "opacity", "order", "id", "curve",
              "background"):
        a, b = getattr(t, k), getattr(made, k)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    assert t.shape == s.shape and t.meta == s.meta
    moved = s.replace(points=s.points + 1)
    assert np.array_equal(moved.points, s.points + 1) and moved.id is s.id
    with pytest.raises(ParameterError, match="need a new radius"):  # other strokes, other fields
        s.replace(points=s.points[:2], offsets=[0, 1, 2])


def test_short_floats_read_back_bit_for_bit():
    rng = np.random.default_rng(3)
    vals = np.concatenate([rng.uniform(-2000, 2000, 20000), rng.random(20000), 10.0 ** rng.uniform(-30, 30, 2000),
                           [0.0, -0.0, 1.0, 0.1, 1e-45, 3.4e38]]).astype(np.float32)
    short = _short_floats(vals)
    back = np.array(json.loads(json.dumps(short.tolist())), dtype=np.float64).astype(np.float32)
    np.testing.assert_array_equal(back.view(np.uint32), vals.view(np.uint32))
    assert repr(float(_short_floats(np.float32(0.3)))) == "0.3"


def test_json_round_trip_is_exact(tmp_path):
    s = _random_set(200, seed=4)
    path = s.to_json(tmp_path / "strokes.json")
    t = StrokeSet.from_json(path)
    assert t == s
    for name in ("points", "radius", "color", "opacity"):
        np.testing.assert_array_equal(getattr(t, name).view(np.uint32), getattr(s, name).view(np.uint32))
    assert t.to_json_text() == path.read_text()
    assert t.meta == {"technique": "test", "seed": 7} and t.curve_names() == s.curve_names()
    assert [p.name for p in tmp_path.iterdir()] == ["strokes.json"]  # no temporary file left


def test_json_is_one_stroke_per_line_and_readable():
    s = StrokeSet.from_lists([[(1, 2), (3.5, 4)]], 2.5, (0.5, 0.25, 1), 0.75, shape=(8, 9))
    text = s.to_json_text()
    lines = text.splitlines()
    assert lines[1] == ('{"id":0,"order":0.0,"curve":"bspline","radius":2.5,"color":[0.5,0.25,1.0],'
                        '"opacity":0.75,"points":[[1.0,2.0],[3.5,4.0]]}')
    assert json.loads(text)["height"] == 8


def test_empty_set_round_trips(tmp_path):
    e = StrokeSet.empty((5, 6), background=(0, 0, 0))
    assert len(e) == 0 and StrokeSet.from_json(e.to_json(tmp_path / "e.json")) == e


@pytest.mark.parametrize("text, match", [
    ("{", "not valid JSON"),
    ('{"format": "other"}', "not a brushwork stroke file"),
    ('{"format": "brushwork-strokes", "version": 99}', "unsupported stroke file version 99"),
    ('{"format": "brushwork-strokes", "version": 1, "height": 4, "width": 4, "strokes": [{"id": 0}]}',
     "stroke 0 must have exactly the keys"),
    ('{"format": "brushwork-strokes", "version": 1, "height": 4, "width": 4, "strokes": [{"id": 0, '
     '"order": 0, "curve": "bspline", "radius": -1, "color": [0, 0, 0], "opacity": 1, "points": [[0, 0]]}]}',
     "radius must be > 0"),
])
def test_bad_json_gives_input_error(text, match, tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        StrokeSet.from_json(p)


def test_file_errors(tmp_path):
    s = _random_set(2)
    with pytest.raises(InputError, match="does not exist"):
        s.to_json(tmp_path / "missing" / "s.json")
    with pytest.raises(InputError, match="is a folder"):
        write_text_atomic(tmp_path, "x")
    with pytest.raises(InputError, match="cannot read stroke file"):
        StrokeSet.from_json(tmp_path / "nope.json")
    with pytest.raises(ParameterError, match="JSON-serialisable"):
        s.replace(meta={"x": object()}).to_json_text()


def test_bounds_hold_the_curves():
    s = _random_set(30, seed=5)
    from brushwork.strokes import sample_curves

    v, off = sample_curves(s, tolerance=0.01)
    b = s.bounds()
    for i in range(len(s)):
        p = v[off[i]:off[i + 1]]
        assert np.all(p >= b[i, :2] + s.radius[i]) and np.all(p <= b[i, 2:] - s.radius[i])
