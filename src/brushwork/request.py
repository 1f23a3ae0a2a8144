"""RenderRequest: everything one render needs, declared and validated once.

A render is a technique with its parameters applied to an input.  Everything else that
decides the result is in the request too: the preset it started from, the seed, the user's
guides, the SVG output settings of painters, the sample depth of an image output
(:class:`OutputParams`) and, for video, the temporal method and its
parameters, the optical flow, the scene-cut detector, the frame range, the frame rate of
image sequences, the encoder and the chunking of the job folder::

    RenderRequest.build("abstraction:toon", {"bins": 6}, video={"temporal": "flow-blend"})

Every front end makes its requests here: the command line generates its options from these
models (:mod:`brushwork.cli.options`), a config file is the same structure in TOML
(:func:`load_request_config`), ``brushwork show --json`` prints its schema, and the batch
runner, the cluster executor and the web studio send it as JSON.  :meth:`RenderRequest.parse`
makes the *canonical* form: the technique's parameters fully resolved (defaults < preset <
given), the video section filled in with its defaults and the default temporal method of the
technique's kind.  Two requests that mean the same render have the same :meth:`dump`, and
:meth:`identity` (the dump less what cannot change a pixel) is what a job folder and a
batch's skip check compare.

How a render is *run* -- resume a job folder, where it is, where debug views go, a report
file -- is not part of the request: :class:`RunOptions`.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator

from .errors import InputError, ParameterError, suggest
from .io.encoding import EncoderParams
from .params import Params, param
from .video.motion import FlowMethod
from .video.shots import SceneCutParams

__all__ = ["RenderRequest", "VideoRequest", "DriverParams", "SvgParams", "OutputParams",
           "RunOptions", "load_request_config", "group_prefix"]

_HEX = re.compile(r"^#?(?:[0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")


class DriverParams(Params):
    """How the video driver estimates motion and cuts work into chunks."""

    optical_flow: FlowMethod = param(
        "dis", "Optical flow on the original frames: DIS (medium preset), dis-fast (DIS's fast "
        "preset: about 3x faster, less coherent) or Farneback.")
    flow_scale: float = param(0.5, "Estimate the flow on frames resized by this factor (0.5 is "
                              "about 3x faster than 1).", gt=0.0, le=1.0)
    chunk_frames: int = param(100, "Frames per chunk of the job folder: a killed render "
                              "resumes after the last finished chunk.", ge=1, le=100_000,
                              unit="frames")
    max_shot_frames: int | None = param(
        None, "Split a shot longer than this into segments rendered apart (in parallel by a "
        "batch or a cluster), each overlapping the one before by segment_overlap frames "
        "(default: never split).",
        ge=2, le=10_000_000, unit="frames")
    segment_overlap: int = param(16, "Frames before a segment of a split shot that its "
                                 "stylizer renders too (at most the whole segment before): the "
                                 "output over them cross-fades from the one segment to the "
                                 "other, so the seam does not show.",
                                 ge=0, le=10_000, unit="frames")
    seek_warmup: int = param(0, "With --start: frames before it the stylizer starts on "
                             "(output discarded), back to a cut among them at most, so part of "
                             "a shot renders as in the whole render (0: start cold).", ge=0,
                             le=10_000, unit="frames")


def _group(prefix: str, model: type[Params]):
    """A nested settings group; *prefix* starts its command-line options (``--cut-...``)."""
    return Field(default_factory=model, description=model.__doc__.strip().splitlines()[0],
                 json_schema_extra={"cli_prefix": prefix})


def group_prefix(model: type[Params], name: str) -> str | None:
    """The option prefix of field *name* of *model* if it is a nested group, else None."""
    extra = model.model_fields[name].json_schema_extra
    return extra.get("cli_prefix") if isinstance(extra, dict) else None


class VideoRequest(Params):
    """The video part of a render request."""

    temporal: str | None = param(
        None, "How frames are kept coherent (default: the best method for the technique's "
        "kind; per-frame is the flickering baseline).")
    start: int | None = param(None, "First frame of the input's range (0-based; the frames "
                              "before it are not read).", ge=0, unit="frames")
    stop: int | None = param(None, "Frame of the input to stop before (excluded; default: the "
                             "end).", ge=1, unit="frames")
    fps: float | None = param(None, "Frame rate of an image-sequence input (default: 25).",
                              gt=0, le=1000)
    encoder: EncoderParams = _group("", EncoderParams)
    driver: DriverParams = _group("", DriverParams)
    cuts: SceneCutParams = _group("cut", SceneCutParams)
    temporal_params: dict[str, Any] = Field(
        default_factory=dict, description="The temporal method's own parameters.")

    @classmethod
    def scalars(cls, kind: str | None = None, technique: str | None = None):
        """:class:`~brushwork.params.ParamInfo` of the plain fields; with *kind*, ``temporal``
        lists the methods that apply to that technique kind (and *technique*, when a method
        is made for some techniques only) as its choices."""
        import dataclasses

        out = []
        for info in cls.describe():
            if info.name == "temporal_params" or group_prefix(cls, info.name) is not None:
                continue
            if info.name == "temporal" and kind is not None:
                from .video.temporal import temporal_methods

                names = tuple(n for n, m in temporal_methods().items() if kind in m.kinds and
                              (not m.techniques or technique in m.techniques))
                info = dataclasses.replace(info, choices=names, type=str)
            out.append(info)
        return out

    @classmethod
    def groups(cls) -> dict[str, tuple[type[Params], str]]:
        """Nested settings groups: field name -> (model, option prefix)."""
        return {n: (f.annotation, group_prefix(cls, n)) for n, f in cls.model_fields.items()
                if group_prefix(cls, n) is not None}


class SvgParams(Params):
    """How a painter's strokes are written to an .svg output."""

    plotter: bool = param(False, "Pen-plotter SVG: one group per pen colour (light to dark), "
                          "no opacity, no background.")
    pens: int | None = param(None, "With plotter: number of pen colours fitted to the "
                             "strokes (default: 8).", ge=1, le=64)
    palette: tuple[str, ...] | None = param(
        None, "With plotter: the pens' colours, comma-separated #rrggbb (instead of fitting "
        "pens colours).")

    @field_validator("palette", mode="before")
    @classmethod
    def _colours(cls, value):
        if isinstance(value, str):
            value = [c.strip() for c in value.split(",") if c.strip()] or [value]
        if value is not None:
            for c in value:
                if not isinstance(c, str) or not _HEX.match(c.strip()):
                    raise ValueError(f"palette colour must be '#rrggbb', got {c!r}")
        return value

    def check(self) -> None:
        """Refuse pens or a palette without plotter mode (they would be ignored)."""
        if (self.pens is not None or self.palette is not None) and not self.plotter:
            raise ParameterError("svg: pens and palette apply with --plotter (plotter mode)")

    def to_svg_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of :func:`brushwork.strokes.svg.to_svg`."""
        out: dict[str, Any] = {"plotter": self.plotter}
        if self.pens is not None:
            out["pens"] = self.pens
        if self.palette is not None:
            out["palette"] = list(self.palette)
        return out


class OutputParams(Params):
    """How an image render's file is written."""

    depth: Literal["auto", "8", "16", "float"] = param(
        "auto", "Sample depth of an image output: auto follows the input (16-bit PNG/TIFF in, "
        "16 bits out; float TIFF in, float TIFF out), 8, 16 (PNG, TIFF) or float (32-bit "
        "float TIFF); JPEG, WebP and BMP are 8-bit.")

    @field_validator("depth", mode="before")
    @classmethod
    def _depth_number(cls, value):
        # config files and JSON may say 8 or 16 as numbers
        return str(value) if isinstance(value, int) and not isinstance(value, bool) else value


