"""The `brushwork` command, run in-process through its entry point (``helpers.run_cli``), and in a
real process where start-up, signals or the imports of a fresh interpreter are what is tested."""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import brushwork
from brushwork.io.images import read_image, write_image
from helpers import run_cli as run
from helpers import run_cli_subprocess


@pytest.fixture()
def photo_png(tmp_path, astronaut) -> Path:
    return write_image(tmp_path / "photo.png", astronaut)


def test_version_and_help_start_up_in_a_real_process():
    r = run_cli_subprocess("--version")
    assert r.code == 0 and brushwork.__version__ in r.out
    r = run_cli_subprocess("--help")
    assert r.code == 0 and "run" in r.out and "demo" in r.out and r.err == ""


def test_list_shows_techniques_with_paper_and_year():
    r = run("list")
    assert r.code == 0
    assert "abstraction" in r.out and "2006" in r.out and "image" in r.out
    # and the temporal methods for video, with their papers and which is each kind's default
    for text in ("temporal methods", "hays-essa", "Hays & Essa", "paint-over", "Perlin",
                 "default for strokes", "default for image"):
        assert text in r.out, text


def test_show_lists_parameters_symbols_and_presets():
    r = run("show", "abstraction")
    assert r.code == 0
    for text in ("--spatial-sigma", "sigma_d", "[0.5, 10]", "abstraction:toon", "abstraction:paint"):
        assert text in r.out
    r = run("show", "abstraction", "--json")
    schema = json.loads(r.out)
    assert schema["properties"]["edge_sensitivity"]["symbol"] == "tau"


@pytest.mark.parametrize("name", sorted(brushwork.techniques()))
def test_every_technique_has_run_help(name):
    r = run("run", name, "--help")
    assert r.code == 0 and "INPUT OUTPUT" in r.out
    for info in brushwork.get_technique(name).params.describe():
        assert "--" + info.name.replace("_", "-") in r.out


def test_run_writes_the_stylized_image(photo_png, tmp_path, astronaut):
    out = tmp_path / "toon.png"
    r = run("run", "abstraction:toon", photo_png, out, "--bins", "5")
    assert r.code == 0, r.err
    got = read_image(out)
    want = brushwork.stylize(astronaut, "abstraction:toon", bins=5)
    assert got.shape == astronaut.shape
    assert np.abs(got - want).max() <= 1 / 255 + 1e-6  # only the 8-bit rounding differs


def test_layers_defaults_preset_config_options(photo_png, tmp_path, astronaut):
    cfg = tmp_path / "look.toml"
    cfg.write_text("[params]\nbins = 5\nedge_sigma = 1.5\n")
    out = tmp_path / "layered.png"
    r = run("run", "abstraction:paint", photo_png, out, "--config", cfg, "--bins", "3", "--no-edges")
    assert r.code == 0, r.err
    want = brushwork.stylize(astronaut, "abstraction:paint", bins=3, edge_sigma=1.5, edges=False)
    assert np.abs(read_image(out) - want).max() <= 1 / 255 + 1e-6


def test_run_keeps_alpha_for_png(tmp_path, astronaut):
    alpha = np.linspace(0, 1, astronaut.shape[1], dtype=np.float32)[None, :].repeat(astronaut.shape[0], 0)
    src = write_image(tmp_path / "rgba.png", astronaut, alpha=alpha)
    out = tmp_path / "out.png"
    assert run("run", "abstraction", src, out).code == 0
    _, a = read_image(out, with_alpha=True)
    assert a is not None and np.abs(a - alpha).max() < 1 / 255 + 1e-6


def test_demo_writes_input_result_and_side_by_side(tmp_path):
    r = run("demo", "--out", tmp_path / "demo")
    assert r.code == 0, r.err
    files = sorted(p.name for p in (tmp_path / "demo").iterdir())
    assert files == ["abstraction-toon.png", "input.png", "side-by-side.png"]
    side = read_image(tmp_path / "demo" / "side-by-side.png")
    assert side.shape == (512, 1024, 3)


# ---------------------------------------------------------------- bad input, each one line, exit 2

def _png_header_claiming(width: int, height: int) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 10)) \
        + chunk(b"IEND", b"")


