"""Hostile inputs (issue 10, item 5): every one is a clear one-line error with exit code 2, the
input file is unchanged and nothing is left at the output path or beside it (no temporary
file).  Run in-process (helpers.run_cli), a few in a real process."""

from __future__ import annotations

import io
import os
import re
import struct
from pathlib import Path

import numpy as np
import pytest
import skimage.data
from PIL import Image

import brushwork
from brushwork.errors import ParameterError
from brushwork.io.images import write_image
from helpers import run_cli, run_cli_subprocess

LONG = "n" * 300  # longer than any file system's name limit (255 bytes)


@pytest.fixture()
def photo_png(tmp_path) -> Path:
    path = tmp_path / "photo.png"
    write_image(path, skimage.data.astronaut()[100:148, 180:244] / np.float32(255))
    return path


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every regular file in *folder* and its bytes (FIFOs and folders by name only)."""
    return {p.name: (p.read_bytes() if p.is_file() else b"") for p in folder.iterdir()}


def assert_refused(result, folder: Path, before: dict[str, bytes], match: str) -> str:
    """Exit code 2, one line on stderr matching *match*, the folder exactly as it was (inputs
    unchanged, no output, no temporary file)."""
    assert result.code == 2, result
    lines = result.err.strip().splitlines()
    assert len(lines) == 1, result.err
    assert lines[0].startswith("brushwork: error: "), lines[0]
    assert re.search(match, lines[0]), lines[0]
    assert snapshot(folder) == before
    return lines[0]


def assert_fails(folder: Path, match: str, *args) -> str:
    """Run ``brushwork ARGS`` in-process in *folder* and check it is refused cleanly."""
    before = snapshot(folder)
    return assert_refused(run_cli(*args, cwd=folder), folder, before, match)


# --- --config --------------------------------------------------------------------------------


def test_config_files_that_are_no_regular_small_utf8_toml_are_refused(tmp_path, photo_png):
    os.mkfifo(tmp_path / "fifo.toml")                  # would hang a naive reader
    (tmp_path / "big.toml").write_bytes(b"# " + b"x" * (2 << 20))
    (tmp_path / "latin1.toml").write_bytes("bins = 4 # caf\xe9\n".encode("latin-1"))
    (tmp_path / "broken.toml").write_text("bins = = 4\n")
    (tmp_path / "conf.d").mkdir()
    for config, match in [("/dev/zero", "'/dev/zero': not a regular file"),
                          ("fifo.toml", "'fifo.toml': not a regular file"),
                          ("big.toml", "too big for a config file"),
                          ("latin1.toml", "not UTF-8 text"),
                          ("broken.toml", "cannot read config 'broken.toml': .*line 1"),
                          ("missing.toml", "no such file"),
                          ("conf.d", "is a directory|not a regular file")]:
        assert_fails(tmp_path, match, "run", "quantize", photo_png.name, "out.png", "--config",
                     config)


# --- names too long --------------------------------------------------------------------------


def test_file_names_longer_than_the_file_system_allows(tmp_path, photo_png):
    for args, match in [((photo_png.name, f"{LONG}.png"), "cannot write .*: file name too long"),
                        ((f"{LONG}.png", "out.png"), "cannot read .*: file name too long"),
                        ((photo_png.name, f"{LONG}/out.png"),
                         "cannot write .*: file name too long"),
                        ((f"{LONG}.mp4", "out.mp4"), "cannot read .*: file name too long"),
                        ((photo_png.name, f"{LONG}.svg"), "cannot write .*: file name too long")]:
        line = assert_fails(tmp_path, match, "run", "haeberli", *args)
        assert f"({len(LONG) + 4} characters)" in line or "(300 characters)" in line
        assert len(line) < 200                         # the name is shortened in the message
    assert_fails(tmp_path, "cannot read .*: file name too long", "run", "hertzmann",
                 photo_png.name, "out.png", "--emphasis", f"{LONG}.png")


# --- .npy guides -----------------------------------------------------------------------------


def npy_claiming(shape: tuple, real: np.ndarray) -> bytes:
    """The bytes of *real* saved as .npy, with a header that says *shape*."""
    buf = io.BytesIO()
    np.save(buf, real)
    data = buf.getvalue()
    old = f"'shape': {real.shape}, ".encode()
    new = f"'shape': {shape}, ".encode()
    head_len = struct.unpack("<H", data[8:10])[0]
    header = data[10:10 + head_len].replace(old, new)
    header = header.rstrip(b" \n")
    pad = (-(10 + len(header) + 1)) % 64
    header = header + b" " * pad + b"\n"
    return data[:8] + struct.pack("<H", len(header)) + header + data[10 + head_len:]


def test_npy_guides_whose_header_lies_are_refused_before_reading(tmp_path, photo_png):
    real = np.zeros((48, 64), np.float32)
    cases = {"more.npy": (npy_claiming((4800, 6400), real),
                          r"header claims shape \(4800, 6400\) of float32 \(122,880,000 bytes\) "
                          r"but the file holds 12,288 bytes"),
             "fewer.npy": (npy_claiming((4, 6), real), r"claims shape \(4, 6\).*holds 12,288"),
             "huge.npy": (npy_claiming((10 ** 6, 10 ** 6), real),
                          r"claims 1,000,000,000,000 values .*more than a guide may hold"),
             "garbage.npy": (b"\x93NUMPY\x01\x00\xff\xff{'descr'", "not a NumPy .npy array"),
             "text.npy": (b"angles, honestly\n", "not a NumPy .npy array")}
    for name, (content, match) in cases.items():
        (tmp_path / name).write_bytes(content)
        assert_fails(tmp_path, match, "run", "hertzmann", photo_png.name, "out.png",
                     "--orientation", name)
    os.mkfifo(tmp_path / "fifo.npy")
    assert_fails(tmp_path, "'fifo.npy': not a regular file", "run", "hertzmann",
                 photo_png.name, "out.png", "--orientation", "fifo.npy")
    np.save(tmp_path / "names.npy", np.array(["a", "b"]))
    assert_fails(tmp_path, "dtype <U1, expected float angles", "run", "hertzmann",
                 photo_png.name, "out.png", "--orientation", "names.npy")


def test_an_honest_npy_guide_still_works(tmp_path, photo_png):
    np.save(tmp_path / "angles.npy", np.full((48, 64), 0.5, np.float32))
    r = run_cli("-q", "run", "haeberli", photo_png.name, "out.png", "--orientation",
                "angles.npy", cwd=tmp_path)
    assert r.code == 0 and r.err == "", r
    assert (tmp_path / "out.png").is_file()


# --- Pillow's warnings -----------------------------------------------------------------------


def jpeg_with_corrupt_exif() -> bytes:
    """A JPEG whose EXIF says a tag's data lies far beyond its end (Pillow warns)."""
    buf = io.BytesIO()
    Image.fromarray(skimage.data.astronaut()[:48, :48]).save(buf, "JPEG")
    tiff = (b"II*\x00" + struct.pack("<IH", 8, 1) + struct.pack("<HHII", 0x010E, 2, 5000, 400)
            + struct.pack("<I", 0))
    app1 = b"Exif\x00\x00" + tiff
    data = buf.getvalue()
    return data[:2] + b"\xff\xe1" + struct.pack(">H", len(app1) + 2) + app1 + data[2:]