class RunOptions(Params):
    """How a render is run (never part of its identity: the pixels do not depend on it)."""

    resume: bool = param(False, "Continue a killed video render of the same request from its "
                         "job folder (a changed input or parameter starts over).")
    job_dir: str | None = param(None, "Job folder of a video render's finished chunks "
                                "(default: hidden next to OUTPUT, removed when complete).")
    debug_dir: str | None = param(None, "Also write the intermediate fields (orientation, flow, "
                                  "DoG response...; for video, of the --debug-frames, with the "
                                  "motion, occlusion and stale masks) as PNGs into this folder.")
    debug_frames: str | None = param(None, "With --debug-dir on a video: the frames to write "
                                     "(0-based in the range, comma-separated, e.g. 5,30,100; "
                                     "default: each shot's first two frames and every 25th).")
    report: str | None = param(None, "Write a JSON report of the render (its request, frames, "
                               "cuts, shots, timings) to this file.")
    coherence: bool = param(False, "Measure each shot's coherence and fidelity while rendering a "
                            "video (warping error, flicker, shower door, stale share) into the "
                            "report.")

    @field_validator("debug_frames")
    @classmethod
    def _frame_list(cls, value):
        if value is None:
            return None
        parts = [p.strip() for p in str(value).split(",") if p.strip()]
        if not parts or not all(p.isdigit() for p in parts):
            raise ValueError(f"debug_frames must be frame numbers separated by commas, such as "
                             f"5,30,100, got {value!r}")
        return ",".join(str(int(p)) for p in parts)

    def debug_frame_numbers(self) -> tuple[int, ...] | None:
        """The --debug-frames as numbers (None: the default choice)."""
        return None if self.debug_frames is None else tuple(
            int(p) for p in self.debug_frames.split(","))


