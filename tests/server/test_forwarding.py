"""The CLI through a running render server: the same bytes, lines and exit codes as in its own
process; signals cancel the job; the socket admits only its user; the client imports only the
standard library."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys

import pytest

from brushwork.server import client, daemon, protocol
from helpers import BIN, run_cli


def served(server) -> int:
    return server.status()["served"]


def same_run(server, args, cwd, *, outputs=(), umask: int = 0o022):
    """Run ``brushwork ARGS`` in *cwd* through the server (a real client process), then in
    this process (the console script's entry point, helpers.run_cli); return both results
    (code, stdout, stderr) and the bytes and modes of the *outputs* each wrote."""
    def files():
        out = {}
        for name in outputs:
            path = cwd / name
            out[name] = (path.read_bytes(), path.stat().st_mode) if path.exists() else None
            if path.exists():
                path.unlink()
        return out

    before = served(server)
    r = server.run(*args, cwd=cwd, umask=umask)
    assert served(server) == before + 1, "not run by the server"
    a = (r.returncode, r.stdout.decode(), r.stderr.decode())
    a_files = files()
    old = os.umask(umask)
    try:
        b = tuple(run_cli(*args, cwd=cwd))
    finally:
        os.umask(old)
    return a, b, a_files, files()


def test_an_image_is_the_same_bytes_with_and_without_the_server(server, pictures, tmp_path):
    # a relative output (the job works in the client's folder) and the client's umask
    a, b, fa, fb = same_run(server, ["run", "kuwahara:classic", pictures / "small.png",
                                     "out.png", "--radius", "3"], tmp_path,
                            outputs=["out.png"], umask=0o027)
    assert a == b == (0, "", "wrote out.png\n")
    assert fa == fb and fa["out.png"] is not None
    assert fa["out.png"][1] & 0o777 == 0o640


def test_a_video_is_the_same_bytes_with_and_without_the_server(server, pictures, tmp_path):
    a, b, fa, fb = same_run(server, ["run", "kuwahara:classic", pictures / "clip.mp4",
                                     "out.mp4"], tmp_path, outputs=["out.mp4"])
    assert a[0] == b[0] == 0, a
    assert fa == fb and fa["out.mp4"] is not None
    speed = re.compile(r"[0-9.]+ fps\)")  # the run's speed, which varies from run to run
    assert speed.sub("", a[2]) == speed.sub("", b[2]) and "8 frames at 25 fps" in a[2]


def in_a_terminal(server, args, cwd) -> tuple[int, str]:
    """Run ``brushwork ARGS`` on a pseudo-terminal of 100 columns; its exit code and what the
    terminal received."""
    import pty
    import select

    pid, fd = pty.fork()
    if pid == 0:  # the child: the command, on the terminal
        os.chdir(cwd)
        os.execve(str(BIN), [str(BIN), *map(str, args)], {**server.env, "COLUMNS": "100",
                                                          "TERM": "xterm-256color"})
    out = b""
    while select.select([fd], [], [], 120)[0]:
        try:
            data = os.read(fd, 65536)
        except OSError:  # the terminal closed with the command
            break
        if not data:
            break
        out += data
    os.close(fd)
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), out.decode(errors="replace")


def test_a_job_draws_its_progress_bar_on_the_clients_terminal(server, pictures, tmp_path):
    before = served(server)
    # a painter: the job must outlast the second before the bar shows (ProgressBar.DELAY);
    # a warm server filters these 160 frames in less
    code, screen = in_a_terminal(server, ["run", "litwinowicz", pictures / "long.mp4",
                                          "out.mp4"], tmp_path)
    assert code == 0 and served(server) == before + 1
    assert "\x1b[" in screen and "━" in screen  # rich saw a terminal: colours and the bar
    assert re.search(r"wrote out.mp4 \(160 frames at 25 fps", screen)


def test_standard_output_is_the_same(server, tmp_path):
    a, b, _, _ = same_run(server, ["show", "kuwahara", "--json"], tmp_path)
    assert a == b and a[0] == 0 and json.loads(a[1])["request"]


@pytest.mark.parametrize("args", [
    ["run", "kuwahara", "{small}", "out.png", "--radius", "-3"],   # a bad parameter
    ["run", "kuwahara", "missing.png", "out.png"],                  # a missing file
    ["run", "kuwahara", "{self}", "out.png"],                       # a file that is no picture
    ["run", "no-such-technique", "{small}", "out.png"],
], ids=["parameter", "missing", "not-a-picture", "technique"])
def test_errors_are_the_same_line_and_exit_code(server, pictures, tmp_path, args):
    args = [a.format(small=pictures / "small.png", self=__file__) for a in args]
    a, b, fa, fb = same_run(server, args, tmp_path, outputs=["out.png"])
    assert a == b and a[0] == 2 and a[1] == ""
    assert len(a[2].splitlines()) == 1 and a[2].startswith("brushwork: error: "), a
    assert fa == fb == {"out.png": None}


def test_a_render_request_is_run_file_on_the_server(server, pictures, tmp_path, monkeypatch):
    from brushwork.errors import InputError
    from brushwork.request import RenderRequest
    from brushwork.runner import run_file

    monkeypatch.setenv("BRUSHWORK_SERVER_FINGERPRINT", server.env["BRUSHWORK_SERVER_FINGERPRINT"])
    request = RenderRequest.build("kuwahara:classic", {"radius": 3}).dump()
    before = served(server)
    report = client.render(request, pictures / "small.png", tmp_path / "a.png",
                           path=str(server.socket))
    assert served(server) == before + 1
    here = run_file(RenderRequest.parse(request), pictures / "small.png", tmp_path / "b.png")
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    assert report["kind"] == "image" and report["request"] == here.report()["request"]
    with pytest.raises(client.RenderFailed, match="no such file") as failed:
        client.render(request, "missing.png", "c.png", path=str(server.socket))
    with pytest.raises(InputError, match="no such file") as error:
        run_file(RenderRequest.parse(request), "missing.png", "c.png")
    assert failed.value.kind == "InputError" and str(failed.value) == str(error.value)
    monkeypatch.setenv("BRUSHWORK_SERVER_FINGERPRINT", "other code")
    with pytest.raises(client.NoServer, match="stale"):
        client.render(request, pictures / "small.png", "d.png", path=str(server.socket))


def test_off_no_server_and_a_stale_server_leave_the_command_here(server, monkeypatch):
    monkeypatch.setenv("XDG_RUNTIME_DIR", server.env["XDG_RUNTIME_DIR"])
    monkeypatch.setenv("BRUSHWORK_SERVER_FINGERPRINT", server.env["BRUSHWORK_SERVER_FINGERPRINT"])
    before = served(server)
    assert client.forward(["--no-server", "show", "kuwahara"]) is None
    assert client.forward(["--help"]) is None and client.forward(["server", "status"]) is None
    monkeypatch.setenv("BRUSHWORK_SERVER", "off")
    assert client.forward(["show", "kuwahara"]) is None
    monkeypatch.setenv("BRUSHWORK_SERVER", "on")
    monkeypatch.setenv("BRUSHWORK_SERVER_FINGERPRINT", "other code")  # upgraded since it started
    assert client.forward(["show", "kuwahara"]) is None
    assert served(server) == before


def test_an_unknown_mode_is_one_line(server):
    r = server.run("show", "kuwahara", env={"BRUSHWORK_SERVER": "sometimes"})
    assert r.returncode == 2 and r.stderr == (b"brushwork: error: BRUSHWORK_SERVER='sometimes' "
                                              b"is not one of auto, on, off\n")


@pytest.mark.parametrize("signum, code, line", [
    (signal.SIGINT, 130, "brushwork: interrupted"),
    (signal.SIGTERM, 143, "brushwork: terminated"),
], ids=["ctrl-c", "sigterm"])
def test_a_signal_to_the_client_cancels_its_job(server, pictures, tmp_path, signum, code,
                                                line):
    p = server.popen("run", "kuwahara:classic", pictures / "long.mp4", "out.mp4", cwd=tmp_path)
    try:
        jobs = server.wait_for(lambda: server.status()["jobs"], "the job to start")
        p.send_signal(signum)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == code, err
    assert err.decode().strip().splitlines() == [line]  # as in its own process
    server.wait_for(lambda: not client.process_alive(jobs[0]), "the job to end", 30)
    assert server.status()["jobs"] == []
    assert not (tmp_path / "out.mp4").exists()


def test_a_job_whose_client_goes_away_is_stopped(server, pictures, tmp_path):
    p = server.popen("run", "kuwahara:classic", pictures / "long.mp4", "out.mp4", cwd=tmp_path)
    try:
        jobs = server.wait_for(lambda: server.status()["jobs"], "the job to start")
    finally:
        p.kill()
        p.communicate(timeout=60)
    # a zombie is no longer alive, but listed until the server reaps it
    server.wait_for(lambda: server.status()["jobs"] == [], "the job to stop")
    assert not client.process_alive(jobs[0]) and not (tmp_path / "out.mp4").exists()


def test_requests_beyond_the_pool_wait_and_can_be_cancelled_waiting(server, pictures,
                                                                    tmp_path):
    workers = server.status()["workers"]
    busy = [server.popen("run", "kuwahara:classic", pictures / "long.mp4", f"out{i}.mp4",
                         cwd=tmp_path) for i in range(workers)]
    try:
        server.wait_for(lambda: len(server.status()["jobs"]) == workers, "the pool to fill")
        late = server.popen("run", "kuwahara:classic", pictures / "small.png", "late.png",
                            cwd=tmp_path)
        server.wait_for(lambda: server.status()["queued"] == 1, "the request to wait")
        late.send_signal(signal.SIGINT)
        _, err = late.communicate(timeout=60)
        assert late.returncode == 130 and err == b"\nbrushwork: interrupted\n"
        assert server.status()["queued"] == 0 and not (tmp_path / "late.png").exists()
    finally:
        for p in busy:
            p.send_signal(signal.SIGTERM)
            p.communicate(timeout=120)
    assert [p.returncode for p in busy] == [143] * workers


def test_the_socket_and_its_folder_are_private(server):
    assert os.stat(server.socket).st_mode & 0o777 == 0o600
    assert os.stat(server.folder).st_mode & 0o777 == 0o700


def test_peer_credentials_name_the_other_end():
    a, b = socket.socketpair(socket.AF_UNIX)
    with a, b:
        assert daemon.peer_uid(a) == os.geteuid()


def knock_as(uid: int, path) -> str:
    """Connect to *path* as user *uid* (a forked child that drops to it) and ask for the
    status; the answer, or the name of the error connect raised."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: socket calls only, then out
        answer = "?"
        try:
            os.setgid(uid)
            os.setuid(uid)
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                s.connect(str(path))
                s.sendall(b'{"op": "status"}\n')
                answer = s.makefile().readline().strip()
            except OSError as exc:
                answer = type(exc).__name__
        finally:
            os.write(write, answer.encode())
            os._exit(0)
    os.close(write)
    with os.fdopen(read) as fh:
        answer = fh.read()
    os.waitpid(pid, 0)
    return answer


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to run a client as another user")
def test_another_user_is_refused(server):
    nobody = 65534
    assert knock_as(nobody, server.socket) == "PermissionError"  # mode 0600 keeps it out
    refused = server.status()["refused"]
    os.chmod(server.folder, 0o711)  # as if the permissions were lost: the peer check holds
    os.chmod(server.socket, 0o666)
    try:
        answer = json.loads(knock_as(nobody, server.socket))
    finally:
        os.chmod(server.socket, 0o600)
        os.chmod(server.folder, 0o700)
    assert answer["event"] == "refused" and f"user id {nobody}" in answer["reason"]
    assert server.status()["refused"] == refused + 1


_IMPORTS = """
import atexit, sys
before = set(sys.modules)
report, sys.argv = sys.argv[1], ["brushwork", *sys.argv[2:]]

@atexit.register  # the console script's main() ends the process (cli.main.exit_process)
def _report():
    with open(report, "w") as fh:
        fh.write("\\n".join(sorted(set(sys.modules) - before)))

from brushwork.cli.main import main
main()
"""


def test_the_client_imports_only_the_standard_library(server, tmp_path):
    before = served(server)
    report = tmp_path / "modules.txt"
    r = subprocess.run([sys.executable, "-c", _IMPORTS, report, "show", "kuwahara", "--json"],
                       env=server.env, capture_output=True, timeout=120)
    assert r.returncode == 0 and json.loads(r.stdout)["request"]
    assert served(server) == before + 1
    loaded = report.read_text().split()
    others = [m for m in loaded if m.split(".")[0] not in sys.stdlib_module_names]
    assert sorted(others) == ["brushwork", "brushwork.cli", "brushwork.cli.main",
                              "brushwork.errors", "brushwork.server", "brushwork.server.client",
                              "brushwork.server.protocol"]


@pytest.mark.parametrize("args, heavy", [
    (["--version"], ("numpy", "pydantic", "numba", "scipy", "cv2", "rich",
                     "brushwork.cli.commands")),
    (["--help"], ("numpy", "pydantic", "numba", "scipy", "cv2", "skimage", "rich")),
])
def test_version_and_help_import_nothing_heavy(tmp_path, args, heavy):
    report = tmp_path / "modules.txt"
    env = {**os.environ, "BRUSHWORK_SERVER": "off"}
    r = subprocess.run([sys.executable, "-c", _IMPORTS, report, *args], env=env,
                       capture_output=True, timeout=120)
    assert r.returncode == 0 and r.stdout
    loaded = set(report.read_text().split())
    assert [m for m in heavy if m in loaded] == []


@pytest.mark.parametrize("text, seconds", [("10m", 600), ("30s", 30), ("90", 90),
                                           ("1.5h", 5400), ("0", 0), ("never", 0)])
def test_durations(text, seconds):
    assert protocol.parse_duration(text) == seconds
    if seconds:
        assert protocol.parse_duration(protocol.format_duration(seconds)) == seconds


def test_a_bad_duration_says_what_is_allowed():
    with pytest.raises(ValueError, match="not a duration: give a number of seconds"):
        protocol.parse_duration("soon")
