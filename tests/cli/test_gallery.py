"""`brushwork gallery`: every preset of the chosen techniques, pictures and an index page."""

from __future__ import annotations

from brushwork.io.images import read_image
from brushwork.registry import get_technique
from helpers import run_cli as run


def test_gallery_renders_every_preset_with_an_index(tmp_path):
    out = tmp_path / "gallery"
    r = run("-q", "gallery", "--out", out, "--only", "quantize,litwinowicz", "--width", 80,
            "--photo", "coffee")
    assert r.code == 0, r.err
    page = (out / "index.html").read_text()
    for name in ("quantize", "litwinowicz"):
        specs = [name] + [f"{name}:{p}" for p in get_technique(name).presets]
        for spec in specs:
            pic = out / (spec.replace(":", "--") + ".jpg")
            assert read_image(pic).shape == (53, 80, 3), spec  # coffee is 400 x 600
            assert f"<b>{spec}</b>" in page and pic.name in page
    assert read_image(out / "input.jpg").shape == (53, 80, 3)


def test_gallery_refuses_an_unknown_technique_before_any_work(tmp_path):
    r = run("gallery", "--out", tmp_path / "g", "--only", "kuwahra")
    assert r.code == 2 and r.err.count("\n") == 1 and "kuwahara" in r.err
    assert not (tmp_path / "g").exists()
