"""Defaults and options a user expects of `brushwork` (issue 10, item 4): the same command gives
the same picture, global options anywhere, booleans in the form `show` prints them, `run` alone
is a usage error, `--` ends the options, the gallery on the user's own picture."""

from __future__ import annotations

import re

import numpy as np
import pytest

from brushwork.io.images import read_image, write_image
from helpers import run_cli as run


@pytest.fixture()
def small_png(tmp_path):
    from helpers import photo

    return write_image(tmp_path / "photo.png", photo()[::2, ::2])


# ------------------------------------------------------------------ seeds

@pytest.mark.parametrize("spec", ["hertzmann:impressionist", "haeberli"])
def test_the_same_command_gives_the_same_png_and_svg_byte_for_byte(tmp_path, small_png, spec):
    for ext in ("png", "svg"):
        a, b = tmp_path / f"a.{ext}", tmp_path / f"b.{ext}"
        assert run("-q", "run", spec, small_png, a).code == 0
        assert run("-q", "run", spec, small_png, b).code == 0
        assert a.read_bytes() == b.read_bytes(), ext


def test_the_default_seed_is_0(tmp_path, small_png):
    assert run("-q", "run", "haeberli", small_png, tmp_path / "default.svg").code == 0
    assert run("-q", "run", "haeberli", small_png, tmp_path / "zero.svg", "--seed", 0).code == 0
    assert (tmp_path / "default.svg").read_bytes() == (tmp_path / "zero.svg").read_bytes()


def test_seed_random_differs_and_prints_the_seed_to_repeat_the_run(tmp_path, small_png):
    seeds = []
    for name in ("r1.svg", "r2.svg"):
        r = run("run", "haeberli", small_png, tmp_path / name, "--seed", "random")
        assert r.code == 0, r.err
        found = re.findall(r"^seed (\d+)$", r.err, flags=re.M)
        assert len(found) == 1, r.err
        seeds.append(int(found[0]))
    assert seeds[0] != seeds[1]
    assert (tmp_path / "r1.svg").read_bytes() != (tmp_path / "r2.svg").read_bytes()
    # the printed seed repeats the run
    assert run("-q", "run", "haeberli", small_png, tmp_path / "again.svg",
               "--seed", seeds[0]).code == 0
    assert (tmp_path / "again.svg").read_bytes() == (tmp_path / "r1.svg").read_bytes()
    r = run("-q", "run", "haeberli", small_png, tmp_path / "quiet.svg", "--seed", "random")
    assert r.code == 0 and r.err == ""  # -q: silent


def test_a_config_seed_is_kept_when_no_seed_option_is_given(tmp_path, small_png):
    cfg = tmp_path / "look.toml"
    cfg.write_text("seed = 7\n")
    report = tmp_path / "report.json"
    assert run("-q", "run", "haeberli", small_png, tmp_path / "c.png", "--config", cfg,
               "--report", report).code == 0
    import json

    assert json.loads(report.read_text())["request"]["seed"] == 7
    assert run("-q", "run", "haeberli", small_png, tmp_path / "d.png", "--config", cfg,
               "--seed", 3, "--report", report).code == 0
    assert json.loads(report.read_text())["request"]["seed"] == 3  # the option wins


@pytest.mark.parametrize("bad", ["-1", "lucky", "1.5"])
def test_a_bad_seed_is_one_line_naming_random(tmp_path, small_png, bad):
    r = run("run", "haeberli", small_png, tmp_path / "o.png", "--seed", bad)
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and "random" in r.err
    assert not (tmp_path / "o.png").exists()


# ------------------------------------------------------------------ global options anywhere

@pytest.mark.parametrize("where", ["front", "after-command", "end"])
def test_quiet_works_anywhere_on_the_command_line(tmp_path, small_png, where):
    out = tmp_path / "o.png"
    args = {"front": ["-q", "run", "quantize", small_png, out],
            "after-command": ["run", "-q", "quantize", small_png, out],
            "end": ["run", "quantize", small_png, out, "--quiet"]}[where]
    r = run(*args)
    assert r.code == 0 and r.err == "", r.err
    assert out.exists()


def test_traceback_works_at_the_end_too(tmp_path):
    import brushwork

    with pytest.raises(brushwork.InputError, match="no such file"):
        run("run", "abstraction", tmp_path / "nope.png", tmp_path / "o.png", "--traceback")


def test_global_options_after_double_dash_are_arguments(tmp_path, small_png):
    r = run("run", "quantize", small_png, "--", "-q", cwd=tmp_path)  # OUTPUT is named -q
    assert r.code == 2 and "'-q'" in r.err and "extension" in r.err, r.err


