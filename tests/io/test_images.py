"""Tests of brushwork.io.images: formats, bit depths, alpha, orientation, limits, bad files,
atomic writes."""

from __future__ import annotations

import errno
import io
import os
import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest
import skimage.data
from PIL import Image, ImageFile

from brushwork.errors import InputError
from brushwork.io import images
from brushwork.io.images import (
    DEFAULT_MAX_PIXELS,
    is_image_file,
    read_image,
    sniff_format,
    write_image,
)

# --- fixtures ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def rgb8() -> np.ndarray:
    """A small real photo whose values are exact multiples of 1/255."""
    return (skimage.data.astronaut()[100:148, 180:244] / 255.0).astype(np.float32)


@pytest.fixture(scope="module")
def gray8() -> np.ndarray:
    coffee = skimage.data.coffee()[150:190, 250:306].astype(np.float32)
    return (np.round(coffee @ np.float32([0.2126, 0.7152, 0.0722])) / 255.0).astype(np.float32)


@pytest.fixture(scope="module")
def alpha8() -> np.ndarray:
    """A ramp alpha of 48 x 64, multiples of 1/255."""
    return (np.add.outer(np.arange(48), np.arange(64)) * 2 % 256 / 255.0).astype(np.float32)


@pytest.fixture(scope="module")
def rgb16() -> np.ndarray:
    """uint16 RGB with values that 8 bits cannot hold (1000, 1001, ... / 65535)."""
    base = np.arange(30 * 20, dtype=np.uint16).reshape(20, 30) + 1000
    return np.dstack([base, base + 7, 65535 - base])


def one_line_naming(exc: pytest.ExceptionInfo, path) -> None:
    msg = str(exc.value)
    assert "\n" not in msg and "\r" not in msg
    assert Path(path).name in msg


def png_chunks(data: bytes) -> list[bytes]:
    kinds, pos = [], 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kinds.append(data[pos + 4:pos + 8])
        pos += 12 + length
    return kinds


def chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def png_claiming(width: int, height: int) -> bytes:
    """A valid-looking PNG whose IHDR claims width x height RGB pixels, with a tiny IDAT."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 16))
            + chunk(b"IEND", b""))


# --- round trips ---------------------------------------------------------------------------


@pytest.mark.parametrize("ext", [".png", ".tif", ".tiff", ".bmp"])
@pytest.mark.parametrize("kind", ["gray", "rgb"])
def test_lossless_roundtrip_is_exact(tmp_path, ext, kind, rgb8, gray8):
    img = rgb8 if kind == "rgb" else gray8
    out = write_image(tmp_path / f"x{ext}", img)
    assert out == tmp_path / f"x{ext}"
    back = read_image(out)
    assert back.dtype == np.float32 and back.flags.c_contiguous
    np.testing.assert_array_equal(back, img)


@pytest.mark.parametrize("ext", [".jpg", ".jpeg", ".webp"])
@pytest.mark.parametrize("kind", ["gray", "rgb"])
def test_lossy_roundtrip_within_tolerance(tmp_path, ext, kind, rgb8, gray8):
    img = rgb8 if kind == "rgb" else gray8
    back = read_image(write_image(tmp_path / f"x{ext}", img, quality=95))
    assert back.dtype == np.float32
    if ext == ".webp" and kind == "gray":  # WebP has no gray mode
        img = np.repeat(img[..., None], 3, axis=2)
    assert back.shape == img.shape
    assert np.abs(back - img).mean() < 0.02
    low = read_image(write_image(tmp_path / f"low{ext}", img, quality=5))
    assert np.abs(low - img).mean() > np.abs(back - img).mean()  # quality is honoured


def test_format_is_sniffed_not_taken_from_extension(tmp_path, rgb8):
    png = write_image(tmp_path / "x.png", rgb8)
    disguised = tmp_path / "holiday.jpg"
    disguised.write_bytes(png.read_bytes())
    assert sniff_format(disguised) == "png"
    np.testing.assert_array_equal(read_image(disguised), rgb8)


def test_float64_accepted_int_refused_input_untouched(tmp_path, rgb8):
    img64 = rgb8.astype(np.float64)
    before = img64.copy()
    np.testing.assert_array_equal(read_image(write_image(tmp_path / "a.png", img64)), rgb8)
    np.testing.assert_array_equal(img64, before)
    with pytest.raises(InputError, match="dtype uint8.*as_float32") as exc:
        write_image(tmp_path / "b.png", (rgb8 * 255).astype(np.uint8))
    one_line_naming(exc, "b.png")
    assert not (tmp_path / "b.png").exists()


# --- alpha, palette, CMYK, 1-bit -----------------------------------------------------------


@pytest.mark.parametrize("ext", [".png", ".tif", ".webp"])
def test_rgba_alpha_returned(tmp_path, ext, rgb8, alpha8):
    out = write_image(tmp_path / f"x{ext}", rgb8, alpha=alpha8)
    image, alpha = read_image(out, with_alpha=True)
    assert image.shape == rgb8.shape and alpha.shape == alpha8.shape
    assert alpha.dtype == np.float32
    tol = 0.02 if ext == ".webp" else 0
    assert np.abs(alpha - alpha8).max() <= tol
    assert read_image(out).shape == rgb8.shape  # alpha dropped without with_alpha


def test_gray_alpha_and_no_alpha(tmp_path, gray8, alpha8):
    la = write_image(tmp_path / "la.png", gray8, alpha=alpha8[:40, :56])
    image, alpha = read_image(la, with_alpha=True)
    assert image.shape == (40, 56) and alpha.shape == (40, 56)
    np.testing.assert_array_equal(alpha, alpha8[:40, :56])
    plain = write_image(tmp_path / "plain.png", gray8)
    result = read_image(plain, with_alpha=True)
    assert result.alpha is None and result.image.shape == gray8.shape


def test_palette_with_and_without_transparency(tmp_path):
    idx = np.array([[0, 1, 2, 1], [2, 2, 0, 1]], dtype=np.uint8)
    pal = [255, 0, 0, 0, 128, 0, 10, 20, 250]
    im = Image.fromarray(idx, "P")
    im.putpalette(pal)
    im.save(tmp_path / "p.png")
    lut = np.array(pal, dtype=np.float32).reshape(3, 3) / 255
    np.testing.assert_allclose(read_image(tmp_path / "p.png"), lut[idx])
    im.save(tmp_path / "pt.png", transparency=1)
    image, alpha = read_image(tmp_path / "pt.png", with_alpha=True)
    np.testing.assert_allclose(image, lut[idx])
    np.testing.assert_array_equal(alpha, (idx != 1).astype(np.float32))
    gray = Image.fromarray(idx, "P")
    gray.putpalette([0, 0, 0, 128, 128, 128, 255, 255, 255])
    gray.save(tmp_path / "pg.png")
    assert read_image(tmp_path / "pg.png").ndim == 2  # a gray palette gives a gray image
    gray.save(tmp_path / "pgt.png", transparency=2)
    image, alpha = read_image(tmp_path / "pgt.png", with_alpha=True)
    assert image.ndim == 2
    np.testing.assert_array_equal(alpha, (idx != 2).astype(np.float32))


def test_cmyk_jpeg_becomes_rgb(tmp_path, rgb8):
    Image.fromarray((rgb8 * 255).astype(np.uint8)).convert("CMYK").save(
        tmp_path / "c.jpg", quality=95)
    with Image.open(tmp_path / "c.jpg") as im:
        assert im.mode == "CMYK"
    back = read_image(tmp_path / "c.jpg")
    assert back.shape == rgb8.shape
    assert np.abs(back - rgb8).mean() < 0.03


@pytest.mark.parametrize("ext", [".png", ".tif", ".bmp"])
def test_one_bit(tmp_path, ext):
    bits = (np.indices((9, 13)).sum(axis=0) % 3 == 0)
    Image.fromarray(bits).convert("1").save(tmp_path / f"b{ext}")
    back = read_image(tmp_path / f"b{ext}")
    assert back.ndim == 2
    np.testing.assert_array_equal(back, bits.astype(np.float32))


# --- EXIF orientation ----------------------------------------------------------------------


def marked(h: int = 40, w: int = 60) -> np.ndarray:
    """Gray image, black with a white top-left quadrant."""
    a = np.zeros((h, w), np.uint8)
    a[: h // 2, : w // 2] = 255
    return a


@pytest.mark.parametrize("orientation, corner", [(6, (0, -1)), (8, (-1, 0)), (3, (-1, -1))])
def test_exif_orientation_jpeg(tmp_path, orientation, corner):
    exif = Image.Exif()
    exif[0x0112] = orientation
    Image.fromarray(marked()).save(tmp_path / "o.jpg", exif=exif.tobytes(), quality=95)
    back = read_image(tmp_path / "o.jpg")
    assert back.shape == ((60, 40) if orientation in (6, 8) else (40, 60))
    assert back[corner] > 0.9  # the white quadrant moved there (6 = rotate 90 clockwise)
    assert back[0, 0] < 0.1


def exif_chunk(orientation: int) -> bytes:
    exif = Image.Exif()
    exif[0x0112] = orientation
    return chunk(b"eXIf", exif.tobytes())


@pytest.mark.parametrize("bit_depth", [8, 16])
def test_exif_orientation_png(tmp_path, bit_depth):
    data = write_image(tmp_path / "o.png", marked() / 255.0, bit_depth=bit_depth).read_bytes()
    end_of_ihdr = 8 + 25
    (tmp_path / "o.png").write_bytes(data[:end_of_ihdr] + exif_chunk(8) + data[end_of_ihdr:])
    back = read_image(tmp_path / "o.png")
    assert back.shape == (60, 40)
    assert back[-1, 0] == 1.0 and back[0, 0] == 0.0  # 8 = rotate 90 counter-clockwise


@pytest.mark.parametrize("orientation", range(1, 9))
def test_exif_orientation_tiff_all_eight(tmp_path, orientation):
    """Agrees with Pillow's transposes (Pillow 13's own TIFF loader gets 5-8 wrong)."""
    a = (np.arange(6 * 10, dtype=np.uint8).reshape(6, 10) * 4)
    Image.fromarray(a).save(tmp_path / "o.tif", tiffinfo={274: orientation})
    method = {2: Image.Transpose.FLIP_LEFT_RIGHT, 3: Image.Transpose.ROTATE_180,
              4: Image.Transpose.FLIP_TOP_BOTTOM, 5: Image.Transpose.TRANSPOSE,
              6: Image.Transpose.ROTATE_270, 7: Image.Transpose.TRANSVERSE,
              8: Image.Transpose.ROTATE_90}.get(orientation)
    expected = np.asarray(Image.fromarray(a).transpose(method) if method is not None else Image.fromarray(a))
    np.testing.assert_array_equal(read_image(tmp_path / "o.tif"), expected / np.float32(255))


def test_exif_orientation_16_bit_tiff(tmp_path):
    a = marked().astype(np.uint16) * 257
    a[a == 0] = 1000
    Image.fromarray(a).save(tmp_path / "o.tif", tiffinfo={274: 6})
    back = read_image(tmp_path / "o.tif")
    assert back.shape == (60, 40)
    assert back[0, -1] == 1.0 and abs(back[0, 0] - 1000 / 65535) < 1e-6


# --- 16 bits -------------------------------------------------------------------------------


@pytest.mark.parametrize("ext", [".png", ".tif"])
def test_16_bit_files_keep_their_precision(tmp_path, ext, rgb16):
    ok, buf = cv2.imencode(ext, rgb16[..., ::-1])  # written by OpenCV, in BGR order
    assert ok
    (tmp_path / f"d{ext}").write_bytes(buf.tobytes())
    back = read_image(tmp_path / f"d{ext}")
    truth = rgb16 / 65535.0
    assert np.abs(back - truth).max() < 1e-6
    assert np.abs(np.round(truth * 255) / 255 - truth).max() > 1e-3  # 8 bits would not do


@pytest.mark.parametrize("ext", [".png", ".tif"])
@pytest.mark.parametrize("kind", ["gray", "rgb", "gray+alpha", "rgb+alpha"])
def test_write_16_bit_roundtrip(tmp_path, ext, kind, rgb16):
    img = (rgb16 / 65535.0).astype(np.float32)
    img = img[..., 0] if kind.startswith("gray") else img
    alpha = img.reshape(20, 30, -1)[..., -1] if "alpha" in kind else None
    out = write_image(tmp_path / f"w{ext}", img, alpha=alpha, bit_depth=16)
    image, back_alpha = read_image(out, with_alpha=True)
    if kind == "gray+alpha":  # stored as RGBA: OpenCV writes no 16-bit gray+alpha
        image = image[..., 0]
    assert np.abs(image - img).max() < 1e-4
    if alpha is not None:
        assert np.abs(back_alpha - alpha).max() < 1e-4
    else:
        assert back_alpha is None


def test_float32_gray_tiff(tmp_path):
    f = np.linspace(0, 1, 35, dtype=np.float32).reshape(5, 7)
    (tmp_path / "f.tif").write_bytes(cv2.imencode(".tiff", f)[1].tobytes())
    np.testing.assert_array_equal(read_image(tmp_path / "f.tif"), f)
    (tmp_path / "hdr.tif").write_bytes(cv2.imencode(".tiff", f * 4)[1].tobytes())
    with pytest.raises(InputError, match=r"hdr\.tif.*expected \[0, 1\]"):
        read_image(tmp_path / "hdr.tif")


# --- bad files -----------------------------------------------------------------------------


def test_bad_files_are_one_line_input_errors(tmp_path, rgb8):
    cases = {"text.png": (b"hello, I am text\n", "not a supported image .PNG, JPEG"),
             "empty.jpg": (b"", "empty file"),
             "gif.png": (b"GIF89a" + b"\0" * 40, "not a supported image")}
    for name, (content, pattern) in cases.items():
        (tmp_path / name).write_bytes(content)
        with pytest.raises(InputError, match=pattern) as exc:
            read_image(tmp_path / name)
        one_line_naming(exc, name)
        assert (tmp_path / name).read_bytes() == content
    with pytest.raises(InputError, match="no such file") as exc:
        read_image(tmp_path / "missing.png")
    one_line_naming(exc, "missing.png")
    (tmp_path / "dir.png").mkdir()
    with pytest.raises(InputError, match="is a folder") as exc:
        read_image(tmp_path / "dir.png")
    one_line_naming(exc, "dir.png")
    os.mkfifo(tmp_path / "pipe.png")  # would block a naive reader forever
    with pytest.raises(InputError, match="pipe.png': not a regular file"):
        read_image(tmp_path / "pipe.png")


@pytest.mark.parametrize("ext, bit_depth", [(".png", 8), (".jpg", 8), (".tif", 8), (".webp", 8),
                                            (".bmp", 8), (".png", 16), (".tif", 16)])
def test_truncated_files(tmp_path, ext, bit_depth):
    photo = (skimage.data.astronaut()[:128, :128] / 255.0).astype(np.float32)
    full = write_image(tmp_path / f"full{ext}", photo, bit_depth=bit_depth).read_bytes()
    cut = tmp_path / f"cut{ext}"
    cut.write_bytes(full[: len(full) // 2])
    with pytest.raises(InputError, match="corrupt or truncated") as exc:
        read_image(cut)
    one_line_naming(exc, cut.name)
    assert cut.read_bytes() == full[: len(full) // 2]


def test_truncated_jpeg_refused_even_if_pillow_told_to_load_truncated(tmp_path, monkeypatch):
    photo = (skimage.data.chelsea()[:96, :96] / 255.0).astype(np.float32)
    data = write_image(tmp_path / "a.jpg", photo).read_bytes()
    (tmp_path / "cut.jpg").write_bytes(data[: len(data) // 2])
    monkeypatch.setattr(ImageFile, "LOAD_TRUNCATED_IMAGES", True)
    with pytest.raises(InputError, match="corrupt or truncated JPEG"):
        read_image(tmp_path / "cut.jpg")
    assert ImageFile.LOAD_TRUNCATED_IMAGES is True  # restored


def test_huge_header_refused_before_decoding(tmp_path, monkeypatch):
    bomb = tmp_path / "bomb.png"
    bomb.write_bytes(png_claiming(60000, 60000))

    def no_decoding(*args, **kwargs):
        raise AssertionError("decoded")

    monkeypatch.setattr(ImageFile.ImageFile, "load", no_decoding)
    monkeypatch.setattr(cv2, "imdecode", no_decoding)
    with pytest.raises(InputError, match=r"60000 x 60000 .*limit of 100,000,000.*max_pixels=") \
            as exc:
        read_image(bomb)
    one_line_naming(exc, "bomb.png")
    assert DEFAULT_MAX_PIXELS == 100_000_000


def test_pixel_limit_argument_and_environment(tmp_path, monkeypatch, rgb8):
    out = write_image(tmp_path / "x.png", rgb8)  # 48 x 64 = 3072 pixels
    with pytest.raises(InputError, match="limit of 3,071"):
        read_image(out, max_pixels=3071)
    assert read_image(out, max_pixels=3072).shape == rgb8.shape
    monkeypatch.setenv("BRUSHWORK_MAX_PIXELS", "1000")
    with pytest.raises(InputError, match="limit of 1,000.*BRUSHWORK_MAX_PIXELS"):
        read_image(out)
    assert read_image(out, max_pixels=5000).shape == rgb8.shape  # the argument wins
    monkeypatch.setenv("BRUSHWORK_MAX_PIXELS", "lots")
    with pytest.raises(InputError, match="BRUSHWORK_MAX_PIXELS='lots' is not an integer"):
        read_image(out)
    with pytest.raises(InputError, match="max_pixels must be a positive integer"):
        read_image(out, max_pixels=0)


def test_pillow_bomb_check_replaced_by_ours_and_restored(tmp_path, monkeypatch, rgb8):
    out = write_image(tmp_path / "x.png", rgb8)
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 100)  # Pillow alone would raise
    with pytest.raises(Image.DecompressionBombError, match="exceeds limit of 200 pixels"):
        Image.open(out)
    np.testing.assert_array_equal(read_image(out), rgb8)
    assert Image.MAX_IMAGE_PIXELS == 100


def test_concurrent_reads_restore_pillow_globals(tmp_path, rgb8):
    from concurrent.futures import ThreadPoolExecutor

    paths = [write_image(tmp_path / f"{i}.png", rgb8 * (i / 8)) for i in range(8)]
    def settings():
        return (Image.MAX_IMAGE_PIXELS, ImageFile.LOAD_TRUNCATED_IMAGES,
                cv2.utils.logging.getLogLevel())

    before = settings()
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(read_image, paths * 4))
    for i, back in enumerate(results):
        np.testing.assert_array_equal(back, read_image(paths[i % 8]))
    assert settings() == before


def test_sniff_format_and_is_image_file(tmp_path, rgb8):
    for ext, name in [(".png", "png"), (".jpg", "jpeg"), (".tif", "tiff"), (".webp", "webp"),
                      (".bmp", "bmp")]:
        out = write_image(tmp_path / f"x{ext}", rgb8)
        assert sniff_format(out) == name
        assert sniff_format(out.read_bytes()[:16]) == name
        assert is_image_file(out)
    (tmp_path / "t.png").write_text("not an image")
    assert sniff_format(b"RIFF\0\0\0\0AVI LIST") is None  # a RIFF video is not WebP
    assert not is_image_file(tmp_path / "t.png")
    assert not is_image_file(tmp_path)
    assert not is_image_file(tmp_path / "missing.png")
    with pytest.raises(InputError, match="missing.png"):
        sniff_format(tmp_path / "missing.png")


# --- writing: refusals ---------------------------------------------------------------------


def test_write_refuses_bad_options(tmp_path, rgb8, alpha8):
    bad = [({"path": "x.gif"}, r"unknown extension '\.gif'; use one of \.png, \.jpg"),
           ({"path": "x.jpg", "bit_depth": 16}, "JPEG cannot store 16 bits"),
           ({"path": "x.png", "bit_depth": 12}, "bit_depth must be 8 or 16"),
           ({"path": "x.jpg", "quality": 0}, "quality must be an integer in 1..100"),
           ({"path": "x.webp", "quality": 101}, "quality"),
           ({"path": "x.jpg", "quality": 9.5}, "quality"),
           ({"path": "x.jpg", "alpha": alpha8}, "JPEG cannot store an alpha channel"),
           ({"path": "x.bmp", "alpha": alpha8}, "BMP cannot store an alpha channel"),
           ({"path": "x.png", "alpha": alpha8[:10]}, r"alpha has shape \(10, 64\)"),
           ({"path": "x.png", "alpha": (alpha8 * 255).astype(np.uint8)}, "alpha has dtype"),
           ({"path": "x.png", "alpha": alpha8 + 2}, r"alpha has values"),
           ({"path": "x.png", "image": rgb8 * 3}, r"image has values")]
    for options in bad:
        kwargs, pattern = dict(options[0]), options[1]
        name = kwargs.pop("path")
        image = kwargs.pop("image", rgb8)
        with pytest.raises(InputError, match=pattern) as exc:
            write_image(tmp_path / name, image, **kwargs)
        one_line_naming(exc, name)
    assert list(tmp_path.iterdir()) == []


def test_write_refuses_its_input_and_bad_places(tmp_path, rgb8):
    src = write_image(tmp_path / "in.png", rgb8)
    original = src.read_bytes()
    (tmp_path / "sub").mkdir()
    (tmp_path / "link.png").symlink_to(src)
    for same in [src, tmp_path / "sub" / ".." / "in.png", tmp_path / "link.png"]:
        with pytest.raises(InputError, match="output path is the input") as exc:
            write_image(same, rgb8 * 0.5, source=src)
        one_line_naming(exc, same)
    with pytest.raises(InputError, match="output path is the input"):
        write_image(src, rgb8, source=[tmp_path / "other.png", str(src)])
    assert src.read_bytes() == original
    with pytest.raises(InputError, match=r"folder '.*nowhere' does not exist"):
        write_image(tmp_path / "nowhere" / "x.png", rgb8)
    with pytest.raises(InputError, match="is not a folder"):
        write_image(tmp_path / "in.png" / "x.png", rgb8)
    with pytest.raises(InputError, match="sub.png.*is a folder"):
        (tmp_path / "sub.png").mkdir()
        write_image(tmp_path / "sub.png", rgb8)
    with pytest.raises(InputError, match="file exists .pass overwrite=True"):
        write_image(src, rgb8 * 0.5, overwrite=False)
    assert src.read_bytes() == original
    write_image(src, rgb8 * 0.5)  # overwrite is the default
    assert src.read_bytes() != original


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores folder permissions")
def test_read_only_folder_real(tmp_path, rgb8):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(InputError, match="x.png': permission denied"):
            write_image(folder / "x.png", rgb8)
        assert list(folder.iterdir()) == []
    finally:
        folder.chmod(0o755)


def test_read_only_folder_simulated(tmp_path, monkeypatch, rgb8):
    """As root, folder modes are not enforced: have os.open fail as the kernel would."""
    real_open = os.open

    def denied(path, flags, *args, **kwargs):
        if flags & os.O_CREAT and Path(path).parent == tmp_path:
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", denied)
    with pytest.raises(InputError, match="cannot write '.*x.png': permission denied$") as exc:
        write_image(tmp_path / "x.png", rgb8)
    one_line_naming(exc, "x.png")
    assert list(tmp_path.iterdir()) == []


# --- writing: atomicity, mode, metadata ----------------------------------------------------


def test_failed_write_leaves_nothing_and_keeps_old_file(tmp_path, monkeypatch, rgb8):
    old = write_image(tmp_path / "x.png", rgb8)
    before = old.read_bytes()

    def broken_replace(a, b):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(os, "replace", broken_replace)
    for name in ["x.png", "new.png"]:
        with pytest.raises(InputError, match=f"{name}': input/output error") as exc:
            write_image(tmp_path / name, rgb8 * 0.5)
        one_line_naming(exc, name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]  # no temporary files
    assert old.read_bytes() == before
    monkeypatch.undo()

    def broken_save(self, *args, **kwargs):
        raise OSError("encoder exploded")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    with pytest.raises(OSError, match="exploded"):
        write_image(tmp_path / "y.png", rgb8)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_file_mode_follows_umask(tmp_path, rgb8, umask):
    previous = os.umask(umask)
    try:
        out = write_image(tmp_path / "m.png", rgb8)
    finally:
        os.umask(previous)
    assert out.stat().st_mode & 0o777 == 0o644 & ~umask


def test_no_metadata_written(tmp_path, rgb8, alpha8):
    exif = Image.Exif()
    exif[0x0112] = 6
    for ext in [".png", ".jpg", ".tif", ".webp"]:
        with Image.open(write_image(tmp_path / f"x{ext}", rgb8)) as im:
            assert "exif" not in im.info and "icc_profile" not in im.info
            assert 0x0112 not in im.getexif() and (ext == ".tif" or len(im.getexif()) == 0)
    for bit_depth in (8, 16):
        data = write_image(tmp_path / "p.png", rgb8, alpha=alpha8, bit_depth=bit_depth).read_bytes()
        assert set(png_chunks(data)) == {b"IHDR", b"IDAT", b"IEND"}


def test_reader_is_not_fooled_by_garbage_after_signature(tmp_path):
    """Sniffed as PNG but not one: a corrupt-data InputError, never another exception type."""
    rng = np.random.default_rng(0)
    for i in range(20):
        blob = b"\x89PNG\r\n\x1a\n" + rng.integers(0, 256, 64, dtype=np.uint8).tobytes()
        (tmp_path / f"g{i}.png").write_bytes(blob)
        with pytest.raises(InputError, match=f"g{i}.png': corrupt or truncated PNG data"):
            read_image(tmp_path / f"g{i}.png")


@pytest.mark.parametrize("ext, bit_depth", [(".png", 8), (".png", 16), (".jpg", 8), (".tif", 8),
                                            (".tif", 16), (".webp", 8), (".bmp", 8)])
@pytest.mark.filterwarnings("ignore::UserWarning")  # Pillow on damaged TIFF tags
def test_damaged_files_give_input_error_or_an_image(tmp_path, ext, bit_depth, rgb8):
    """Bytes flipped at random: either a valid contract image or a one-line InputError."""
    good = write_image(tmp_path / f"good{ext}", rgb8, bit_depth=bit_depth).read_bytes()
    rng = np.random.default_rng(7)
    for i in range(25):
        bad = bytearray(good)
        for at in rng.integers(16, len(bad), 4):  # past the signature
            bad[at] = int(rng.integers(0, 256))
        (tmp_path / f"bad{ext}").write_bytes(bytes(bad))
        try:
            image = read_image(tmp_path / f"bad{ext}")
        except InputError as exc:
            assert "\n" not in str(exc) and f"bad{ext}" in str(exc)
        else:
            assert image.dtype == np.float32 and 0 <= image.min() <= image.max() <= 1


def test_sniff_format_accepts_bytes_like(rgb8):
    # sniff_format accepts bytes-like objects (bytearray, memoryview) as well as paths
    data = io.BytesIO()
    Image.fromarray((rgb8 * 255).astype(np.uint8)).save(data, format="BMP")
    assert sniff_format(bytearray(data.getvalue())) == "bmp"
    assert sniff_format(memoryview(data.getvalue())) == "bmp"
    assert images.sniff_format(b"") is None
