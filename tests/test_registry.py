"""Meta-tests over the registry: every technique, parameter and preset is declared completely,
and every technique honours the image contract (DESIGN.md's checklist)."""

import numpy as np
import pytest

import brushwork
from brushwork import InputError, ParameterError, UnknownTechniqueError
from brushwork.registry import Technique, get_technique, load_config, resolve

TECHNIQUES = sorted(brushwork.techniques())
IMAGE_TECHNIQUES = [n for n in TECHNIQUES if get_technique(n).kind != "video"]
VIDEO_TECHNIQUES = [n for n in TECHNIQUES if get_technique(n).kind == "video"]
SPECS = [f"{n}:{p}" for n in IMAGE_TECHNIQUES for p in get_technique(n).presets] + \
    IMAGE_TECHNIQUES
VIDEO_SPECS = [f"{n}:{p}" for n in VIDEO_TECHNIQUES for p in get_technique(n).presets] + \
    VIDEO_TECHNIQUES


def test_registry_is_not_empty():
    assert "abstraction" in TECHNIQUES


@pytest.mark.parametrize("name", TECHNIQUES)
def test_declaration_is_complete(name):
    tech: Technique = get_technique(name)
    assert tech.summary and tech.summary != name
    assert tech.references, "every technique cites its paper"
    assert all(r.year > 1900 and r.title for r in tech.references)
    assert "References" in (tech.fn.__doc__ or "")
    tech.params()  # defaults validate
    for info in tech.params.describe():
        assert info.description.endswith("."), f"{name}.{info.name} needs a description"
        assert info.bounded or info.type is str, f"{name}.{info.name} needs bounds or choices"
    schema = tech.params.json_schema()
    assert set(schema["properties"]) == set(tech.params.model_fields)


@pytest.mark.parametrize("spec", SPECS)
def test_every_preset_runs_on_a_real_photo(spec, astronaut):
    out = brushwork.stylize(astronaut, spec, seed=1)
    assert out.shape == astronaut.shape and out.dtype == np.float32
    assert np.isfinite(out).all() and out.min() >= 0 and out.max() <= 1


@pytest.mark.parametrize("name", IMAGE_TECHNIQUES)
def test_input_contract(name, chelsea):
    before = chelsea.copy()
    out64 = brushwork.stylize(chelsea.astype(np.float64), name, seed=3)
    np.testing.assert_array_equal(chelsea, before)
    out32 = brushwork.stylize(chelsea, name, seed=3)
    np.testing.assert_allclose(out64, out32, atol=1e-5)  # float64 accepted, same answer
    gray = np.ascontiguousarray(chelsea.mean(axis=2))
    assert brushwork.stylize(gray, name, seed=3).shape == gray.shape
    with pytest.raises(InputError, match="as_float32"):
        brushwork.stylize((chelsea * 255).astype(np.uint8), name)


@pytest.mark.parametrize("name", IMAGE_TECHNIQUES)
def test_deterministic(name, coffee):
    a = brushwork.stylize(coffee, name, seed=5)
    b = brushwork.stylize(coffee, name, seed=5)
    np.testing.assert_array_equal(a, b)


def _moving_disc(frames: int = 6, size=(96, 64)):
    """A textured disc (a crop of coffee) moving right and down over a crop of astronaut,
    and its mask on the first frame: a real background with one moving object."""
    import cv2
    from skimage import data

    from brushwork.image import as_float32

    w, h = size
    back = cv2.resize(as_float32(data.astronaut())[30:330, 80:530], (w, h),
                      interpolation=cv2.INTER_AREA)
    tex = cv2.resize(as_float32(data.coffee())[100:300, 200:400], (24, 24),
                     interpolation=cv2.INTER_AREA)
    yy, xx = np.mgrid[:24, :24]
    disc = (xx - 11.5) ** 2 + (yy - 11.5) ** 2 <= 11.5 ** 2
    out, first = [], None
    for t in range(frames):
        f, x, y = back.copy(), 10 + 6 * t, 16 + 2 * t
        f[y:y + 24, x:x + 24][disc] = tex[disc]
        if first is None:
            first = np.zeros((h, w), bool)
            first[y:y + 24, x:x + 24] = disc
        out.append(f)
    return out, first


