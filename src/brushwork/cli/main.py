"""The ``brushwork`` command.

Errors are caught once, here: a :class:`~brushwork.errors.BrushworkError` or a usage error prints
one line on stderr and exits with 2; Ctrl-C exits with 130 and SIGTERM (``kill``, a job
scheduler, ``timeout``) with 143 (128 + the signal's number, as a shell reports it), each with
one line; anything else is a bug and exits with 1 (``--traceback`` prints the whole story).

SIGTERM is handled like Ctrl-C: while a command runs, the signal raises :class:`Terminated` in
the main thread, so the same clean-up runs on the way out (an atomic write removes its
temporary file, a video render leaves its job folder resumable) and nothing is left half-written
at the output path.  :class:`Terminated` derives from :class:`BaseException`, not
:class:`Exception`, so no ``except Exception`` on the way swallows it.  Heavy modules (numba, OpenCV) load only when a
command needs them, so ``brushwork --help`` is instant.

A render server (``brushwork server start``, :mod:`brushwork.server`) may run the command
instead: the console script's :func:`main` first asks :func:`brushwork.server.client.forward`,
which imports only the standard library, and imports click and the sub-commands
(:func:`load_commands`) only when the command runs in this process.  ``main(argv)`` called
from Python always runs in this process.
"""

from __future__ import annotations

import contextlib
import enum
import gc
import os
import signal
import sys
import threading


class ExitCode(enum.IntEnum):
    OK = 0
    INTERNAL_ERROR = 1
    BAD_INPUT = 2  # bad usage, bad parameter, bad file
    INTERRUPTED = 130  # Ctrl-C: 128 + SIGINT
    TERMINATED = 143  # SIGTERM: 128 + SIGTERM


def _terminate(signum, frame):
    from .app import TERMINATING, Terminated

    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM must not cut the clean-up
    TERMINATING.set()  # for when the exception below is dropped in a C callback
    raise Terminated


