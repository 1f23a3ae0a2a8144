"""The ``brushwork`` command.

Errors are caught once, here: a :class:`~brushwork.errors.BrushworkError` or a usage error prints
one line on stderr and exits with 2; Ctrl-C exits with 130; anything else is a bug and exits with
1 (``--traceback`` prints the whole story).  Heavy modules (numba, OpenCV) load only when a
command needs them, so ``brushwork --help`` is instant.
"""

from __future__ import annotations

import enum
import sys

import click

from ..errors import BrushworkError
from . import commands  # noqa: F401  (registers the sub-commands on `cli`)
from .app import DEFAULT_DEMO, Mode, cli


class ExitCode(enum.IntEnum):
    OK = 0
    INTERNAL_ERROR = 1
    BAD_INPUT = 2  # bad usage, bad parameter, bad file
    INTERRUPTED = 130


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns (and exits with) the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    show_traceback = "--traceback" in args
    code = ExitCode.OK
    try:
        cli.main(args=args, prog_name="brushwork", standalone_mode=False)
    except click.exceptions.Exit as exc:
        code = exc.exit_code
    except click.exceptions.Abort:
        click.echo("brushwork: interrupted", err=True)
        code = ExitCode.INTERRUPTED
    except click.ClickException as exc:
        if show_traceback:
            raise
        hint = ""
        if isinstance(exc, click.UsageError) and exc.ctx is not None:
            hint = f" (see `{exc.ctx.command_path} --help`)"
        click.echo(f"brushwork: error: {_one_line(exc.format_message())}{hint}", err=True)
        code = ExitCode.BAD_INPUT
    except BrushworkError as exc:
        if show_traceback:
            raise
        click.echo(f"brushwork: error: {_one_line(str(exc))}", err=True)
        code = ExitCode.BAD_INPUT
    except KeyboardInterrupt:
        click.echo("brushwork: interrupted", err=True)
        code = ExitCode.INTERRUPTED
    except Exception as exc:  # a bug: say so, briefly, unless asked for the whole story
        if show_traceback:
            raise
        click.echo(f"brushwork: internal error: {type(exc).__name__}: {_one_line(str(exc))} "
                   "(run again with --traceback and report it)", err=True)
        code = ExitCode.INTERNAL_ERROR
    if argv is None:
        sys.exit(int(code))
    return int(code)


def _one_line(text: str) -> str:
    return " ".join(text.split())


__all__ = ["cli", "main", "ExitCode", "Mode", "DEFAULT_DEMO"]
