"""The progress bar appears only for work that lasts longer than about a second; reports reach
only the front end listening in this context, and nothing is printed when none listens."""

import io
import threading

from rich.console import Console

from brushwork.cli import app as cli_main
from brushwork.progress import report, reporting


def _fake_clock(monkeypatch):
    clock = [100.0]
    monkeypatch.setattr(cli_main.time, "perf_counter", lambda: clock[0])
    return clock


def test_bar_starts_after_delay_and_quiet_never(monkeypatch):
    clock = _fake_clock(monkeypatch)
    buf = io.StringIO()
    monkeypatch.setattr(cli_main, "stderr_console", lambda: Console(file=buf, force_terminal=True))
    bar = cli_main.ProgressBar(quiet=False)
    with reporting(bar):
        report(1, 4, "bilateral")
        assert bar.bar is None          # fast work: no bar
        assert buf.getvalue() == ""     # and nothing on stderr
        clock[0] += 1.5
        report(2, 4, "bilateral")
        assert bar.bar is not None      # slow work: a bar on stderr
        assert bar.bar.tasks[0].completed == 2 and bar.bar.tasks[0].total == 4
        report(3, 4, "bilateral")
        assert bar.bar.tasks[0].completed == 3
    bar.close()
    assert "bilateral" in buf.getvalue()
    quiet_buf = io.StringIO()
    monkeypatch.setattr(cli_main, "stderr_console",
                        lambda: Console(file=quiet_buf, force_terminal=True))
    quiet = cli_main.ProgressBar(quiet=True)
    clock[0] += 5
    quiet(1, 2, "x")
    assert quiet.bar is None and quiet_buf.getvalue() == ""


def test_no_bar_when_stderr_is_not_a_terminal(monkeypatch):
    clock = _fake_clock(monkeypatch)
    buf = io.StringIO()
    monkeypatch.setattr(cli_main, "stderr_console", lambda: Console(file=buf, force_terminal=False))
    bar = cli_main.ProgressBar(quiet=False)
    clock[0] += 5
    for done in (1, 2, 3):
        bar(done, 3, "bilateral")
    bar.close()
    assert bar.bar is None and buf.getvalue() == ""  # a log file gets no bar, no blank lines


def test_report_without_a_front_end_is_silent(capfd):
    assert report(1, 2, "nothing listens") is None  # does not raise
    assert capfd.readouterr() == ("", "")           # nor print


def test_reports_reach_only_the_callback_of_their_block():
    outer, inner = [], []
    with reporting(lambda *a: outer.append(a)):
        report(1, 3, "outer")
        with reporting(lambda *a: inner.append(a)):
            report(2, 3, "inner")
        with reporting(None):
            report(3, 3, "silenced")
        report(3, 3, "outer again")
        other = threading.Thread(target=report, args=(9, 9, "another thread"))
        other.start()
        other.join()
    report(4, 4, "after the block")
    assert outer == [(1, 3, "outer"), (3, 3, "outer again")]
    assert inner == [(2, 3, "inner")]


def _terminal(monkeypatch) -> io.StringIO:
    buf = io.StringIO()
    monkeypatch.setattr(cli_main, "stderr_console", lambda: Console(file=buf, force_terminal=True))
    return buf


def test_a_slow_cli_run_draws_the_bar_and_a_quiet_one_does_not(monkeypatch, tmp_path, astronaut):
    from brushwork.io.images import write_image
    from helpers import run_cli

    src = write_image(tmp_path / "in.png", astronaut[:32, :32])
    clock = _fake_clock(monkeypatch)
    monkeypatch.setattr(cli_main.time, "perf_counter", lambda: clock.__setitem__(0, clock[0] + 0.5)
                        or clock[0])  # every reading half a second later: slow work
    shown = _terminal(monkeypatch)
    r = run_cli("run", "abstraction", src, tmp_path / "out.png", "--iterations", 2)
    assert r.code == 0, r.err
    assert "bilateral" in shown.getvalue() and "4/4" in shown.getvalue()  # the bar, to the end
    assert "wrote" in r.err
    quiet = _terminal(monkeypatch)
    r = run_cli("-q", "run", "abstraction", src, tmp_path / "quiet.png", "--iterations", 2)
    assert r.code == 0 and (tmp_path / "quiet.png").exists()
    assert quiet.getvalue() == "" and r.err == ""