@contextlib.contextmanager
def _signals_raise():
    """SIGTERM raises :class:`Terminated` inside the block (main thread only: elsewhere, as
    when a test runs the command in a worker thread, signals cannot be caught), and neither
    it nor a Ctrl-C is lost in a C callback: Python drops an exception raised there (numba
    compiling a kernel: LLVM's object cache calls back into Python) and prints 'Exception
    ignored on calling ctypes callback function' with a traceback; here the drop is silent,
    noted (:data:`~.app.TERMINATING`, :data:`~.app.INTERRUPTED`) and the exception raised
    again by the next progress report or at the end of the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    from .app import INTERRUPTED, TERMINATING, Terminated

    previous_hook = sys.unraisablehook

    def unraisable(info):
        if isinstance(info.exc_value, KeyboardInterrupt):
            INTERRUPTED.set()
        elif not isinstance(info.exc_value, Terminated):  # (TERMINATING is set already)
            previous_hook(info)

    TERMINATING.clear()
    INTERRUPTED.clear()
    previous = signal.signal(signal.SIGTERM, _terminate)
    sys.unraisablehook = unraisable
    try:
        yield
        if TERMINATING.is_set():  # it arrived and was dropped after the last progress report
            raise Terminated
        if INTERRUPTED.is_set():
            raise KeyboardInterrupt
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = previous_hook
        INTERRUPTED.clear()


def _finish_forwarded(outcome) -> int:
    """Report a command the render server ran: its last line on stderr, and if the job died
    of a signal it does not handle (SIGHUP, SIGKILL), the client dies of it too, as the shell
    would have seen an in-process run die; otherwise its exit code."""
    if outcome.message:
        print(outcome.message, file=sys.stderr, flush=True)
    if outcome.signal:
        sys.stdout.flush()
        signal.signal(outcome.signal, signal.SIG_DFL)
        os.kill(os.getpid(), outcome.signal)
    return outcome.code


START_UP_SECONDS = 2.0  # how long the console script runs without the cycle collector
_collector_paused = False


def _resume_collector() -> None:
    global _collector_paused
    if _collector_paused:
        _collector_paused = False
        gc.enable()


def pause_collector(seconds: float = START_UP_SECONDS) -> None:
    """Run without Python's cycle collector for the first *seconds* of the process.

    A cold ``brushwork run`` creates some 700 modules' worth of objects (numba's above all),
    and the collector, run by allocation counts, scanned them about 200 times: 0.08-0.18 s of
    the 1 s a one-photo command takes, to free next to nothing.  A timer turns it back on, so
    a long render, the studio or a server collects as usual after its start; a child forked
    meanwhile (a server in the foreground starting a job) turns it back on at once."""
    global _collector_paused
    if _collector_paused or not gc.isenabled():
        return
    gc.disable()
    _collector_paused = True
    timer = threading.Timer(seconds, _resume_collector)
    timer.daemon = True
    timer.start()


os.register_at_fork(after_in_child=_resume_collector)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script.

    Called without *argv* (the console script), a running render server may do the work
    (:func:`brushwork.server.client.forward`), and the process ends with the exit code
    (:func:`exit_process`; ``atexit`` handlers run, ``finally`` blocks around the call do
    not).  With *argv* it always runs in this process and returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    if argv is None:  # a process of its own (main(argv) from Python leaves the collector be)
        pause_collector()
        from ..server.client import forward

        forwarded = forward(args)
        if forwarded is not None:
            sys.exit(_finish_forwarded(forwarded))
    import click

    from ..errors import BrushworkError
    from .app import Terminated, cli

    cli.loader = load_commands  # imported when a sub-command or the list is needed
    show_traceback = "--traceback" in (args[:args.index("--")] if "--" in args else args)
    code = ExitCode.OK
    try:
        with _signals_raise():
            rv = cli.main(args=args, prog_name="brushwork", standalone_mode=False)
        if isinstance(rv, int) and not isinstance(rv, bool):  # ctx.exit(n): click returns n
            code = rv
    except Terminated:
        click.echo("brushwork: terminated", err=True)
        code = ExitCode.TERMINATED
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
        exit_process(int(code))
    return int(code)


def exit_process(code: int) -> None:
    """End the console script's process with *code*, skipping the interpreter's tear-down when
    nothing is left to wait for.

    Python's finalization clears every module and collects what they held: with numba and
    LLVM loaded, 0.15-0.25 s after a one-photo ``brushwork run`` has written its output (a
    quarter of the command).  When only daemon threads are left, the standard streams are
    flushed and the ``atexit`` handlers run (logging, temporary folders, multiprocessing),
    then the process exits at once (``os._exit``).  Otherwise (a thread still working) the
    interpreter ends as usual and waits for it.
    """
    import atexit

    if any(t.is_alive() and not t.daemon and t is not threading.main_thread()
           for t in threading.enumerate()):
        sys.exit(code)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (`brushwork list | head`) or stream
            pass
    atexit._run_exitfuncs()
    os._exit(code)


def _one_line(text: str) -> str:
    return " ".join(text.split())


__all__ = ["cli", "main", "ExitCode", "Terminated", "Mode", "DEFAULT_DEMO", "load_commands"]


def __getattr__(name):
    # the click group and what app.py shares, loaded (with every command) when first asked for
    if name in ("cli", "Terminated", "Mode", "DEFAULT_DEMO", "TERMINATING"):
        from . import app

        load_commands()
        return getattr(app, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# Keep load_commands last in this file and its import lines last in it: each registers a
# sub-command module's commands on `cli`, imported only when a command runs in this process
# (a call forwarded to the render server imports no click).
def load_commands() -> None:
    """Import the sub-command modules (each registers its commands on the group)."""
    from . import commands  # noqa: F401  (registers the sub-commands on `cli`)
    from . import salience  # noqa: F401  (registers `brushwork salience`)
    from . import batch  # noqa: F401  (registers `brushwork batch`)
    from . import server  # noqa: F401  (registers `brushwork server`)
    from . import studio  # noqa: F401  (registers `brushwork studio`)
