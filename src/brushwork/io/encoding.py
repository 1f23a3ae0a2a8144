"""H.264 encoder settings shared by the video writers, the driver and the CLI.

No codec imports, so that the CLI can build its options and the driver its defaults without
loading PyAV or OpenCV.
"""

from typing import Literal

from ..params import Params, param

__all__ = ["X264_PRESETS", "DEFAULT_CRF", "DEFAULT_PRESET", "EncoderParams"]

X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow",
                "slower", "veryslow")
"""x264's speed presets, fastest first."""

DEFAULT_CRF = 18
"""x264 constant rate factor of the writers (0 lossless ... 51)."""

DEFAULT_PRESET = "fast"
"""x264 preset of the writers: at CRF 18 on 640x360 footage it encodes in about 60 % of
"medium"'s time, for a file of the same size and 0.3 dB lower PSNR (measured on Big Buck
Bunny, 48 frames: medium 40.6 dB, fast 40.2 dB, veryfast 38.1 dB)."""



class EncoderParams(Params):
    """H.264 settings of a video output (x264)."""

    __technique__ = "video encoder"  # how errors name it

    crf: int = param(DEFAULT_CRF, "x264 quality of the output, 0 lossless to 51 (lower is "
                     "better and bigger).", ge=0, le=51)
    preset: Literal[X264_PRESETS] = param(  # type: ignore[valid-type]
        DEFAULT_PRESET, "x264 speed preset: faster ones make bigger files at the same quality.")
