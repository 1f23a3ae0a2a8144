"""Line drawings, quantization and the shock filter on noise (issue 10, item 3).

Noise is the first thing real photos have.  The test image is the one the issue names: a dark,
low-contrast texture (grey 40/255 plus Gaussian noise blurred with sigma 2 px and scaled to a
standard deviation of 8/255), saved as JPEG quality 75 and read back, like dark cloth in a
phone picture.  Without the smoothing and the hysteresis their pipelines assume, the line
techniques inked 15 to 25 % of it in worms; the outlines of a real photo must stay.
"""

import io

import cv2
import numpy as np
import pytest
from PIL import Image
from scipy import ndimage
from skimage import data, feature

import brushwork
from brushwork.image import lab_to_rgb, luma, rgb_to_lab

LINE_TECHNIQUES = ["coherent-lines", "coherent-lines:iterated", "dog", "dog:flow", "dog:separable",
                   "xdog:lines"]


def _jpeg(levels: np.ndarray, quality: int = 75) -> np.ndarray:
    """*levels* (0..255, gray or RGB) through an in-memory JPEG, back as float32 RGB."""
    buf = io.BytesIO()
    Image.fromarray(np.round(np.clip(levels, 0, 255)).astype(np.uint8)).save(buf, "JPEG", quality=quality)
    rgb = np.asarray(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))
    return np.ascontiguousarray(rgb, dtype=np.float32) / 255


