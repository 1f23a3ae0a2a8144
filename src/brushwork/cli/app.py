"""The ``brushwork`` click group and what every sub-command shares: the mode (quiet,
traceback), the progress bar, the stderr console and how arguments are read.

Two things click does not do by itself, done here for every sub-command:

* the global options (``-q``/``--quiet``, ``--traceback``) may stand anywhere on the command
  line, before or after the sub-command and its arguments (up to a ``--``):
  :class:`BrushworkGroup` moves them in front before parsing;
* a boolean option takes the values ``brushwork show`` prints as well as the flag forms:
  ``--edges``, ``--no-edges``, ``--edges false``, ``--edges=yes`` (:class:`BrushworkCommand`).

Sub-command modules (:mod:`.commands`, :mod:`.coherence`, :mod:`.gallery`) import this
module and register on :data:`cli`; :mod:`.main` imports them and runs the group, so imports
only go one way (main -> commands -> app).
"""

from __future__ import annotations

import logging
import sys
import threading
import time

import click

from ..server.client import NO_SERVER_FLAG

__all__ = ["cli", "Mode", "ProgressBar", "stderr_console", "note", "DEFAULT_DEMO",
           "BrushworkCommand", "BrushworkGroup", "GLOBAL_FLAGS", "BOOLEAN_WORDS", "flag_values", "hoist_globals",
           "Seed", "SEED", "choose_seed"]

DEFAULT_DEMO = "abstraction:toon"

GLOBAL_FLAGS = ("-q", "--quiet", "--traceback", NO_SERVER_FLAG)
"""The group's options that may stand anywhere on the command line."""

BOOLEAN_WORDS = {"true": True, "false": False, "yes": True, "no": False, "on": True,
                 "off": False, "1": True, "0": False}
"""What a boolean option takes as a value (any case): ``--edges false`` is ``--no-edges``."""


def hoist_globals(args: list[str]) -> list[str]:
    """*args* with the :data:`GLOBAL_FLAGS` found before a ``--`` moved to the front."""
    front, rest = [], []
    for i, arg in enumerate(args):
        if arg == "--":
            rest.extend(args[i:])
            break
        (front if arg in GLOBAL_FLAGS else rest).append(arg)
    return front + rest


def flag_values(command: click.Command, args: list[str],
                ctx: click.Context | None = None) -> list[str]:
    """*args* with every ``--flag VALUE`` / ``--flag=VALUE`` of a boolean ``--flag/--no-flag``
    option of *command* rewritten to the flag form (VALUE one of :data:`BOOLEAN_WORDS`);
    ``--`` ends the options."""
    flags: dict[str, tuple[str, str]] = {}
    for p in command.params:
        if isinstance(p, click.Option) and p.is_flag and p.secondary_opts:
            for name in p.opts:
                flags[name] = (name, p.secondary_opts[0])
    if not flags:
        return list(args)
    out: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        if arg == "--":
            out.extend(args[i:])
            break
        name, eq, value = arg.partition("=")
        if eq and name in flags:
            if value.lower() not in BOOLEAN_WORDS:
                raise click.BadParameter(f"{value!r} is not a boolean: use true or false, "
                                         f"or {flags[name][0]} / {flags[name][1]}",
                                         ctx=ctx, param_hint=f"'{name}'")
            out.append(flags[name][0] if BOOLEAN_WORDS[value.lower()] else flags[name][1])
        elif arg in flags and i + 1 < len(args) and args[i + 1].lower() in BOOLEAN_WORDS:
            out.append(flags[arg][0] if BOOLEAN_WORDS[args[i + 1].lower()] else flags[arg][1])
            i += 1
        else:
            out.append(arg)
        i += 1
    return out


class BrushworkCommand(click.Command):
    """A sub-command whose boolean options also take ``true``/``false`` (:func:`flag_values`)."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        return super().parse_args(ctx, flag_values(self, args, ctx))


class BrushworkGroup(click.Group):
    """The ``brushwork`` group: global options anywhere (:func:`hoist_globals`); with no
    arguments at all, the help on stderr and exit status 2 (a usage error)."""

    command_class = BrushworkCommand
    loader = None
    """Imports the sub-command modules, on the first need of a sub-command or of their list
    (:func:`brushwork.cli.main.load_commands`): ``--version`` does without them."""

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        self._load()
        return super().get_command(ctx, cmd_name)

    def list_commands(self, ctx: click.Context) -> list[str]:
        self._load()
        return super().list_commands(ctx)

    def _load(self) -> None:
        loader, self.loader = self.loader, None
        if loader is not None:
            loader()

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if not args and not ctx.resilient_parsing:
            click.echo(ctx.get_help(), err=True)
            ctx.exit(2)
        return super().parse_args(ctx, hoist_globals(list(args)))


class Seed(click.ParamType):
    """A seed: a non-negative integer, or ``random`` (drawn by the command, which prints it)."""

    name = "seed"
    RANDOM = "random"

    def get_metavar(self, param, ctx=None) -> str:  # click 8.1 passes no ctx
        return "INT|random"

    def convert(self, value, param, ctx):
        if isinstance(value, int) and not isinstance(value, bool):
            seed = value
        elif isinstance(value, str) and value.strip().lower() == self.RANDOM:
            return self.RANDOM
        else:
            try:
                seed = int(str(value).strip())
            except ValueError:
                self.fail(f"{value!r} is not a seed: give a non-negative integer or 'random'",
                          param, ctx)
        if seed < 0:
            self.fail(f"{seed} is negative: give a non-negative integer or 'random'", param, ctx)
        return seed

    @staticmethod
    def draw() -> int:
        """A fresh seed from the operating system's entropy."""
        import secrets

        return secrets.randbelow(2**32)


