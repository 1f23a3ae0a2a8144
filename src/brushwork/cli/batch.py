"""``brushwork batch NAME[:PRESET] IN_DIR OUT_DIR``: a folder of photos and videos.

The options are generated, as ``run``'s are: the technique's parameters, the request's
(video, SVG, depth; :mod:`.request_options`) and the batch's own
(:class:`~brushwork.batch.folder.BatchParams`: ``--recursive``, ``--pattern``,
``--extension``, ``--video-format``, ``--workers``, ``--scheduler``, ``--force``).  The work
is :func:`brushwork.batch.run_batch`'s; this module reads options and prints the summary.
Exit status 0 when every file is done or skipped, 1 when one failed (the others are done),
2 for a bad option or folder (before any work).
"""

from __future__ import annotations

import click

from .app import SEED, BrushworkCommand, Mode, ProgressBar, choose_seed, cli, note
from .options import collect_overrides, option_for, parameter_options

__all__ = ["batch_command"]

_USAGE = "IN_DIR OUT_DIR [--PARAM VALUE]..."
# run options that mean one render of one file: a batch has its own (its report stays)
_NOT_FOR_BATCH = {"resume", "job_dir", "debug_dir", "debug_frames", "coherence"}


@cli.command("batch", options_metavar="",
             context_settings={"ignore_unknown_options": True, "allow_extra_args": True,
                               "help_option_names": []})
@click.argument("spec", metavar="NAME[:PRESET]", required=False)
@click.argument("rest", nargs=-1, type=click.UNPROCESSED, metavar=_USAGE)
@click.pass_context
def batch_command(ctx: click.Context, spec: str | None, rest: tuple[str, ...]) -> None:
    """Stylize every image and video of IN_DIR into OUT_DIR (names mirrored).

    Files already rendered from the same request and input are skipped; a bad file fails
    alone (exit status 1 at the end).  `brushwork batch NAME --help` lists every option.
    With --scheduler, IN_DIR and OUT_DIR must be reachable by every worker at the same paths
    (a shared folder).
    """
    if spec is None:
        click.echo(ctx.get_help(), err=True)
        ctx.exit(2)
    if spec in ("-h", "--help"):
        click.echo(ctx.get_help())
        ctx.exit(0)
    if _local_pool_wanted(rest):
        from ..batch.executors import start_fork_server

        start_fork_server()  # its workers load while the technique's options are built
    from .. import registry

    tech, preset = registry.resolve(spec)
    command = _technique_batch(tech, preset)
    code = command.main(args=list(rest), prog_name=f"{ctx.command_path} {spec}",
                        standalone_mode=False, obj=ctx.obj)
    if code:
        ctx.exit(code)


def _local_pool_wanted(args) -> bool:
    """Whether the arguments ask for a local pool (``--workers`` above 1, no
    ``--scheduler``), read before they are parsed (a guess only: the pool starts anyway)."""
    args = list(args)
    workers = 1
    for i, arg in enumerate(args):
        if arg == "--scheduler" or arg.startswith("--scheduler="):
            return False
        value = (arg.split("=", 1)[1] if arg.startswith("--workers=") else
                 args[i + 1] if arg == "--workers" and i + 1 < len(args) else None)
        if value is not None and value.isdigit():
            workers = int(value)
    return workers > 1


