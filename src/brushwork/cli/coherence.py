"""``brushwork coherence``: the temporal coherence of a stylized video against its original.

(``brushwork run``'s video options are generated from the render request in
:mod:`.request_options`.)  The frame-range options are VideoRequest's own declarations.
"""

from __future__ import annotations

import json

import click

from .app import Mode, ProgressBar, cli
from .options import option_for, collect_overrides, parameter_options

__all__ = ["coherence_command"]


def _range_options():
    from ..request import VideoRequest

    return [option_for(VideoRequest.info(name)) for name in ("start", "stop", "fps")]


def _coherence_params():
    from ..metrics.temporal import CoherenceParams

    return CoherenceParams


@cli.command("coherence")
@click.argument("original", type=click.Path(path_type=str))
@click.argument("stylized", type=click.Path(path_type=str))
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON.")
@click.pass_obj
def coherence_command(mode: Mode, original: str, stylized: str, as_json: bool, **values) -> None:
    """Temporal coherence of STYLIZED against ORIGINAL: warping error, flicker, shower door.

    \b
    warping error  Lai et al. 2018: MSE of the next stylized frame warped back by the
                   original's flow, over pixels that are not occluded (lower is better)
    flicker        mean frame-to-frame change where the original is static (lower is better)
    shower door    0 marks move with the content, 1 glued to the screen, ~0.5 redrawn
    """
    from ..errors import InputError
    from ..io.video import open_reader
    from ..metrics.temporal import CoherenceMeter
    from ..progress import report, reporting

    from ..request import VideoRequest

    given = {k: values.pop(k) for k in ("start", "stop", "fps")}
    VideoRequest.parse({k: v for k, v in given.items() if v is not None})  # bounds, one line
    start, stop, fps = given["start"], given["stop"], given["fps"]
    if start is not None and stop is not None and stop <= start:
        raise click.UsageError(f"--stop ({stop}) must be after --start ({start})")
    params = _coherence_params().parse(collect_overrides(_coherence_params(), values))
    meter = CoherenceMeter(params)
    bar = ProgressBar(mode.quiet or as_json)
    with open_reader(original, start=start, stop=stop, fps=fps) as a, \
            open_reader(stylized, fps=fps) as b:
        na, nb = a.frame_count, b.frame_count
        if na is not None and nb is not None and na != nb:
            raise InputError(f"the videos differ in length: {original!r} has {na} frames"
                             f"{' in the range' if start or stop else ''}, {stylized!r} {nb}")
        if a.size != b.size:
            raise InputError(f"the videos differ in size: {original!r} is {a.size[0]} x "
                             f"{a.size[1]}, {stylized!r} {b.size[0]} x {b.size[1]}")
        try:
            with reporting(bar):
                fa, fb, t = iter(a), iter(b), 0
                while True:
                    x, y = next(fa, None), next(fb, None)
                    if x is None or y is None:
                        if x is not None or y is not None:
                            raise InputError(f"the videos differ in length: one ends after "
                                             f"{t} frames")
                        break
                    meter.update(x, y)
                    t += 1
                    report(t, na or 0, "coherence")
        finally:
            bar.close()
    res = meter.result()
    if as_json:
        click.echo(json.dumps({"original": original, "stylized": stylized, **res.as_dict()},
                              indent=2))
        return
    _print_table(original, stylized, res)


def _print_table(original: str, stylized: str, res) -> None:
    from rich.console import Console
    from rich.table import Table

    def show(v, fmt):
        return "n/a" if v is None else format(v, fmt)

    table = Table(title=f"coherence of {stylized} against {original} ({res.frames} frames)")
    for col in ("metric", "value", "pixels used", "meaning"):
        table.add_column(col, overflow="fold")
    table.add_row("warping error", show(res.warping_error, ".6f"), f"{res.valid_fraction:.0%}",
                  "Lai et al. 2018; 0 = every frame is the last one moved by the flow")
    table.add_row("flicker", show(res.flicker, ".5f"), f"{res.static_fraction:.0%}",
                  "mean change where the original is static; 0 = stable")
    table.add_row("shower door", show(res.shower_door, ".3f"), f"{res.moving_fraction:.0%}",
                  "0 = marks move with the content, 0.5 = redrawn, 1 = glued to the screen")
    Console().print(table)


for _opt in [*_range_options(), *parameter_options(_coherence_params())]:
    coherence_command.params.append(_opt)
