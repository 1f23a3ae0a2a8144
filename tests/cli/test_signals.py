"""SIGTERM (`kill`, `timeout`, a job scheduler) is handled like Ctrl-C (issue 10, item 5): one
line, exit status 143, the input untouched and nothing left behind -- no output, no temporary
file.  Real processes, signalled from outside while they work."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from brushwork.io.images import write_image
from helpers import BIN, photo


def _wait_for(predicate, proc: subprocess.Popen, what: str, timeout: float = 240) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the process ended (rc {proc.returncode}) before {what}: {err}")
        if time.monotonic() > end:
            proc.kill()
            pytest.fail(f"no {what} after {timeout} s")
        time.sleep(0.05)


def _terminate(proc: subprocess.Popen) -> tuple[int, str]:
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


def _leftovers(folder: Path, keep: set[str]) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if p.name not in keep and not any(k in p.parts for k in keep))


def _patched_run(marker: Path, patch: str, args: list[str]) -> subprocess.Popen:
    """``brushwork ARGS`` through the console script's path (main() reading sys.argv and
    exiting), with *patch* applied first: it writes *marker* and waits where the test wants the
    signal to arrive."""
    code = ("import os, sys, time\n"
            f"MARKER = {str(marker)!r}\n"
            "def arrived():\n"
            "    open(MARKER, 'w').close()\n"
            "    time.sleep(120)  # SIGTERM ends this sleep\n"
            f"{patch}\n"
            "from brushwork.cli.main import main\n"
            f"sys.argv = ['brushwork', *{args!r}]\n"
            "main()\n")
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_sigterm_while_a_technique_works_exits_143_with_one_line(tmp_path):
    src = write_image(tmp_path / "in.png", photo())
    before = src.read_bytes()
    marker, out = tmp_path / "working", tmp_path / "out.png"
    patch = ("from brushwork.registry import get_technique\n"
             "type(get_technique('abstraction')).run = lambda *a, **k: arrived()")
    proc = _patched_run(marker, patch, ["run", "abstraction", str(src), str(out)])
    _wait_for(marker.exists, proc, "the technique started")
    code, err = _terminate(proc)
    assert code == 143, err
    assert err.strip() == "brushwork: terminated"
    assert src.read_bytes() == before
    assert _leftovers(tmp_path, {"in.png", "working"}) == []


def test_sigterm_while_the_output_is_written_leaves_no_temporary_file(tmp_path):
    """The signal arrives while the output's temporary file exists (in the middle of the
    atomic write, before its fsync): it is removed on the way out."""
    src = write_image(tmp_path / "in.png", photo())
    marker, out = tmp_path / "writing", tmp_path / "out.png"
    patch = ("import brushwork.io.atomic as atomic\n"
             "real_fsync = os.fsync\n"
             "def fsync(fd):\n"
             "    if any(p.endswith('.tmp') for p in os.listdir(os.path.dirname(MARKER)))\\\n"
             "            and not os.path.exists(MARKER):\n"
             "        arrived()\n"
             "    real_fsync(fd)\n"
             "os.fsync = fsync")
    proc = _patched_run(marker, patch, ["-q", "run", "quantize", str(src), str(out)])
    _wait_for(marker.exists, proc, "the output's temporary file")
    code, err = _terminate(proc)
    assert code == 143 and err.strip() == "brushwork: terminated", err
    assert _leftovers(tmp_path, {"in.png", "writing"}) == []  # no out.png, no .out.png.*.tmp


@pytest.mark.skipif(not BIN.exists(), reason="needs the installed console script")
def test_sigterm_during_a_real_video_render_leaves_no_temporary_file(tmp_path):
    """The installed command, a real render of a frame folder into an .mp4, terminated once
    its job folder exists: 143, one line, no output and no temporary file (the job folder
    may stay, to resume)."""
    frames = tmp_path / "frames"
    frames.mkdir()
    base = photo()
    for i in range(80):
        write_image(frames / f"{i:04d}.png", np.roll(base, 2 * i, axis=1))
    out = tmp_path / "out.mp4"
    proc = subprocess.Popen([str(BIN), "run", "kuwahara", str(frames), str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    job = tmp_path / f".{out.name}.brushwork-job"
    _wait_for(lambda: any(p.name.startswith(".out.mp4") for p in tmp_path.iterdir()), proc,
              "a job folder")
    time.sleep(0.5)
    code, err = _terminate(proc)
    assert code == 143, err
    assert err.strip().splitlines()[-1] == "brushwork: terminated"
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    tmp_files = [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    assert tmp_files == []
    assert {p.name for p in tmp_path.iterdir()} <= {"frames", job.name}


def test_main_puts_the_sigterm_handler_back(tmp_path):
    from brushwork.cli.main import main

    before = signal.getsignal(signal.SIGTERM)
    assert main(["--version"]) == 0
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.parametrize("name, caught", [("SIGTERM", "Terminated"),
                                          ("SIGINT", "KeyboardInterrupt")])
def test_a_signal_in_a_c_callback_is_not_lost_nor_printed(tmp_path, name, caught):
    """A SIGTERM or a Ctrl-C that arrives while C code runs (numba compiling a kernel in a
    fresh install: LLVM calls back into Python) raises its exception inside a ctypes callback,
    where Python drops it and used to print 'Exception ignored on calling ctypes callback
    function' and a traceback (a dropped Ctrl-C was lost: the render carried on); the next
    progress report raises it again, and the command ends with its one line."""
    code = textwrap.dedent(f"""
        import ctypes, os, signal, sys, time
        from brushwork.cli import main as m
        from brushwork.cli.app import ProgressBar, Terminated

        def inside():  # the handler runs here, between bytecodes of the callback
            os.kill(os.getpid(), signal.{name})
            for _ in range(1000):
                time.sleep(0.001)

        callback = ctypes.CFUNCTYPE(None)(inside)
        try:
            with m._signals_raise():
                callback()
                print("after the callback", file=sys.stderr)
                ProgressBar(quiet=True)(1, 2, "work")
                print("not reached", file=sys.stderr)
        except {caught}:
            print("stopped", file=sys.stderr)
        """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.split() == ["after", "the", "callback", "stopped"], r.stderr