def test_pillow_warnings_never_reach_stderr(tmp_path):
    import warnings

    (tmp_path / "exif.jpg").write_bytes(jpeg_with_corrupt_exif())
    with warnings.catch_warnings(record=True) as seen:  # Pillow warns when it opens this file
        warnings.simplefilter("always")
        Image.open(tmp_path / "exif.jpg").getexif()
    assert any("Skipping tag" in str(w.message) for w in seen)
    r = run_cli("run", "quantize", "exif.jpg", "out.png", cwd=tmp_path)
    assert r.code == 0 and r.err.strip() == "wrote out.png", r.err
    r = run_cli("-q", "run", "quantize", "exif.jpg", "out.png", cwd=tmp_path)
    assert r.code == 0 and r.err == "", r.err


def test_pillow_warnings_never_reach_stderr_of_a_real_process(tmp_path):
    (tmp_path / "exif.jpg").write_bytes(jpeg_with_corrupt_exif())
    r = run_cli_subprocess("-q", "run", "quantize", "exif.jpg", "out.png", cwd=tmp_path)
    assert r.code == 0 and r.err == "", r.err
    assert (tmp_path / "out.png").is_file()


def png_claiming(width: int, height: int) -> bytes:
    import zlib

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 16))
            + chunk(b"IEND", b""))


def test_a_decompression_bomb_is_our_one_line_error_not_pillows_warning(tmp_path):
    (tmp_path / "bomb.png").write_bytes(png_claiming(12000, 10000))  # Pillow warns above 89 MP
    assert_fails(tmp_path, r"12000 x 10000 = 120,000,000 pixels exceeds the limit of "
                 r"100,000,000", "run", "quantize", "bomb.png", "out.png")


# --- formats named for what they are ---------------------------------------------------------


def gif(path: Path, frames: int) -> None:
    pics = [Image.fromarray(np.roll(skimage.data.astronaut()[:40, :48], 3 * i, axis=1))
            for i in range(frames)]
    pics[0].save(path, save_all=frames > 1, append_images=pics[1:], duration=40, loop=0)


def test_a_still_gif_is_an_unsupported_image_format(tmp_path):
    gif(tmp_path / "still.gif", 1)
    (tmp_path / "disguised.png").write_bytes((tmp_path / "still.gif").read_bytes())
    for name in ("still.gif", "disguised.png"):
        for out in ("out.png", "out.mp4"):
            line = assert_fails(tmp_path, f"cannot read '{name}': GIF is not a supported image "
                                r"format \(use PNG, JPEG, TIFF, WebP or BMP\)", "run",
                                "quantize", name, out)
            assert "video" not in line


