"""Debug views: collected only when asked, rendered as readable pictures, written by the CLI."""

import numpy as np
import pytest

import brushwork
from brushwork import debug
from brushwork.io.images import read_image, write_image


def test_views_are_free_when_not_collecting(astronaut):
    assert not debug.enabled()
    debug.view("anything", np.zeros((2, 2)), "scalar")  # no sink: nothing happens


def test_abstraction_offers_its_intermediates(astronaut):
    got = {}
    with debug.collecting(lambda name, pic: got.setdefault(name, pic)):
        assert debug.enabled()
        brushwork.stylize(astronaut, "abstraction:toon")
    names = [n.split("-", 1)[1] for n in sorted(got)]
    assert names == ["edge-source", "abstracted-colour", "dog-response", "edges"]
    for pic in got.values():
        assert pic.dtype == np.float32 and pic.min() >= 0 and pic.max() <= 1
        assert pic.shape[:2] == astronaut.shape[:2]


@pytest.mark.parametrize("kind, value", [
    ("scalar", np.arange(12.0).reshape(3, 4)),
    ("signed", np.linspace(-3, 1, 12).reshape(3, 4)),
    ("unit", np.linspace(-0.5, 1.5, 12).reshape(3, 4)),
    ("lab", np.dstack([np.full((3, 4), 50.0), np.zeros((3, 4)), np.zeros((3, 4))])),
    ("orientation", np.dstack([np.ones((3, 4)), np.zeros((3, 4))])),
    ("flow", np.dstack([np.ones((16, 16)), np.zeros((16, 16))])),
])
def test_render_kinds(kind, value):
    pic = debug.render(value, kind)
    assert np.isfinite(pic).all() and pic.min() >= 0 and pic.max() <= 1
    if kind == "signed":
        assert pic.min() == 0.0 and abs(pic.ravel()[np.argmin(np.abs(value))] - 0.5) < 0.1
    if kind == "scalar":
        assert pic.min() == 0 and pic.max() == 1
    with pytest.raises(ValueError, match="debug view kind must be one of .*'scalar'.*, got 'nope'"):
        debug.render(value, "nope")


def test_cli_debug_dir(tmp_path, astronaut):
    from helpers import run_cli

    src = write_image(tmp_path / "in.png", astronaut)
    r = run_cli("run", "abstraction", src, tmp_path / "out.png", "--debug-dir", tmp_path / "dbg")
    assert r.code == 0, r.err
    files = sorted(p.name for p in (tmp_path / "dbg").iterdir())
    assert files == ["01-edge-source.png", "02-abstracted-colour.png", "03-dog-response.png",
                     "04-edges.png"]
    assert read_image(tmp_path / "dbg" / "03-dog-response.png").shape == astronaut.shape[:2]