# ------------------------------------------------------------------ booleans

@pytest.mark.parametrize("given, want", [
    (["--edges"], True), (["--no-edges"], False), (["--edges", "false"], False),
    (["--edges", "true"], True), (["--edges", "no"], False), (["--edges", "YES"], True),
    (["--edges=0"], False), (["--edges=1"], True)])
def test_a_boolean_takes_the_flag_form_and_the_values_show_prints(tmp_path, small_png, given,
                                                                   want):
    report = tmp_path / "r.json"
    r = run("-q", "run", "abstraction", small_png, tmp_path / "o.png", *given, "--report", report)
    assert r.code == 0, r.err
    import json

    assert json.loads(report.read_text())["request"]["params"]["edges"] is want


def test_show_prints_boolean_values_the_command_takes(tmp_path, small_png):
    r = run("show", "hertzmann")
    row = next(line for line in r.out.splitlines() if "--brush-texture" in line)
    cells = [c.strip() for c in row.split("│")]
    assert "true, false" in cells and ("true" in cells or "false" in cells)  # default as taken
    for value in ("true", "false"):
        r = run("-q", "run", "hertzmann", small_png, tmp_path / f"{value}.png",
                "--brush-texture", value)
        assert r.code == 0, r.err
    flat, textured = read_image(tmp_path / "false.png"), read_image(tmp_path / "true.png")
    assert np.abs(flat - textured).max() > 0.05  # the value did something


def test_a_boolean_with_a_bad_value_is_one_line(tmp_path, small_png):
    r = run("run", "abstraction", small_png, tmp_path / "o.png", "--edges=maybe")
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1
    assert "true or false" in r.err and "--no-edges" in r.err


def test_a_boolean_before_the_paths_does_not_eat_them(tmp_path, small_png):
    out = tmp_path / "o.png"
    assert run("-q", "run", "abstraction", "--no-edges", small_png, out).code == 0
    assert out.exists()


# ------------------------------------------------------------------ run alone, and --

def test_run_alone_is_a_usage_error_with_the_usage_like_brushwork_alone():
    for args in ([], ["run"]):
        r = run(*args)
        assert r.code == 2, args
        assert r.err.startswith("Usage: brushwork"), r.err
    assert run("run", "--help").code == 0


def test_double_dash_ends_the_options_for_a_file_named_like_one(tmp_path, small_png):
    dashed = tmp_path / "-x.png"
    dashed.write_bytes(small_png.read_bytes())
    out = tmp_path / "-out.png"
    r = run("-q", "run", "quantize", "--bins", "4", "--", "-x.png", "-out.png", cwd=tmp_path)
    assert r.code == 0, r.err
    assert out.exists()
    r = run("-q", "run", "quantize", "-x.png", "o.png", cwd=tmp_path)  # without --: an option
    assert r.code == 2 and "-- -x.png" in r.err and len(r.err.strip().splitlines()) == 1


# ------------------------------------------------------------------ gallery on your own picture

def test_gallery_input_renders_the_users_picture(tmp_path):
    from helpers import photo

    own = write_image(tmp_path / "mine.png", photo())  # 160 x 128
    out = tmp_path / "g"
    r = run("-q", "gallery", "--input", own, "--out", out, "--only", "quantize", "--width", 80)
    assert r.code == 0, r.err
    assert read_image(out / "input.jpg").shape == (64, 80, 3)
    want = read_image(own)
    assert np.abs(read_image(out / "input.jpg")[::4, ::4] - want[::8, ::8]).mean() < 0.08
    page = (out / "index.html").read_text()
    assert "mine.png" in page and "quantize:sharp" in page
    # a picture narrower than --width keeps its size
    r = run("-q", "gallery", "--input", own, "--out", tmp_path / "g2", "--only", "quantize")
    assert r.code == 0 and read_image(tmp_path / "g2" / "input.jpg").shape == (128, 160, 3)


def test_gallery_input_and_photo_together_is_a_usage_error(tmp_path):
    r = run("gallery", "--input", tmp_path / "x.png", "--photo", "coffee", "--out", tmp_path / "g")
    assert r.code == 2 and "--input" in r.err and not (tmp_path / "g").exists()


def test_gallery_input_missing_is_one_line(tmp_path):
    r = run("gallery", "--input", tmp_path / "nope.png", "--out", tmp_path / "g",
            "--only", "quantize")
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and "no such file" in r.err
