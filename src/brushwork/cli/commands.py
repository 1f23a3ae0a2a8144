"""The sub-commands: ``list``, ``show``, ``run``, ``demo`` (and ``coherence``, from
:mod:`.coherence`, ``gallery`` and ``warmup``).

``run`` turns its options into a :class:`~brushwork.request.RenderRequest` and hands it to
:func:`brushwork.runner.run_file`, which renders an image or, for an input whose content is
a video (or a folder of frames or a frame pattern), a video through the driver's steps.  No
run logic lives here.  Video options given for an image are an error, and image-only options
for a video.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from .app import (SEED, DEFAULT_DEMO, BrushworkCommand, Mode, ProgressBar, choose_seed,
                  note, cli)

def _registry():
    from .. import registry

    return registry


@cli.command("list")
def list_command() -> None:
    """Table of techniques: name, kind, summary, paper and year."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title="brushwork techniques", show_lines=False)
    for col in ("name", "kind", "summary", "paper"):
        table.add_column(col, overflow="fold")
    for tech in _registry().techniques().values():
        papers = "; ".join(r.short for r in tech.references)
        presets = ", ".join(tech.presets)
        name = tech.name + (f"\n[dim]:{presets.replace(', ', ' :')}[/dim]" if presets else "")
        table.add_row(name, tech.kind, tech.summary, papers)
    console = Console()
    console.print(table)
    from ..video.temporal import default_temporal, temporal_methods

    methods = Table(title="temporal methods for video (--temporal)", show_lines=False)
    for col in ("name", "applies to", "summary", "paper"):
        methods.add_column(col, overflow="fold",
                           min_width=len("default for strokes") if col == "applies to" else None)
    defaults = {default_temporal(k): k for k in ("image", "strokes")}
    for m in temporal_methods().values():
        if m.techniques:  # made for some techniques only: their default
            defaults[m.name] = ", ".join(m.techniques)
        kinds = "/".join(m.techniques or m.kinds) + (f"\n[dim]default for {defaults[m.name]}[/dim]"
                                                      if m.name in defaults else "")
        methods.add_row(m.name, kinds, m.summary, "; ".join(r.short for r in m.references))
    console.print(methods)


@cli.command("show")
@click.argument("spec", metavar="NAME[:PRESET]")
@click.option("--json", "as_json", is_flag=True,
              help="Print the parameters' JSON schema (and the render request's, as 'request').")
def show_command(spec: str, as_json: bool) -> None:
    """Every parameter of a technique (type, default, range, symbol, help) and its presets."""
    from .options import show_value

    reg = _registry()
    tech, preset = reg.resolve(spec)
    if as_json:
        from ..request import RenderRequest

        schema = tech.params.json_schema()
        schema["request"] = RenderRequest.json_schema_for(tech)
        if tech.guides:
            from ..guides import GUIDES

            schema["guides"] = {g: {"metavar": GUIDES[g].metavar,
                                    "description": GUIDES[g].description} for g in tech.guides}
        if preset:
            schema["preset"] = {"name": preset, "values": dict(tech.preset(preset).values)}
        click.echo(json.dumps(schema, indent=2, ensure_ascii=False))
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(f"[bold]{tech.name}[/bold] ({tech.kind}) — {tech.summary}")
    for ref in tech.references:
        console.print(f"  {ref}", style="dim")
    values = tech.preset(preset).values if preset else {}
    table = Table(title=f"parameters{f' (preset {preset})' if preset else ''}")
    for col in ("option", "type", "default", "allowed"):
        table.add_column(col, no_wrap=True)
    table.add_column("symbol: help", overflow="fold", min_width=24, ratio=1)
    for info in tech.params.describe():
        default = values.get(info.name, info.default)
        symbol = f"[bold]{info.symbol}[/bold]: " if info.symbol else ""
        table.add_row("--" + info.name.replace("_", "-"), info.type_name, show_value(default),
                      info.allowed, symbol + info.description)
    console.print(table)
    if tech.guides:
        from ..guides import GUIDES

        console.print("guides (user guidance, files):")
        for g in tech.guides:
            console.print(f"  --{g} {GUIDES[g].metavar}  {GUIDES[g].description}")
    if tech.presets:
        console.print("presets:")
        for name, p in tech.presets.items():
            console.print(f"  {tech.name}:{name}  {p.summary}")