def _texture_levels(size: int, level: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    noise = cv2.GaussianBlur(rng.standard_normal((size, size)).astype(np.float32), (0, 0), 2.0)
    return level + noise * np.float32(8.0 / noise.std())


def dark_texture(size: int = 192, level: float = 40.0, seed: int = 0) -> np.ndarray:
    """The issue's test image: grey *level*/255, blurred noise of std 8/255, JPEG q75."""
    return _jpeg(_texture_levels(size, level, seed))


def _ink(out: np.ndarray) -> np.ndarray:
    return (out.mean(axis=2) if out.ndim == 3 else out) < 0.5


def _near(mask: np.ndarray, radius: int = 2) -> np.ndarray:
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return cv2.dilate(mask.astype(np.uint8), disc) > 0


@pytest.mark.parametrize("spec", LINE_TECHNIQUES)
def test_line_drawings_leave_dark_textured_cloth_blank(spec):
    assert _ink(brushwork.stylize(dark_texture(), spec)).mean() < 0.02


@pytest.mark.parametrize("spec, plain", [("coherent-lines", dict(edge_iterations=0, line_hysteresis=1.0)),
                                         ("dog", dict(edge_iterations=0, line_hysteresis=1.0)),
                                         ("xdog:lines", dict(edge_iterations=0))])
def test_the_texture_is_hostile_to_the_papers_bare_operators(spec, plain):
    # the same operators without the pipelines' smoothing and hysteresis: worms (15 to 25 %)
    assert _ink(brushwork.stylize(dark_texture(), spec, **plain)).mean() > 0.10


@pytest.mark.parametrize("spec", LINE_TECHNIQUES)
def test_a_strong_edge_in_the_texture_is_still_drawn(spec):
    # a brighter square (grey 120) in the dark cloth: its outline is inked all round
    levels = _texture_levels(192, 40.0, 1)
    levels[48:144, 48:144] += 80
    out = brushwork.stylize(_jpeg(levels), spec)
    square = np.zeros((192, 192), bool)
    square[48:144, 48:144] = True
    border = square ^ ndimage.binary_erosion(square)
    ink = _ink(out)
    assert _near(ink)[border].mean() > 0.9
    assert ink[_near(border, 6) == 0].mean() < 0.02  # and the cloth around it stays blank


@pytest.fixture(scope="module")
def helmet():
    """The astronaut's helmet and suit (192 x 192 crop), the clean photo and its JPEG q75."""
    clean = data.astronaut()[300:492, 260:452]
    return clean, _jpeg(clean)


@pytest.mark.parametrize("spec", LINE_TECHNIQUES)
def test_the_outlines_of_a_real_photo_are_kept(helmet, spec):
    clean, noisy = helmet
    # the strongest edges of the clean photo (Canny, the top 1 % of gradients): helmet rim,
    # visor, suit folds; ink must lie within 2 px of 90 % of them in the drawing of the JPEG
    strong = feature.canny(luma(clean.astype(np.float32) / 255), sigma=2.0, low_threshold=0.95,
                           high_threshold=0.99, use_quantiles=True)
    assert _near(_ink(brushwork.stylize(noisy, spec)))[strong].mean() > 0.9


def _at_L(L: float) -> float:
    """The sRGB grey level (0..255) of CIE lightness *L*."""
    return float(lab_to_rgb(np.array([[[L, 0.0, 0.0]]], np.float32))[0, 0, 0] * 255)


@pytest.mark.parametrize("preset", ["threshold", "woodcut"])
@pytest.mark.parametrize("offset", [-12.0, 12.0])
def test_xdog_tone_thresholds_do_not_turn_cloth_into_worms(preset, offset):
    # cloth 12 L units darker (lighter) than the threshold epsilon is black (white), not a pattern
    # of worms where the sharpening amplified the noise (before: 14 to 35 % of the other tone)
    eps = brushwork.get_technique("xdog").resolve(preset).epsilon
    ink = _ink(brushwork.stylize(dark_texture(level=_at_L(eps + offset), seed=3), f"xdog:{preset}")).mean()
    assert min(ink, 1 - ink) < 0.02


def _specks(out: np.ndarray, bins: int = 8, small: int = 30) -> float:
    """Connected one-band regions of fewer than *small* pixels, per 10 000 pixels."""
    band = np.floor(rgb_to_lab(out, planar=True)[0] / (100 / bins)).astype(np.int64)
    count = 0
    for b in np.unique(band):
        labels, _ = ndimage.label(band == b, structure=np.ones((3, 3), bool))
        count += int((np.bincount(labels.ravel())[1:] < small).sum())
    return 1e4 * count / band.size


def test_sharp_quantization_does_not_speckle_on_jpeg_noise():
    # cloth at a band boundary (L = 50 with 8 bins): the bare quantization flips between the
    # two bands at every noise blob (17 specks per 10 000 pixels); smoothed first, it does not
    cloth = dark_texture(size=256, level=_at_L(50.0), seed=7)
    assert _specks(brushwork.stylize(cloth, "quantize:sharp", iterations=0)) > 10
    assert _specks(brushwork.stylize(cloth, "quantize:sharp")) < 5


def _disc_on_cloth():
    """Dark cloth with a blurred bright disc (radius 50): flat noise, and an edge to sharpen."""
    levels = _texture_levels(256, 40.0, 5)
    yy, xx = np.mgrid[:256, :256]
    d = np.hypot(yy - 128, xx - 128)
    return _jpeg(levels + 120 / (1 + np.exp((d - 50) / 1.5))), d


def _crackle(img, d):
    """High-frequency energy (std of image - its Gaussian blur, sigma 2) of the flat cloth."""
    g = img.mean(axis=2)
    return float(np.std((g - cv2.GaussianBlur(g, (0, 0), 2.0))[d > 70]))


def _edge_width(img, d):
    """Radial 10-90 % rise of the disc's edge, in pixels."""
    g = img.mean(axis=2)
    prof = np.array([g[(d >= r - 0.5) & (d < r + 0.5)].mean() for r in range(35, 66)])
    lo, hi = prof[-1], prof[0]
    return int(np.sum((prof < hi - 0.1 * (hi - lo)) & (prof > lo + 0.1 * (hi - lo))))


def test_the_shock_filter_sharpens_edges_without_crackle_on_noise():
    img, d = _disc_on_cloth()
    hard = brushwork.stylize(img, "diffusion:shock", shock_softness=0.0)
    soft = brushwork.stylize(img, "diffusion:shock")
    assert _crackle(hard, d) > 2 * _crackle(img, d)       # Osher & Rudin's sign: noise turns to cells
    assert _crackle(soft, d) < 1.25 * _crackle(img, d)    # the noise floor leaves the noise alone
    assert _edge_width(soft, d) <= _edge_width(img, d) / 2  # and the edge still becomes a step