class RenderRequest(Params):
    """Everything one render needs (see the module's docstring); make it with :meth:`build`
    or :meth:`parse`, which return the canonical form."""

    technique: str = param("abstraction", "Registered technique name.")
    preset: str | None = param(None, "Preset the parameters started from (informational: "
                               "params holds every value).")
    params: dict[str, Any] = Field(default_factory=dict,
                                   description="Every parameter of the technique.")
    seed: int = param(0, "Seed of stochastic techniques: the same seed gives the same picture "
                      "(None is taken as 0).", ge=0)
    guides: dict[str, str] = Field(default_factory=dict,
                                   description="User guidance files by guide name.")
    svg: SvgParams | None = Field(None, description=SvgParams.__doc__)
    video: VideoRequest | None = Field(None, description=VideoRequest.__doc__)
    output: OutputParams = Field(default_factory=OutputParams,
                                 description=OutputParams.__doc__.strip())

    # ------------------------------------------------------------------ making one
    @classmethod
    def build(cls, spec: str, params: Mapping[str, Any] | Params | None = None, *,
              seed: int | None = None, guides: Mapping[str, Any] | None = None,
              svg: Mapping[str, Any] | None = None, video: Mapping[str, Any] | None = None,
              output: Mapping[str, Any] | None = None,
              config: Mapping[str, Any] | None = None) -> "RenderRequest":
        """The canonical request for technique ``"name[:preset]"``.

        Layers, later wins: defaults < preset < *config* (a mapping as read by
        :func:`load_request_config`) < the other arguments.  *video* given (even ``{}``)
        makes a video request.
        """
        data: dict[str, Any] = {}
        config = dict(config or {})
        # a config's [video] table applies to video requests only: one file serves both
        data.update({k: v for k, v in config.items() if k not in ("params", "video")})
        given = params.model_dump() if isinstance(params, Params) else dict(params or {})
        data["params"] = {**dict(config.get("params") or {}), **given}
        data["technique"] = spec
        for key, value in (("seed", seed), ("guides", guides), ("svg", svg)):
            if value is not None:
                data[key] = value
        if output is not None:
            data["output"] = {**dict(config.get("output") or {}), **dict(output)}
        if video is not None:
            data["video"] = _deep_merge(dict(config.get("video") or {}), dict(video))
        return cls.parse(data)

    @classmethod
    def parse(cls, values: Mapping[str, Any] | None = None, /, **more: Any) -> "RenderRequest":
        """Validate a request (e.g. read from JSON) into its canonical form."""
        from . import registry

        data = {**dict(values or {}), **more}
        unknown = [k for k in data if k not in cls.model_fields]
        if unknown:
            raise ParameterError(f"render request: unknown field '{unknown[0]}'"
                                 f"{suggest(unknown[0], cls.model_fields)}; fields are: "
                                 f"{', '.join(cls.model_fields)}")
        spec = data.get("technique")
        if not isinstance(spec, str) or not spec.strip():
            raise ParameterError("render request: technique must be a name such as "
                                 f"'abstraction:toon', got {spec!r}")
        tech, preset = registry.resolve(spec)
        if data.get("preset") not in (None, preset):
            if preset is not None:
                raise ParameterError(f"render request: preset '{data['preset']}' and "
                                     f"technique '{spec}' name two presets")
            preset = data["preset"]
            tech.preset(preset)
        params = data.get("params") or {}
        if not isinstance(params, Mapping):
            raise ParameterError(f"render request: params must be a table of {tech.name}'s "
                                 "parameters")
        resolved = tech.resolve(preset, params)
        out: dict[str, Any] = {"technique": tech.name, "preset": preset,
                               "params": resolved.model_dump(mode="json")}
        seed = data.get("seed")
        extra = {}
        if data.get("video") is not None and tech.kind != "video":
            from .video.temporal import video_guides  # guides a temporal method reads

            extra = video_guides(tech)
        out["guides"] = _guides(tech, data.get("guides") or {}, extra)
        if data.get("svg") is not None:
            if tech.kind != "strokes":
                raise ParameterError(f"render request: svg settings apply to stroke techniques; "
                                     f"{tech.name} makes images")
            out["svg"] = _nested(SvgParams, data["svg"], "svg")
            out["svg"].check()
        out["output"] = _nested(OutputParams, data.get("output") or {}, "output")
        if data.get("video") is not None:
            if out["output"].depth != "auto":
                raise ParameterError(f"output depth {out['output'].depth} applies to image "
                                     "outputs; a video is encoded with 8 bits")
            if out.get("svg") is not None:
                raise ParameterError("svg settings are for .svg outputs; they do not apply to "
                                     "videos")
            out["video"] = _video(tech, data["video"])
            _check_video_guides(tech, out["guides"], out["video"].temporal, extra)
        elif tech.kind == "video":
            raise ParameterError(f"{tech.name} is a video technique: it renders whole shots, "
                                 f"not single pictures; give it a video (brushwork run "
                                 f"{tech.name} CLIP.mp4 OUT.mp4)")
        out["seed"] = 0 if seed is None else seed  # reproducible by default, on every front end
        try:
            return cls.model_validate(out)
        except ValidationError as exc:  # only the seed can still be wrong here
            raise ParameterError(cls._explain(exc).replace(cls.technique_name(),
                                                            "render request", 1)) from None

    def for_video(self, video: Mapping[str, Any] | None = None) -> "RenderRequest":
        """This request as a video render (its video section filled in with defaults)."""
        if self.video is not None and not video:
            return self
        data = self.model_dump()
        data["video"] = _deep_merge(data.get("video") or {}, dict(video or {}))
        return type(self).parse(data)

    # ------------------------------------------------------------------ using one
    def technique_object(self):
        """The registered :class:`~brushwork.registry.Technique`."""
        from . import registry

        return registry.get_technique(self.technique)

    def technique_params(self) -> Params:
        """The technique's validated parameters."""
        return self.technique_object().params.parse(self.params)

    def temporal_method(self):
        """The registered temporal method of a video request."""
        from .video.temporal import get_temporal

        if self.video is None:
            raise ParameterError("not a video request")
        return get_temporal(self.video.temporal)

    def temporal_options(self) -> Params:
        """The temporal method's validated parameters."""
        return self.temporal_method().params.parse(self.video.temporal_params)

    def spec(self) -> str:
        """``name[:preset]``."""
        return self.technique + (f":{self.preset}" if self.preset else "")

    def dump(self) -> dict[str, Any]:
        """The canonical JSON form (what the render report holds)."""
        return self.model_dump(mode="json")

    def identity(self) -> dict[str, Any]:
        """What the pixels depend on: the dump without the informational preset name, and
        without the seed for a picture of a technique that draws no random numbers (a video
        keeps it: its temporal method may draw them, as keyframes' PatchMatch does), so a
        batch does not render such a picture again because only the seed changed."""
        out = self.dump()
        del out["preset"]
        if self.video is None and not self.technique_object().stochastic:
            del out["seed"]
        return out

    @classmethod
    def json_schema_for(cls, tech) -> dict[str, Any]:
        """JSON schema of a request for technique *tech*: its params and, for video, the
        temporal methods that apply with their parameters."""
        from .video.temporal import default_temporal, temporal_methods

        schema = cls.json_schema()
        methods = {n: m for n, m in temporal_methods().items() if tech.kind in m.kinds}
        schema["properties"]["params"] = tech.params.json_schema()
        schema["temporal_methods"] = {n: m.params.json_schema() for n, m in methods.items()}
        schema["default_temporal"] = default_temporal(tech.kind, tech.name)
        return schema