@pytest.mark.parametrize("spec", VIDEO_SPECS)
def test_every_video_preset_runs_on_a_clip_and_repeats(spec):
    """A video technique renders whole shots: a frame of the shot's size per frame, in [0, 1],
    the frames untouched, the same twice for one seed."""
    from brushwork.video.shot import frames_shot

    name, _, preset = spec.partition(":")
    tech = get_technique(name)
    params = tech.resolve(preset or None)
    frames, mask = _moving_disc()
    before = [f.copy() for f in frames]
    guides = {"mask": mask} if "mask" in tech.guides else {}
    outs = [list(tech.render_shot(frames_shot(frames), params, seed=1, **guides))
            for _ in range(2)]
    assert len(outs[0]) == len(frames)
    for out in outs[0]:
        assert out.shape == frames[0].shape and out.dtype == np.float32
        assert np.isfinite(out).all() and out.min() >= 0 and out.max() <= 1
    assert all(np.array_equal(a, b) for a, b in zip(*outs))
    assert all(np.array_equal(a, b) for a, b in zip(frames, before))


def test_unknown_names_suggest_close_match():
    with pytest.raises(UnknownTechniqueError, match="did you mean 'abstraction'"):
        resolve("abstractoin")
    with pytest.raises(UnknownTechniqueError, match="did you mean 'toon'"):
        resolve("abstraction:tone")


def test_layers_later_wins(tmp_path):
    tech = get_technique("abstraction")
    assert tech.resolve("paint").bins == tech.presets["paint"].values["bins"]
    cfg = tmp_path / "look.toml"
    cfg.write_text("[params]\nbins = 5\nedge_sigma = 1.5\n")
    layered = tech.resolve("paint", load_config(cfg), {"bins": 4})
    assert (layered.bins, layered.edge_sigma) == (4, 1.5)
    with pytest.raises(ParameterError, match="unknown parameter"):
        tech.resolve(None, {"binz": 3})


def test_config_errors(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("bins = = 3")
    with pytest.raises(InputError, match="bad.toml"):
        load_config(bad)


def test_stylize_parameter_errors(astronaut):
    with pytest.raises(ParameterError, match="allowed"):
        brushwork.stylize(astronaut, "abstraction", bins=1000)
    with pytest.raises(ParameterError, match="finite"):
        brushwork.stylize(astronaut, "abstraction", edge_sigma=float("nan"))


def test_image_techniques_document_their_parameters_once():
    """Every registered function's docstring has Parameters and Returns (the shared ones are
    inserted by the registry where a filter does not write its own)."""
    for tech in brushwork.techniques().values():
        doc = tech.fn.__doc__ or ""
        assert "    Parameters\n    ----------" in doc and "    Returns\n    -------" in doc, tech.name
        assert doc.index("Parameters") < doc.index("Returns") < doc.index("References"), tech.name


_PAINT_BESIDE = """
import sys, threading
import numpy as np
from skimage import data
import brushwork
from brushwork.jit import serial_kernels
from brushwork.registry import get_technique
from brushwork.strokes import StrokeSet, render_strokes

tech = get_technique(sys.argv[1])
img = np.ascontiguousarray(data.astronaut()[60:156, 180:300] / 255.0, dtype=np.float32)
rng = np.random.default_rng(0)
busy = StrokeSet(rng.uniform(0, 200, (4000, 2)).astype(np.float32), np.arange(0, 4001, 2), 3.0,
                 rng.random((2000, 3)), 1.0, shape=(200, 200))
# every preset, and every other choice of a parameter with choices (another code path: the
# Perona-Malik prefilter's kernels, a painting mode)
variants = [(p, tech.params.parse(tech.presets[p].values)) for p in tech.presets]
variants += [(f"{i.name}={c}", tech.params(**{i.name: c})) for i in tech.params.describe()
             if i.choices for c in i.choices if c != i.default]
for preset, params in [(None, tech.params()), *variants]:
    with serial_kernels():
        alone = tech.paint(img, params, seed=5)
    got = {}

    def job():
        with serial_kernels():
            got["s"] = tech.paint(img, params, seed=5)

    t = threading.Thread(target=job)
    t.start()
    while t.is_alive():  # parallel kernels on this thread meanwhile
        render_strokes(busy, brush_texture=False)
    t.join()
    s = got["s"]
    assert np.array_equal(s.points, alone.points) and np.array_equal(s.color, alone.color), preset
print("same")
"""


@pytest.mark.parametrize("name", [n for n in TECHNIQUES if get_technique(n).paints_beside])
def test_a_painter_that_paints_beside_does_so_beside_parallel_kernels(name):
    """A technique declared ``paints_beside`` paints (every preset and parameter choice) on a
    thread with serial kernels while this thread runs parallel ones, and gives the strokes it
    gives alone: run in a subprocess, since numba aborts a process whose pool two threads
    enter at once (a parallel kernel the painting calls directly, not through
    ``jit.for_thread``)."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _PAINT_BESIDE, name], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0 and "same" in r.stdout, r.stderr[-2000:]


def test_only_stroke_techniques_paint_beside():
    from brushwork.registry import register
    from brushwork.params import Params

    with pytest.raises(ValueError, match="only a 'strokes' technique paints beside"):
        register("never-registered", params=Params, paints_beside=True)