def test_an_animated_gif_is_a_video_and_says_so_when_written_as_a_picture(tmp_path):
    gif(tmp_path / "anim.gif", 3)
    assert_fails(tmp_path, r"cannot write 'out.png': 'anim.gif' is an animated GIF, rendered "
                 r"as a video \(GIF is not a supported image format\); write a video \(.mp4",
                 "run", "quantize", "anim.gif", "out.png")
    (tmp_path / "frames").mkdir()
    r = run_cli("-q", "run", "quantize", "anim.gif", "frames", "--temporal", "per-frame",
                cwd=tmp_path)
    assert r.code == 0, r.err
    assert len(list((tmp_path / "frames").glob("*.png"))) == 3


def test_a_negative_bmp_size_is_a_corrupt_header_not_four_billion_pixels(tmp_path):
    write_image(tmp_path / "ok.bmp", skimage.data.astronaut()[:40, :50] / np.float32(255))
    data = bytearray((tmp_path / "ok.bmp").read_bytes())
    top_down = bytearray(data)
    data[18:22] = struct.pack("<i", -160)
    (tmp_path / "neg.bmp").write_bytes(bytes(data))
    line = assert_fails(tmp_path, r"cannot read 'neg.bmp': corrupt BMP header \(width -160, "
                        r"height 40\)", "run", "quantize", "neg.bmp", "out.png")
    assert "4294967" not in line
    data[18:22], data[22:26] = struct.pack("<i", 50), struct.pack("<i", 0)
    (tmp_path / "flat.bmp").write_bytes(bytes(data))
    assert_fails(tmp_path, r"corrupt BMP header \(width 50, height 0\)", "run", "quantize",
                 "flat.bmp", "out.png")
    top_down[22:26] = struct.pack("<i", -40)         # a negative height is a top-down BMP
    (tmp_path / "top-down.bmp").write_bytes(bytes(top_down))
    r = run_cli("-q", "run", "quantize", "top-down.bmp", "out.png", cwd=tmp_path)
    assert r.code == 0, r.err


def test_hostile_tiff_headers_are_corrupt_tiffs(tmp_path):
    head = b"II*\x00" + struct.pack("<IH", 8, 2)
    cases = {"count.tif": head + struct.pack("<HHII", 256, 4, 10 ** 9, 8) + b"\0" * 40,
             "offset.tif": b"II*\x00" + struct.pack("<I", 10 ** 8) + b"\0" * 40,
             "sizeless.tif": head + struct.pack("<HHII", 258, 3, 1, 8) * 2 + b"\0" * 40}
    for name, content in cases.items():
        (tmp_path / name).write_bytes(content)
        assert_fails(tmp_path, f"cannot read '{name}': corrupt or truncated TIFF data", "run",
                     "quantize", name, "out.png")


def test_hdr_float_tiff_and_a_depth_the_output_cannot_hold(tmp_path, photo_png):
    import cv2

    (tmp_path / "hdr.tif").write_bytes(cv2.imencode(".tiff", np.full((8, 8, 3), 7.0,
                                                                     np.float32))[1].tobytes())
    assert_fails(tmp_path, r"float samples lie in \[7, 7\]; expected \[0, 1\]", "run",
                 "quantize", "hdr.tif", "out.png")
    (tmp_path / "deep.toml").write_text('[output]\ndepth = "16"\n')
    assert_fails(tmp_path, r"cannot write 'out.jpg': JPEG stores 8 bits; depth 16 needs "
                 r"\.png or \.tif", "run", "quantize", photo_png.name, "out.jpg", "--config",
                 "deep.toml")
    assert_fails(tmp_path, r"output depth 16 applies to pictures", "run", "haeberli",
                 photo_png.name, "out.svg", "--config", "deep.toml")


# --- the Python API --------------------------------------------------------------------------


def test_stylize_without_a_technique_name_is_a_parameter_error():
    img = np.zeros((16, 16, 3), np.float32)
    with pytest.raises(ParameterError, match=r"spec must be a technique name such as "
                                             r"'abstraction' or 'abstraction:toon', got None$"):
        brushwork.stylize(img, None)
    with pytest.raises(ParameterError, match=r"got a ndarray \(the image comes first\)$"):
        brushwork.stylize("abstraction", img)
    with pytest.raises(ParameterError, match="got ''"):
        brushwork.stylize(img, "")


# --- a real process --------------------------------------------------------------------------


def test_hostile_inputs_in_a_real_process(tmp_path, photo_png):
    gif(tmp_path / "still.gif", 1)
    for args, match in [(("still.gif", "out.png"), "GIF is not a supported image format"),
                        ((photo_png.name, "out.png", "--config", "/dev/zero"),
                         "not a regular file"),
                        ((photo_png.name, f"{LONG}.png"), "file name too long")]:
        before = snapshot(tmp_path)
        r = run_cli_subprocess("run", "quantize", *args, cwd=tmp_path)
        assert_refused(r, tmp_path, before, match)