def _deep_merge(base: dict, top: dict) -> dict:
    out = dict(base)
    for k, v in top.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, Mapping) and isinstance(
            out.get(k), Mapping) else v
    return out


def _nested(model: type[Params], value, where: str) -> Params:
    """*value* validated as *model*, with *where* (``video.cuts``) naming it in errors."""
    if isinstance(value, model):
        return value
    if not isinstance(value, Mapping):
        raise ParameterError(f"render request: {where} must be a table, got {value!r}")
    try:
        return model.parse(value)
    except ParameterError as exc:
        raise ParameterError(str(exc).replace(model.technique_name(), where, 1)) from None


def _guides(tech, guides, extra=()) -> dict[str, str]:
    """The guide files of a request; *extra* names guides the request's temporal methods
    may read beside the technique's own."""
    import os

    if not isinstance(guides, Mapping):
        raise ParameterError("render request: guides must be a table of guide name -> file")
    out = {}
    for name, path in guides.items():
        if path is None:
            continue
        if name not in tech.guides and name not in extra:
            takes = (*tech.guides, *extra)
            raise ParameterError(f"{tech.name} takes no {name} guide; it takes "
                                 f"{', '.join(takes) or 'none'}")
        if not isinstance(path, (str, os.PathLike)):
            raise ParameterError(f"render request: guide {name} must be a file path, got "
                                 f"{type(path).__name__} (pass arrays to the technique itself)")
        out[name] = os.fsdecode(path)
    return out