def _technique_batch(tech, preset: str | None) -> click.Command:
    from ..batch.folder import BatchParams
    from .request_options import request_options

    request_opts = request_options(tech, video=True)
    dropped = {d for d in request_opts.run if d in _NOT_FOR_BATCH}
    request_opts.options = [o for o in request_opts.options if o.name not in dropped]
    request_opts.run -= dropped
    batch_names = set(BatchParams.model_fields)
    taken = set(tech.params.model_fields) | request_opts.dests
    batch_opts = []
    for info in BatchParams.describe():
        opt = option_for(info)
        if info.name in taken:  # a technique's own parameter of that name wins
            continue
        opt.help = "[batch] " + (opt.help or "")
        batch_opts.append(opt)

    @click.pass_obj
    def callback(mode: Mode, in_dir, out_dir, config, seed, **values):
        given = request_opts.pop(values)
        settings = {k: values.pop(k) for k in list(values) if k in batch_names}
        return _run(tech, preset, mode, in_dir, out_dir, config, seed, values, given,
                    request_opts, {k: v for k, v in settings.items() if v is not None})

    params = [
        click.Argument(["in_dir"], type=click.Path(path_type=str)),
        click.Argument(["out_dir"], type=click.Path(path_type=str)),
        click.Option(["--config"], type=click.Path(dir_okay=False, path_type=str), default=None,
                     help="TOML file of the request: parameter values, seed, [svg], [output], "
                          "[video] (see `brushwork show NAME --json`)."),
        click.Option(["--seed", "seed"], type=SEED, default=None,
                     help="Seed of stochastic techniques: the same seed gives the same "
                          "pictures; 'random' draws one and prints it. [default: 0]"),
        *parameter_options(tech.params),
        *request_opts.options,
        *batch_opts,
    ]
    doc = (f"{tech.summary}\n\nEvery image and video of IN_DIR is rendered into OUT_DIR with "
           "the same name (images keep their extension unless --extension, videos become "
           "--video-format); files already done from the same request and input are skipped. "
           "Parameter layers, later wins: defaults < preset < --config < options.  The "
           "[video] options apply to the videos.  With --scheduler, IN_DIR and OUT_DIR must be "
           "reachable by every worker at the same paths (a shared folder).")
    return BrushworkCommand(tech.name, params=params, callback=callback, help=doc,
                            context_settings={"help_option_names": ["-h", "--help"],
                                              "max_content_width": 100})


def _run(tech, preset, mode: Mode, in_dir, out_dir, config, seed, values, given, request_opts,
         settings) -> int:
    from ..batch.folder import BatchParams
    from ..batch.work import run_batch
    from ..request import RenderRequest, load_request_config
    from ..runner import write_report

    video = request_opts.video_request(given["video"], given["video"].get("temporal"))
    video.pop("__method__", None)
    layers = load_request_config(config) if config else None
    seed = choose_seed(seed, mode, layers)
    spec = tech.name + (f":{preset}" if preset else "")
    with_video = bool(video) or bool((layers or {}).get("video"))
    request = RenderRequest.build(spec, collect_overrides(tech.params, values), seed=seed,
                                  svg=given["svg"] or None, output=given["output"] or None,
                                  video=video if with_video else None, config=layers)
    params = BatchParams.parse(settings)
    bar = ProgressBar(mode.quiet)
    try:
        result = run_batch(request, in_dir, out_dir, params, progress=bar)
    finally:
        bar.close()
    report = given["run"].get("report")
    if report is not None:
        write_report(report, result.report())
    _summary(result, mode)
    return 1 if result.failed else 0


def _summary(result, mode: Mode) -> None:
    """The files (stdout: a table on a terminal, else one tab-separated line each: status,
    input, output, seconds, reason) and the counts (stderr, unless quiet)."""
    from rich.console import Console
    from rich.table import Table

    console = Console(soft_wrap=False)
    if result.files and not console.is_terminal:  # a pipe or a log: one line a file, by tabs
        for f in result.files:
            seconds = "" if f.status == "skipped" else f"{f.seconds:.1f}"
            click.echo("\t".join((f.status, f.input, f.output, seconds, f.reason or "")))
    elif result.files:
        table = Table(title=f"brushwork batch ({result.executor}, {result.workers} "
                            f"worker{'s' if result.workers != 1 else ''})")
        for col in ("input", "output", "status", "seconds", "reason"):
            table.add_column(col, overflow="fold")
        style = {"done": "green", "skipped": "dim", "failed": "red"}
        for f in result.files:
            table.add_row(f.input, f.output, f"[{style[f.status]}]{f.status}[/]",
                          "" if f.status == "skipped" else f"{f.seconds:.1f}", f.reason or "")
        console.print(table)
    if not mode.quiet:
        note(f"{len(result.done)} done, {len(result.skipped)} skipped, {len(result.failed)} "
             f"failed in {result.seconds:.1f} s" if result.files else "no image or video found",
             alarm=bool(result.failed))