class _RunCommand(click.Command):
    """``run`` keeps its raw arguments: the technique's command parses them again, and a
    ``--`` among them (which click would swallow) must reach it to end the options there."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        ctx.meta[_RAW_ARGS] = list(args)
        return super().parse_args(ctx, args)


_RAW_ARGS = "brushwork.run.args"


def _options_part(args: list[str]) -> list[str]:
    """The arguments before a ``--`` (those that may be options)."""
    return args[:args.index("--")] if "--" in args else args


@cli.command("run", cls=_RunCommand, options_metavar="",
             context_settings={"ignore_unknown_options": True, "allow_extra_args": True,
                               "help_option_names": []})
@click.argument("spec", metavar="NAME[:PRESET]", required=False)
@click.argument("rest", nargs=-1, type=click.UNPROCESSED,
                metavar="INPUT OUTPUT [--PARAM VALUE]... [-- FILE...]")
@click.pass_context
def run_command(ctx: click.Context, spec: str | None, rest: tuple[str, ...]) -> None:
    """Stylize INPUT into OUTPUT: brushwork run NAME[:PRESET] INPUT OUTPUT [--PARAM VALUE ...]

    Parameter layers, later wins: defaults < preset < --config FILE.toml < options.
    `brushwork run NAME --help` lists the technique's options; `--` ends the options (for a
    file whose name starts with a dash).
    """
    raw = ctx.meta.get(_RAW_ARGS, [])
    if spec is None:  # nothing to run: the usage, as a usage error (exit 2)
        click.echo(ctx.get_help(), err=True)
        ctx.exit(2)
    if spec in ("-h", "--help"):
        click.echo(ctx.get_help())
        ctx.exit(0)
    tech, preset = _registry().resolve(spec)
    if raw[:1] == [spec]:
        args = raw[1:]
    elif raw[:2] == ["--", spec]:  # `run -- NAME ...`: everything after NAME is an argument
        args = ["--", *raw[2:]]
    else:
        args = list(rest)
    prog = f"{ctx.command_path} {spec}"
    # The [video] options come from every temporal method's parameters, which means importing
    # the video and stroke rooms (~0.2 s): a photo run does without them, and is parsed again
    # with them when its input turns out to be a video, its help is asked for, or an option
    # is unknown (a video option given for a photo then gets the message that says so).
    full = any(a in ("-h", "--help") for a in _options_part(args))
    try:
        _technique_command(tech, preset, ctx.obj, video=full).main(
            args=args, prog_name=prog, standalone_mode=False, obj=ctx.obj)
    except (_NeedsVideo, click.NoSuchOption) as exc:
        if full:
            raise _dashed_file(exc, args) from None
        command = _technique_command(tech, preset, ctx.obj, video=True)
        try:
            command.main(args=args, prog_name=prog, standalone_mode=False, obj=ctx.obj)
        except click.NoSuchOption as again:
            # an option unknown to both: suggest from the options of this kind of run
            if isinstance(exc, click.NoSuchOption) and not _video_run(args):
                raise _dashed_file(exc, args) from None
            raise _dashed_file(again, args) from None


def _video_run(args: list[str]) -> bool:
    """Whether *args* name a video input: some word that is not an option is one (click
    cannot say which word is INPUT once an option is unknown; an option's value is rarely a
    video)."""
    from ..runner import is_video_input

    words = [a for a in _options_part(args) if not a.startswith("-")]
    if "--" in args:
        words += args[args.index("--") + 1:]
    try:
        return any(is_video_input(w) for w in words[:4])
    except (OSError, ValueError):
        return False


def _dashed_file(exc: Exception, args: list[str]) -> Exception:
    """A NoSuchOption that is really a file whose name starts with a dash says how to give it."""
    import os

    if isinstance(exc, click.NoSuchOption):
        for arg in _options_part(args):
            if arg.startswith("-") and os.path.exists(arg):
                exc.message = (f"no such option {arg!r}; to name the file {arg!r}, end the "
                               f"options first: brushwork run NAME [OPTIONS] -- {arg} ...")
                exc.possibilities = None
                break
    return exc


class _NeedsVideo(Exception):
    """The input is a video: the command is built again with the [video] options."""


def _technique_command(tech, preset: str | None, mode: Mode, *,
                       video: bool = True) -> click.Command:
    from ..request import RenderRequest
    from .options import guide_options, parameter_options
    from .request_options import request_options

    with_video = video
    request_opts = request_options(tech, video=with_video)
    method_guides = {}
    if with_video and tech.kind != "video":
        from ..video.temporal import video_guides  # --mask of keyframes, rotoscope...

        method_guides = video_guides(tech)

    def callback(input, output, config, seed, **values):
        from ..runner import is_video_input

        given = request_opts.pop(values)
        guides = {k: values.pop(f"guide_{k}") for k in (*tech.guides, *method_guides)}
        media = "video" if is_video_input(input) else "image"
        if media == "video" and not with_video:
            raise _NeedsVideo
        request_opts.refuse(given, media)
        _run(tech, preset, input, output, config, seed, values, guides, given, request_opts,
             mode, media)

    params = [
        click.Argument(["input"], type=click.Path(path_type=str)),
        click.Argument(["output"], type=click.Path(path_type=str)),
        click.Option(["--config"], type=click.Path(dir_okay=False, path_type=str), default=None,
                     help="TOML file of the request: parameter values (top-level keys or a "
                          "[params] table), seed, [svg], [output], [video] (see `brushwork show "
                          "NAME --json`)."),
        _seed_option(),
        *parameter_options(tech.params),
        *guide_options(tech.guides),
        *guide_options(tuple(method_guides), {g: "[video] (--temporal " + " or ".join(ms) +
                                              ") " for g, ms in method_guides.items()}),
        *request_opts.options,
    ]
    doc = (f"{tech.summary}\n\nParameter layers, later wins: defaults < preset < --config < "
           "options.\n\nINPUT may also be a video, a folder of frames or a pattern such as "
           "frames/%05d.png; OUTPUT is then a video (.mp4, .mov) or a folder/pattern of PNGs, "
           "and the [video] options apply.")
    return BrushworkCommand(tech.name, params=params, callback=callback, help=doc,
                         context_settings={"help_option_names": ["-h", "--help"],
                                           "max_content_width": 100})


def _seed_option() -> click.Option:
    """``--seed INT|random``: the request's seed field; when it is not given (nor in a
    --config), the command passes 0, so the same command gives the same picture."""
    from ..request import RenderRequest

    info = RenderRequest.info("seed")
    return click.Option(["--seed", "seed"], type=SEED, default=None,
                        help=f"{info.description.split(' (')[0]}: the same seed gives the same "
                             "picture; 'random' draws one and prints it on stderr. [allowed: "
                             "integer >= 0 or random; default: 0]")


def _run(tech, preset, input: str, output: str, config, seed, values, guides, given,
         request_opts, mode: Mode, media: str) -> None:
    """Make the request from the options given and run it (:func:`brushwork.runner.run_file`)."""
    from ..request import RenderRequest, RunOptions, load_request_config
    from ..runner import run_file
    from .options import collect_overrides

    video = method = None
    if media == "video":
        video = request_opts.video_request(given["video"], given["video"].get("temporal"))
        method = video.pop("__method__", None)
    spec = tech.name + (f":{preset}" if preset else "")
    layers = load_request_config(config) if config else None
    seed = choose_seed(seed, mode, layers)
    if method is not None:  # a method's options for another method: say which applies
        chosen = RenderRequest.build(spec, config=layers, video={
            k: v for k, v in video.items() if k != "temporal_params"}).video.temporal
        if chosen != method:
            raise click.UsageError(f"--{method}-* options apply to --temporal {method}, not "
                                   f"{chosen}")
    request = RenderRequest.build(
        spec, collect_overrides(tech.params, values), seed=seed,
        guides={k: v for k, v in guides.items() if v is not None}, svg=given["svg"] or None,
        output=given["output"] or None,
        video=video, config=layers)
    options = RunOptions.parse(given["run"])
    bar = ProgressBar(mode.quiet)
    try:
        result = run_file(request, input, output, options=options, progress=bar)
    finally:
        bar.close()
    if mode.quiet:
        return
    if media == "video":
        shots = len(result.resets)
        fps = float(result.fps)
        # frames of the output; with --start, the input's frame too (the input's numbering)
        start = ((result.request.get("video") or {}).get("start") or 0)
        cuts = ", ".join(f"{c} ({c / fps:.2f} s" + (f"; input frame {c + start}" if start else "")
                         + ")" for c in result.cuts[:20])
        more = f" and {len(result.cuts) - 20} more" if len(result.cuts) > 20 else ""
        line = (f"wrote {result.output} ({result.frames} frames at {fps:g} fps, "
                f"{shots} shot{'s' if shots != 1 else ''}, {result.temporal}, "
                f"{result.frames / max(result.seconds, 1e-9):.1f} fps)"
                + (f"; scene cuts at frames {cuts}{more}" if cuts else "; no scene cut"))
    elif result.strokes is not None:
        line = f"wrote {result.output} ({result.strokes} strokes)"
    else:
        line = f"wrote {result.output}"
    note(line)


@cli.command("demo")
@click.argument("spec", metavar="[NAME[:PRESET]]", default=DEFAULT_DEMO, required=False)
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=Path("brushwork-demo"), show_default=True,
              help="Folder for the input, the result and a side-by-side picture.")
@click.option("--seed", type=SEED, default=0, show_default=True,
              help="Seed of stochastic techniques ('random': draw one and print it).")
@click.pass_obj
def demo_command(mode: Mode, spec: str, out_dir: Path, seed) -> None:
    """Stylize a photo bundled with scikit-image (the astronaut) and save it in --out."""
    import numpy as np
    from skimage import data

    from ..image import as_float32, to_rgb
    from ..io import images
    from ..progress import reporting

    tech, preset = _registry().resolve(spec)
    params = tech.resolve(preset)
    from ..runner import make_folder

    make_folder(out_dir)
    seed = choose_seed(seed, mode)
    photo = as_float32(data.astronaut())
    bar = ProgressBar(mode.quiet)
    try:
        with reporting(bar):
            result = tech.run(photo, params, seed=seed)
    finally:
        bar.close()
    label = spec.replace(":", "-")
    side = np.concatenate([to_rgb(photo), to_rgb(result)], axis=1)
    paths = [images.write_image(out_dir / "input.png", photo),
             images.write_image(out_dir / f"{label}.png", result),
             images.write_image(out_dir / "side-by-side.png", side)]
    for p in paths:
        click.echo(str(p))




from . import coherence  # noqa: E402,F401  (registers `brushwork coherence`)
from . import gallery  # noqa: E402,F401  (registers `brushwork gallery`)
from . import warmup  # noqa: E402,F401  (registers `brushwork warmup`)