def _bad_inputs(tmp: Path, good: Path) -> dict[str, tuple[Path, str]]:
    jpg = tmp / "good.jpg"
    Image.open(good).convert("RGB").save(jpg, quality=90)
    cases = {
        "truncated png": (good.read_bytes()[: good.stat().st_size // 2], ".png", "corrupt or truncated"),
        "truncated jpeg": (jpg.read_bytes()[: jpg.stat().st_size // 2], ".jpg", "corrupt or truncated"),
        "zero bytes": (b"", ".png", "empty"),
        "text named png": (b"hello, I am not a picture\n", ".png", "not a supported image"),
        "huge header": (_png_header_claiming(60000, 60000), ".png", "megapixel|pixels"),
    }
    out = {}
    for name, (data, ext, match) in cases.items():
        p = tmp / (name.replace(" ", "_") + ext)
        p.write_bytes(data)
        out[name] = (p, match)
    return out


def _assert_one_line_error(r, match: str):
    import re

    assert r.code == 2, (r.out, r.err)
    lines = r.err.strip().splitlines()
    assert len(lines) == 1, r.err
    assert "Traceback" not in r.err
    assert re.search(match, lines[0]), lines[0]


def test_bad_input_files(tmp_path, photo_png):
    for name, (path, match) in _bad_inputs(tmp_path, photo_png).items():
        before = path.read_bytes()
        out = tmp_path / f"out-{path.stem}.png"
        r = run("run", "abstraction", path, out)
        _assert_one_line_error(r, match)
        assert path.read_bytes() == before, name
        assert not out.exists(), name


@pytest.mark.parametrize("args, match", [
    (["MISSING", "OUT"], "no such file"),
    (["IN", "NODIR/out.png"], "does not exist"),
    (["IN", "IN"], "output path is the input"),
    (["IN", "OUT", "--binz", "3"], "Did you mean '--bins'"),
    (["IN", "OUT", "--bins", "100"], r"'bins'.*allowed: \[2, 32\]"),
    (["IN", "OUT", "--edge-sigma", "nan"], "finite"),
    (["IN", "OUT", "--edge-iterations", "9", "--iterations", "2"], "must not exceed"),
    (["IN", "out.gif"], "unknown extension"),
])
def test_bad_usage(tmp_path, photo_png, args, match):
    subs = {"IN": str(photo_png), "OUT": str(tmp_path / "out.png"), "MISSING": str(tmp_path / "nope.png"),
            "NODIR/out.png": str(tmp_path / "nodir" / "out.png"), "out.gif": str(tmp_path / "out.gif")}
    before = photo_png.read_bytes()
    r = run("run", "abstraction", *[subs.get(a, a) for a in args])
    _assert_one_line_error(r, match)
    assert photo_png.read_bytes() == before
    assert not (tmp_path / "out.png").exists() and not (tmp_path / "nodir").exists()


@pytest.mark.parametrize("spec, match", [("abstractoin", "did you mean 'abstraction'"),
                                         ("abstraction:tone", "did you mean 'toon'")])
def test_unknown_technique_or_preset(tmp_path, photo_png, spec, match):
    r = run("run", spec, photo_png, tmp_path / "out.png")
    _assert_one_line_error(r, match)
    assert not (tmp_path / "out.png").exists()


def test_read_only_output_folder(tmp_path, photo_png):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):  # root ignores permissions: use a folder no one can write
            ro = Path("/proc")
        r = run("run", "abstraction", photo_png, ro / "out.png")
        _assert_one_line_error(r, "cannot write")
        assert not (ro / "out.png").exists()
    finally:
        (tmp_path / "ro").chmod(0o755)


def test_traceback_flag_shows_the_story(tmp_path):
    r = run_cli_subprocess("--traceback", "run", "abstraction", tmp_path / "nope.png",
                           tmp_path / "o.png")
    assert r.code == 1 and "Traceback" in r.err and "no such file" in r.err
    with pytest.raises(brushwork.InputError, match="no such file"):  # in-process: re-raised
        run("--traceback", "run", "abstraction", tmp_path / "nope.png", tmp_path / "o.png")


def test_the_console_script_exits_with_the_code_of_a_bad_usage(tmp_path, photo_png):
    r = run_cli_subprocess("run", "abstraction", photo_png, tmp_path / "out.png", "--bins", "100")
    _assert_one_line_error(r, r"'bins'.*allowed: \[2, 32\]")
    assert not (tmp_path / "out.png").exists()


def test_internal_error_and_interrupt_exit_codes(monkeypatch, photo_png, tmp_path):
    from brushwork.registry import get_technique

    tech = get_technique("abstraction")

    def boom(*a, **k):
        raise RuntimeError("kaputt")

    monkeypatch.setattr(type(tech), "run", boom)
    r = run("run", "abstraction", photo_png, tmp_path / "o.png")
    assert r.code == 1
    assert "internal error" in r.err and "kaputt" in r.err and len(r.err.strip().splitlines()) == 1

    def interrupt(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(type(tech), "run", interrupt)
    r = run("run", "abstraction", photo_png, tmp_path / "o.png")
    assert r.code == 130 and r.err.strip() == "brushwork: interrupted"
    assert not (tmp_path / "o.png").exists()


def test_a_real_sigint_during_the_work_exits_130_and_writes_nothing(photo_png, tmp_path):
    """Ctrl-C as the operating system delivers it (SIGINT to the process, in the middle of the
    technique), through the console script's path: ``main()`` reading sys.argv and exiting."""
    out = tmp_path / "o.png"
    code = ("import os, signal, sys, time\n"
            # what Python installs at start-up unless SIGINT came in ignored (as it does for
            # a job started with & by a non-interactive shell, e.g. a CI runner)
            "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
            "from brushwork.registry import get_technique\n"
            "from brushwork.cli.main import main\n"
            "def interrupted(*a, **k):\n"
            "    os.kill(os.getpid(), signal.SIGINT)\n"
            "    time.sleep(30)  # the signal ends this sleep with KeyboardInterrupt\n"
            "type(get_technique('abstraction')).run = interrupted\n"
            f"sys.argv = ['brushwork', 'run', 'abstraction', {str(photo_png)!r}, {str(out)!r}]\n"
            "main()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 130, r.stderr
    assert r.stderr.strip() == "brushwork: interrupted" and not out.exists()


def test_stroke_technique_writes_svg_and_json(tmp_path, photo_png):
    import xml.etree.ElementTree as ET

    from brushwork.strokes import StrokeSet

    svg, js = tmp_path / "paint.svg", tmp_path / "paint.json"
    assert run("run", "hertzmann:impressionist", photo_png, svg, "--seed", "2").code == 0
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg") and len(root.findall(".//{*}path")) > 50
    assert run("run", "hertzmann:impressionist", photo_png, js, "--seed", "2").code == 0
    strokes = StrokeSet.from_json(js)
    assert len(strokes) == len(root.findall(".//{*}path"))


def test_filter_technique_refuses_vector_output(tmp_path, photo_png):
    r = run("run", "abstraction", photo_png, tmp_path / "out.svg")
    _assert_one_line_error(r, "only stroke techniques write .svg")
    assert not (tmp_path / "out.svg").exists()


def test_a_photo_run_imports_only_what_it_needs(photo_png, tmp_path):
    """Start-up: `run abstraction` on a photo imports neither the other techniques nor the
    video methods (the [video] options are built only for videos, --help and unknown options)."""
    code = ("import sys\nfrom brushwork.cli.main import main\n"
            f"try:\n    main(['-q', 'run', 'abstraction', {str(photo_png)!r}, {str(tmp_path / 'o.png')!r}])\n"
            "except SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.startswith(('brushwork.video.', "
            "'brushwork.strokes.', 'brushwork.filters.'))))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    loaded = set(eval(r.stdout))  # module names (the metrics' flow choices come from video.motion)
    assert "brushwork.filters.abstraction" in loaded and (tmp_path / "o.png").exists()
    for unwanted in ("brushwork.filters.kuwahara", "brushwork.filters.diffusion",
                     "brushwork.strokes.hertzmann", "brushwork.strokes.model",
                     "brushwork.video.temporal", "brushwork.video.flow_blend",
                     "brushwork.video.hays_essa", "brushwork.video.driver"):
        assert unwanted not in loaded, unwanted