def _check_video_guides(tech, guides, temporal: str, extra) -> None:
    """On video, a guide must be read by the technique (a video technique's) or by the
    chosen temporal method; the picture guides of the painters are for single pictures."""
    if tech.kind == "video":
        return
    unread = [g for g in guides if temporal not in extra.get(g, ())]
    if not unread:
        return
    used = " and ".join(f"--{g.replace('_', '-')}" for g in unread)
    readers = sorted({m for g in unread for m in extra.get(g, ())})
    many = len(unread) > 1
    if readers:
        raise ParameterError(f"{used} appl{'y' if many else 'ies'} with --temporal "
                             f"{' or '.join(readers)} (this render's temporal method is "
                             f"{temporal})")
    raise ParameterError(f"{used} {'are guides' if many else 'is a guide'} for single pictures; "
                         f"{'they do' if many else 'it does'} not apply to videos")


def _video(tech, video) -> VideoRequest:
    from .video.temporal import default_temporal, get_temporal

    if isinstance(video, VideoRequest):
        video = video.model_dump()
    if not isinstance(video, Mapping):
        raise ParameterError(f"render request: video must be a table, got {video!r}")
    data = {str(k).replace("-", "_"): v for k, v in video.items()}
    method = get_temporal(data.get("temporal") or default_temporal(tech.kind, tech.name))
    method.check(tech)
    data["temporal"] = method.name
    data["temporal_params"] = _nested(method.params, data.get("temporal_params") or {},
                                      f"temporal method {method.name}").model_dump(mode="json")
    for field, (model, _) in VideoRequest.groups().items():
        data[field] = _nested(model, data.get(field) or {}, f"video.{field}")
    start, stop = data.get("start"), data.get("stop")
    if isinstance(start, int) and isinstance(stop, int) and stop <= start:
        raise ParameterError(f"video: stop ({stop}) must be after start ({start})")
    return _nested(VideoRequest, data, "video")


def load_request_config(path) -> dict[str, Any]:
    """A config file as request layers: ``{"params": ..., "seed": ..., "video": ...}``.

    The file is TOML: the technique's parameters as top-level keys or in a ``[params]``
    table; optionally ``seed``, ``[svg]``, ``[output]`` and ``[video]`` (with
    ``[video.encoder]``, ``[video.driver]``, ``[video.cuts]`` and ``[video.temporal_params]``),
    the same structure as a request's JSON dump.  Refused before reading: anything but a
    regular file, or one over 1 MiB (a config is a few lines).
    """
    import os
    import stat

    limit = 1 << 20
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"cannot read config '{path}': not a regular file")
        if st.st_size > limit:
            raise InputError(f"cannot read config '{path}': {st.st_size} bytes is too big for a "
                             f"config file (at most {limit})")
        with open(path, "rb") as fh:
            data = tomllib.loads(fh.read(limit + 1).decode("utf-8"))
    except FileNotFoundError:
        raise InputError(f"cannot read config '{path}': no such file") from None
    except UnicodeDecodeError:
        raise InputError(f"cannot read config '{path}': not UTF-8 text") from None
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"cannot read config '{path}': {exc}") from None
    request_keys = {"seed", "svg", "video", "guides", "preset", "output"}
    params = data.get("params", {k: v for k, v in data.items()
                                 if k not in request_keys | {"technique", "summary"}})
    if not isinstance(params, dict):
        raise InputError(f"config '{path}': [params] must be a table")
    out: dict[str, Any] = {"params": params}
    out.update({k: data[k] for k in request_keys & set(data)})
    return out
