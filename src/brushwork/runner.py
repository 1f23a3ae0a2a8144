"""Running a RenderRequest on files: the one run logic every front end calls.

``brushwork run``, the batch runner, the cluster executor and the studio all do::

    result = run_file(request, input, output, options=RunOptions(...), progress=callback)

An input whose content is a video (or a folder of frames, or a frame pattern) goes to the
video driver (:func:`brushwork.video.driver.render`, in its public steps); anything else is
read as an image, stylized, and written atomically: PNG, JPEG, TIFF, WebP or BMP, or for a
painter an ``.svg`` (one path per stroke, :class:`~brushwork.request.SvgParams`) or ``.json``
(the stroke set).  Every check that can fail -- the request, the output path, the guides --
runs before the picture is read, and nothing is left at the output path on failure.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError, ParameterError
from .request import RenderRequest, RunOptions

__all__ = ["ImageResult", "run_file", "run_image", "is_video_input", "VIDEO_SUFFIXES",
           "write_report"]

VIDEO_SUFFIXES = frozenset({".mp4", ".m4v", ".mov", ".mkv", ".webm", ".avi", ".mpg", ".mpeg",
                            ".ts", ".m2ts", ".mts", ".flv", ".ogv", ".wmv", ".asf", ".y4m",
                            ".3gp", ".gif"})
_NO_ALPHA_FORMATS = (".jpg", ".jpeg", ".bmp")
_VECTOR_FORMATS = {".svg": "svg", ".json": "json"}  # a stroke technique's StrokeSet itself


def is_video_input(path) -> bool:
    """Whether *path* is rendered as a video: a folder, a frame pattern, a file whose content
    is a video container, or a file with a video extension that is no image (so that a broken
    ``.mp4`` gets the video reader's error message)."""
    from .io import images
    from .io.sequences import is_sequence_pattern
    from .io.video import is_video_file

    p = Path(path)
    if p.is_dir() or (is_sequence_pattern(p) and not p.exists()):
        return True
    if is_video_file(p):
        return True
    return p.suffix.lower() in VIDEO_SUFFIXES and not images.is_image_file(p)


@dataclass
class ImageResult:
    """What an image render did."""

    output: Path
    kind: str                       # "image", "svg" or "json"
    strokes: int | None = None      # painters' stroke count
    seconds: float = 0.0
    request: dict = field(default_factory=dict)

    def report(self) -> dict[str, Any]:
        """The render report: JSON values."""
        return {"output": str(self.output), "kind": self.kind, "strokes": self.strokes,
                "seconds": round(self.seconds, 3), "request": self.request}


def run_file(request: RenderRequest, input, output, *, options: RunOptions | None = None,
             progress=None):
    """Render *input* into *output* with *request*: a video or an image, by content.

    Returns a :class:`~brushwork.video.driver.RenderResult` (video) or an
    :class:`ImageResult`; with ``options.report`` the result's report is also written there
    as JSON.
    """
    options = options if options is not None else RunOptions()
    if is_video_input(input):
        if options.debug_dir is not None:
            raise ParameterError("debug_dir (--debug-dir) is for images; it does not apply to "
                                 "videos")
        from .video.driver import render

        result = render(request.for_video(), input, output, job_dir=options.job_dir,
                        resume=options.resume, progress=progress)
    else:
        if request.video is not None:
            raise ParameterError(f"{input!r} is not a video, but the request has video settings")
        if options.resume or options.job_dir is not None:
            raise ParameterError("resume and job_dir (--resume, --job-dir) only apply to video "
                                 "inputs (a video file, a folder of frames or a frame pattern)")
        result = run_image(request, input, output, debug_dir=options.debug_dir,
                           progress=progress)
    if options.report is not None:
        write_report(options.report, result.report())
    return result


def run_image(request: RenderRequest, input, output, *, debug_dir=None,
              progress=None) -> ImageResult:
    """Read an image, stylize it with *request*, write it (or its strokes) to *output*."""
    from contextlib import nullcontext

    from . import debug
    from .guides import read_guide
    from .io import images
    from .progress import reporting

    t0 = time.perf_counter()
    tech, params = request.technique_object(), request.technique_params()
    input, output = Path(os.fsdecode(input)), Path(os.fsdecode(output))
    vector = output.suffix.lower() in _VECTOR_FORMATS
    if vector and tech.kind != "strokes":
        raise InputError(f"cannot write '{output}': {tech.name} makes images, only stroke "
                         "techniques write .svg or .json; use .png, .jpg, .tif, .webp or .bmp")
    svg = request.svg
    if svg is not None and svg.plotter and output.suffix.lower() != ".svg":
        raise ParameterError("plotter (--plotter) applies to an .svg output")
    if vector:                                       # so does an unwritable output
        from .io.paths import check_target

        check_target(output, _VECTOR_FORMATS, "", [input], True)
    else:
        images.check_output_path(output, source=input)
    if debug_dir is not None:
        make_folder(Path(os.fsdecode(debug_dir)))
    image, alpha = images.read_image(input, with_alpha=True)
    given = {k: read_guide(k, v, image.shape[:2]) for k, v in request.guides.items()}
    views = nullcontext()
    if debug_dir is not None:
        folder = Path(os.fsdecode(debug_dir))
        views = debug.collecting(lambda name, pic: images.write_image(folder / f"{name}.png",
                                                                       pic))
    with reporting(progress) if progress is not None else nullcontext(), views:
        work = tech.paint if vector else tech.run
        result = work(image, params, seed=request.seed, **given)
    if vector:
        from .strokes import to_svg

        if output.suffix.lower() == ".svg":
            to_svg(result, output, **(svg.to_svg_kwargs() if svg is not None else {}))
        else:
            result.to_json(output)
        return ImageResult(output, output.suffix.lower()[1:], len(result),
                           time.perf_counter() - t0, request.dump())
    if output.suffix.lower() in _NO_ALPHA_FORMATS:
        alpha = None
    images.write_image(output, result, alpha=alpha, source=input)
    return ImageResult(output, "image", None, time.perf_counter() - t0, request.dump())


def write_report(path, report: dict) -> Path:
    """Write a render report as JSON (atomically)."""
    from .io.atomic import atomic_write_bytes

    try:
        return atomic_write_bytes(Path(os.fsdecode(path)),
                                  (json.dumps(report, indent=2) + "\n").encode())
    except OSError as exc:
        raise InputError(f"cannot write report '{os.fsdecode(path)}': "
                         f"{exc.strerror or exc}") from None


def make_folder(folder: Path) -> None:
    """Create an output folder (and its parents) or fail with one line."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create folder '{folder}': {exc.strerror or exc}") from None
