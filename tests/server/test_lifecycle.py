"""A render server's life: one per user; killed mid-job (one line for the client, nothing
written), its stale socket removed by the next start; the idle timeout; BRUSHWORK_SERVER=auto
starting one, and stop."""

from __future__ import annotations

import json
import os
import signal

from brushwork.server import client


def test_a_killed_server_gives_one_line_then_the_next_start_cleans_up(runtime, pictures,
                                                                       tmp_path):
    pid = runtime.start("--warm", "none")
    r = runtime.run("server", "start", "--warm", "none")  # one per user
    assert r.returncode == 2 and r.stderr.decode() == (
        f"brushwork: error: a render server is already running (pid {pid}, socket "
        f"{runtime.socket})\n")
    r = runtime.run("server", "status", "--json")
    state = json.loads(r.stdout)
    assert r.returncode == 0 and state["running"] and state["pid"] == pid and state["current"]
    p = runtime.popen("run", "kuwahara:classic", pictures / "long.mp4", "out.mp4",
                      cwd=tmp_path)
    try:
        jobs = runtime.wait_for(lambda: runtime.status()["jobs"], "the job to start")
        os.kill(pid, signal.SIGKILL)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    lines = err.decode().strip().splitlines()
    assert p.returncode == 1 and len(lines) == 1, err
    assert lines[0].startswith("brushwork: error: the render server stopped during the job")
    assert not client.process_alive(jobs[0])  # the job stopped with its server
    assert not (tmp_path / "out.mp4").exists()
    assert not [f for f in os.listdir(tmp_path) if not f.endswith(".brushwork-job")]

    # the killed server's socket is left; status says so, the next start removes it
    assert runtime.socket.exists() and runtime.status() is None
    r = runtime.run("server", "status")
    assert r.returncode == 3 and b"stale socket" in r.stdout
    second = runtime.start("--warm", "none", "--idle", "1s")
    assert second != pid
    # no job comes: it exits by itself, removing its socket
    runtime.wait_for(lambda: not client.process_alive(second), "the idle server to exit")
    assert not runtime.socket.exists()
    assert "idle for 1s" in (runtime.folder / "server.log").read_text()


def test_auto_starts_a_server_for_the_next_call_and_stop_stops_it(runtime, tmp_path):
    env = {"BRUSHWORK_SERVER": "auto", "BRUSHWORK_SERVER_WARM": "none",
           "BRUSHWORK_SERVER_IDLE": "2m"}
    first = runtime.run("show", "kuwahara", "--json", env=env, cwd=tmp_path)
    assert first.returncode == 0  # in this process, while the server starts
    state = runtime.wait_for(runtime.status, "the server to listen", 120)
    runtime.pids.append(state["pid"])
    assert state["idle_timeout"] == 120 and state["served"] == 0
    second = runtime.run("show", "kuwahara", "--json", env=env, cwd=tmp_path)
    assert second.returncode == 0 and second.stdout == first.stdout
    assert runtime.status()["served"] == 1
    r = runtime.run("server", "stop")
    assert r.returncode == 0
    assert r.stdout.decode() == f"render server stopped (pid {state['pid']})\n"
    assert not client.process_alive(state["pid"]) and not runtime.socket.exists()
    r = runtime.run("server", "stop")
    assert r.returncode == 0 and r.stdout == b"no render server is running\n"


def test_a_retiring_server_finishes_its_job_while_a_new_one_starts(runtime, pictures,
                                                                    tmp_path):
    # what BRUSHWORK_SERVER=auto does to a server that runs other code than its client
    old = runtime.start("--warm", "none")
    p = runtime.popen("run", "kuwahara:classic", pictures / "long.mp4", "out.mp4",
                      cwd=tmp_path)
    try:
        runtime.wait_for(lambda: runtime.status()["jobs"], "the job to start")
        answer = client.request("stop", path=str(runtime.socket), cancel=False)
        assert answer["event"] == "stopping" and answer["running"] == 1
        new = runtime.start("--warm", "none")  # the old one let go of the lock at once
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0 and b"wrote out.mp4 (160 frames" in err
    runtime.wait_for(lambda: not client.process_alive(old), "the old server to exit")
    assert runtime.status()["pid"] == new and (tmp_path / "out.mp4").exists()
