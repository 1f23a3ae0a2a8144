"""H.264 encoder settings shared by the video writers, the driver and the CLI.

No codec imports, so that the CLI can build its options and the driver its defaults without
loading PyAV or OpenCV.
"""

from typing import Literal

from ..params import Params, param

__all__ = ["X264_PRESETS", "DEFAULT_CRF", "DEFAULT_PRESET", "X264_THREADS", "EncoderParams"]

X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow",
                "slower", "veryslow")
"""x264's speed presets, fastest first."""

DEFAULT_CRF = 18
"""x264 constant rate factor of the writers (0 lossless ... 51)."""

DEFAULT_PRESET = "fast"
"""x264 preset of the writers: at CRF 18 on 640x360 footage it encodes in about 60 % of
"medium"'s time, for a file of the same size and 0.3 dB lower PSNR (measured on Big Buck
Bunny, 48 frames: medium 40.6 dB, fast 40.2 dB, veryfast 38.1 dB)."""


X264_THREADS = 2
"""x264's threads, the same on every machine: its output depends on how many it uses (frame
threads bound the motion search), and by default it takes as many as the machine has cores, so
a video rendered on a cluster node of 16 cores would not decode to the frames of one rendered
here (x264's SIMD code is written to give the bits of its C code, so the CPU's kind should not
matter; that is x264's claim, not tested here).  Two: on a 2-core machine what x264 chose by
itself, so the files are those it made before; a one-core batch worker's encoder borrows at
most one more thread."""

class EncoderParams(Params):
    """H.264 settings of a video output (x264)."""

    __technique__ = "video encoder"  # how errors name it

    crf: int = param(DEFAULT_CRF, "x264 quality of the output, 0 lossless to 51 (lower is "
                     "better and bigger).", ge=0, le=51)
    preset: Literal[X264_PRESETS] = param(  # type: ignore[valid-type]
        DEFAULT_PRESET, "x264 speed preset: faster ones make bigger files at the same quality.")
