"""DoG edges with the smoothed threshold, and soft luminance quantization (Winnemöller 2006)."""

import numpy as np
import pytest

from brushwork.errors import ParameterError
from brushwork.filters.isotropic_dog import dog_smooth_threshold
from brushwork.filters.quantize import quantize_luminance


def test_dog_marks_a_known_edge_and_nothing_on_flat():
    L = np.full((48, 48), 30.0, np.float32)
    L[:, 24:] = 70.0
    D = dog_smooth_threshold(L, sigma_e=1.0, tau=0.98, phi_e=2.0)
    assert D.min() >= 0 and D.max() <= 1
    ink_cols = np.where(D.mean(axis=0) < 0.5)[0]
    assert ink_cols.size > 0 and np.all(np.abs(ink_cols - 23.5) <= 3)  # the line hugs the edge
    assert ink_cols.max() < 24                                      # on the dark side
    flat = dog_smooth_threshold(np.full((32, 32), 55.0, np.float32), sigma_e=1.0, tau=0.98, phi_e=2.0)
    np.testing.assert_array_equal(flat, 1.0)


def test_dog_sharpness_controls_falloff():
    L = np.full((32, 32), 30.0, np.float32)
    L[:, 16:] = 40.0
    soft = dog_smooth_threshold(L, sigma_e=1.0, tau=0.98, phi_e=0.3)
    hard = dog_smooth_threshold(L, sigma_e=1.0, tau=0.98, phi_e=5.0)
    assert hard.min() < soft.min()


def test_sharp_quantization_gives_about_q_levels():
    L = np.linspace(0, 100, 200 * 50, dtype=np.float32).reshape(50, 200)
    out = quantize_luminance(L, bins=8, sharpness_min=50, sharpness_max=50)
    centres = (np.arange(8) + 0.5) * 12.5
    near = np.min(np.abs(out[..., None] - centres), axis=-1)
    assert (near < 0.5).mean() > 0.95  # nearly every pixel sits on a bin centre


def test_smooth_quantization_keeps_shading():
    L = np.linspace(0, 100, 4000, dtype=np.float32).reshape(20, 200)
    sharp = quantize_luminance(L, bins=8, sharpness_min=20, sharpness_max=20)
    smooth = quantize_luminance(L, bins=8, sharpness_min=0.1, sharpness_max=0.1)
    assert len(np.unique(np.round(smooth, 2))) > 3 * len(np.unique(np.round(sharp, 2)))
    assert np.all(np.diff(smooth[0]) >= -1e-4)  # still monotonic


def test_gradient_adaptive_sharpness():
    # a slow ramp (small gradient) is quantized softly when sharpness grows with the gradient
    L = np.tile(np.linspace(20, 60, 200, dtype=np.float32), (10, 1))
    adaptive = quantize_luminance(L, bins=8, sharpness_min=0.2, sharpness_max=20.0,
                                  gradient_min=0.0, gradient_max=2.0)
    fixed = quantize_luminance(L, bins=8, sharpness_min=20.0, sharpness_max=20.0)
    assert np.abs(np.diff(adaptive[5])).max() < np.abs(np.diff(fixed[5])).max()


def test_quantize_errors():
    L = np.zeros((4, 4), np.float32)
    with pytest.raises(ParameterError, match="bins must be >= 1, got 0"):
        quantize_luminance(L, bins=0, sharpness_min=1, sharpness_max=2)
    with pytest.raises(ParameterError, match="need 0 <= sharpness_min <= sharpness_max, got 3, 2"):
        quantize_luminance(L, bins=4, sharpness_min=3, sharpness_max=2)
