"""The console script's process: no cycle collection during its start-up, and no interpreter
tear-down after its work (brushwork.cli.main.pause_collector, exit_process)."""

import os
import subprocess
import sys
import textwrap


def _python(code: str, tmp_path, timeout: float = 120):
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, cwd=tmp_path, timeout=timeout)


def test_the_collector_is_paused_at_start_up_and_back_after_it_and_in_forked_children(tmp_path):
    out = _python("""
        import gc, os, time
        from brushwork.cli import main
        main.pause_collector(0.3)
        print("paused", not gc.isenabled())
        pid = os.fork()
        if pid == 0:
            os._exit(0 if gc.isenabled() else 1)
        print("child collects", os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 0)
        time.sleep(0.8)
        print("back", gc.isenabled())
        """, tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["paused", "True", "child", "collects", "True", "back", "True"]


def test_main_from_python_leaves_the_collector_alone(tmp_path):
    out = _python("""
        import gc
        from brushwork.cli.main import main
        main(["--version"])
        print("enabled", gc.isenabled())
        """, tmp_path)
    assert "enabled True" in out.stdout, out.stderr


def test_exit_process_flushes_runs_atexit_and_keeps_the_code(tmp_path):
    out = _python("""
        import atexit, sys
        from brushwork.cli.main import exit_process
        atexit.register(lambda: open("atexit.txt", "w").write("ran"))
        sys.stdout.write("buffered, no newline")
        sys.stderr.write("to stderr")
        exit_process(3)
        print("never")
        """, tmp_path)
    assert out.returncode == 3
    assert out.stdout == "buffered, no newline"
    assert out.stderr == "to stderr"
    assert (tmp_path / "atexit.txt").read_text() == "ran"


def test_exit_process_waits_for_a_working_thread(tmp_path):
    out = _python("""
        import threading, time
        from brushwork.cli.main import exit_process
        def work():
            time.sleep(0.5)
            open("thread.txt", "w").write("done")
        threading.Thread(target=work).start()
        exit_process(4)
        """, tmp_path)
    assert out.returncode == 4, out.stderr
    assert (tmp_path / "thread.txt").read_text() == "done"


def test_the_console_script_ends_with_its_output_written_and_its_exit_code(tmp_path):
    """End to end: a cold `brushwork run` exits through exit_process with the file complete,
    and a bad parameter still gives its one line and exit code 2."""
    from skimage import data
    from PIL import Image

    Image.fromarray(data.astronaut()[:96, :128]).save(tmp_path / "in.png")
    exe = os.path.join(os.path.dirname(sys.executable), "brushwork")
    env = dict(os.environ, BRUSHWORK_SERVER="off")
    ok = subprocess.run([exe, "run", "kuwahara:classic", "in.png", "out.png"], cwd=tmp_path,
                        capture_output=True, text=True, env=env, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert "wrote" in ok.stderr + ok.stdout
    assert Image.open(tmp_path / "out.png").size == (128, 96)
    bad = subprocess.run([exe, "run", "kuwahara:classic", "in.png", "out2.png", "--radius",
                          "-3"], cwd=tmp_path, capture_output=True, text=True, env=env,
                         timeout=300)
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "radius" in bad.stderr
    assert not (tmp_path / "out2.png").exists()
