"""The ``brushwork`` click group and what every sub-command shares: the mode (quiet,
traceback), the progress bar and the stderr console.

Sub-command modules (:mod:`.commands`, :mod:`.coherence`, :mod:`.gallery`) import this
module and register on :data:`cli`; :mod:`.main` imports them and runs the group, so imports
only go one way (main -> commands -> app).
"""

from __future__ import annotations

import logging
import sys
import time

import click

from .. import __version__

__all__ = ["cli", "Mode", "ProgressBar", "stderr_console", "DEFAULT_DEMO"]

DEFAULT_DEMO = "abstraction:toon"


class Mode:
    """Options shared by every sub-command."""

    def __init__(self, quiet: bool = False, traceback: bool = False) -> None:
        self.quiet = quiet
        self.traceback = traceback


def stderr_console():
    from rich.console import Console

    return Console(stderr=True)


class ProgressBar:
    """A progress callback that shows a bar on stderr once work has lasted about a second."""

    DELAY = 1.0

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.start = time.perf_counter()
        self.bar = None
        self.task = None

    def __call__(self, done: int, total: int, label: str) -> None:
        if self.quiet:
            return
        if self.bar is None:
            if time.perf_counter() - self.start < self.DELAY:
                return
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            console = stderr_console()
            if not console.is_terminal:  # a log file or pipe gets no bar (nor stray blank lines)
                self.quiet = True
                return
            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                                console=console, transient=True)
            self.bar.start()
            self.task = self.bar.add_task(label or "working", total=total)
        self.bar.update(self.task, completed=done, total=total, description=label or "working")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _setup_logging(quiet: bool) -> None:
    log = logging.getLogger("brushwork")
    log.handlers[:] = []
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("brushwork: %(message)s"))
    log.addHandler(handler)
    log.setLevel(logging.WARNING if quiet else logging.INFO)
    log.propagate = False


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, "--version", prog_name="brushwork")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar or notes on stderr.")
@click.option("--traceback", is_flag=True, help="Show the full traceback of an error.")
@click.pass_context
def cli(ctx: click.Context, quiet: bool, traceback: bool) -> None:
    """Turn photos into artwork: toon abstraction, oil paint, line drawing, brush strokes.

    \b
    brushwork list                              what techniques there are
    brushwork show abstraction                  their parameters and presets
    brushwork run abstraction:toon in.jpg out.png --bins 6
    brushwork demo                              stylize a bundled photo into ./brushwork-demo
    """
    ctx.obj = Mode(quiet=quiet, traceback=traceback)
    _setup_logging(quiet)
