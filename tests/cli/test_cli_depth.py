"""--depth on the command line (goes with cli-depth.patch): generated from OutputParams."""

from __future__ import annotations

import cv2
import numpy as np
import skimage.data

from brushwork.io.images import write_image
from helpers import run_cli


def test_depth_option_is_generated_and_written(tmp_path):
    src = tmp_path / "in.png"
    write_image(src, skimage.data.astronaut()[:32, :32] / np.float32(255))
    r = run_cli("run", "quantize", "--help")
    assert "--depth [auto|8|16|float]" in r.out
    for depth, ext, dtype in [("16", ".png", np.uint16), ("float", ".tif", np.float32)]:
        out = tmp_path / f"out{ext}"
        r = run_cli("-q", "run", "quantize", src, out, "--depth", depth)
        assert r.code == 0, r.err
        assert cv2.imread(str(out), cv2.IMREAD_UNCHANGED).dtype == dtype
    r = run_cli("run", "quantize", src, tmp_path / "out.jpg", "--depth", "16")
    assert r.code == 2 and "JPEG stores 8 bits; depth 16 needs .png or .tif" in r.err
    assert not (tmp_path / "out.jpg").exists()