SEED = Seed()


def choose_seed(seed, mode: Mode, layers=None) -> int | None:
    """The seed a command renders with: *seed* as given, one drawn for ``random`` (printed on
    stderr as ``seed N`` unless quiet, so the run can be repeated), the config's (*layers*)
    when none was given (None: the request takes it from there), else 0."""
    if seed == Seed.RANDOM:
        seed = Seed.draw()
        if not mode.quiet:
            note(f"seed {seed}")
        return seed
    if seed is None:
        return None if (layers or {}).get("seed") is not None else 0
    return seed


class Mode:
    """Options shared by every sub-command."""

    def __init__(self, quiet: bool = False, traceback: bool = False) -> None:
        self.quiet = quiet
        self.traceback = traceback


def stderr_console():
    from rich.console import Console

    return Console(stderr=True)


def note(text: str, *, alarm: bool = False) -> None:
    """One line on stderr, dim (red with *alarm*) on a terminal and plain elsewhere: what a
    command says it did.  click's, not rich's: importing rich is 25 ms of a cold ``run``."""
    click.secho(text, err=True, dim=not alarm, fg="red" if alarm else None)


class Terminated(BaseException):
    """Raised in the main thread when the process receives SIGTERM during a command."""


TERMINATING = threading.Event()
"""Set by the SIGTERM handler.  The handler also raises :class:`Terminated`, but an exception
raised while the main thread is inside a C callback (numba, llvmlite, a finalizer) is dropped
there; the progress callback, called at every step of the work, raises it again."""

INTERRUPTED = threading.Event()
"""Set when a Ctrl-C's :class:`KeyboardInterrupt` was dropped in a C callback (see
:data:`TERMINATING`; :func:`brushwork.cli.main._signals_raise` notices the drop); the
progress callback raises it again."""


class ProgressBar:
    """A progress callback that shows a bar on stderr once work has lasted about a second
    (and the point where a SIGTERM or a Ctrl-C that was swallowed stops the work:
    :data:`TERMINATING`, :data:`INTERRUPTED`)."""

    DELAY = 1.0

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.start = time.perf_counter()
        self.bar = None
        self.task = None

    def __call__(self, done: int, total: int, label: str) -> None:
        if TERMINATING.is_set():
            raise Terminated
        if INTERRUPTED.is_set():
            raise KeyboardInterrupt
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


def _print_version(ctx: click.Context, value: bool) -> None:
    """``--version``, as click's version option prints it; the version is looked up only then
    (``importlib.metadata`` costs a twentieth of a second, most of ``--help``'s budget)."""
    if not value or ctx.resilient_parsing:
        return
    from .. import __version__

    click.echo(f"brushwork, version {__version__}")
    ctx.exit()


def _setup_logging(quiet: bool) -> None:
    log = logging.getLogger("brushwork")
    log.handlers[:] = []
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("brushwork: %(message)s"))
    log.addHandler(handler)
    log.setLevel(logging.WARNING if quiet else logging.INFO)
    log.propagate = False


@click.group(cls=BrushworkGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True,
              callback=lambda ctx, param, value: _print_version(ctx, value),
              help="Show the version and exit.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar or notes on stderr.")
@click.option("--traceback", is_flag=True, help="Show the full traceback of an error.")
@click.option(NO_SERVER_FLAG, "no_server", is_flag=True,
              help="Run in this process even when a render server runs (`brushwork server`; "
                   "BRUSHWORK_SERVER=off does the same, =auto starts one).")
@click.pass_context
def cli(ctx: click.Context, quiet: bool, traceback: bool, no_server: bool) -> None:
    """Turn photos into artwork: toon abstraction, oil paint, line drawing, brush strokes.

    \b
    brushwork list                              what techniques there are
    brushwork show abstraction                  their parameters and presets
    brushwork run abstraction:toon in.jpg out.png --bins 6
    brushwork demo                              stylize a bundled photo into ./brushwork-demo
    """
    ctx.obj = Mode(quiet=quiet, traceback=traceback)
    _setup_logging(quiet)
