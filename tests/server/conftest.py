"""Render servers for the tests, each in a runtime folder of its own (never this user's real
one, which other sessions' commands would find), and stopped at the end whatever happens."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np
import pytest
import skimage

from brushwork.server import client, protocol

BIN = Path(sys.executable).with_name("brushwork")


class Runtime:
    """A private ``XDG_RUNTIME_DIR`` and the ``brushwork`` commands that use it."""

    def __init__(self) -> None:
        # under /tmp and traversable (0711): a process of another user id must reach the
        # socket for the peer-credential test; the server's own folder inside stays 0700
        self.root = Path(tempfile.mkdtemp(prefix="brushwork-test-xdg-", dir="/tmp"))
        os.chmod(self.root, 0o711)
        self.folder = self.root / "brushwork"
        self.socket = self.folder / protocol.SOCKET_NAME
        self.env = {k: v for k, v in os.environ.items() if not k.startswith("BRUSHWORK_")}
        self.env.update(XDG_RUNTIME_DIR=str(self.root),
                        BRUSHWORK_SERVER_FINGERPRINT=f"tests-{uuid.uuid4().hex}")
        self.pids: list[int] = []

    def run(self, *args, env: dict | None = None, cwd=None, timeout: float = 120,
            **kw) -> subprocess.CompletedProcess:
        return subprocess.run([str(BIN), *map(str, args)], env={**self.env, **(env or {})},
                              cwd=cwd, capture_output=True, timeout=timeout, **kw)

    def popen(self, *args, env: dict | None = None, cwd=None) -> subprocess.Popen:
        return subprocess.Popen([str(BIN), *map(str, args)], env={**self.env, **(env or {})},
                                cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def status(self) -> dict | None:
        return client.request("status", path=str(self.socket))

    def start(self, *options: str) -> int:
        r = self.run("server", "start", *options, timeout=300)
        assert r.returncode == 0, r.stderr.decode()
        pid = int(re.match(rb"render server running: pid (\d+),", r.stdout).group(1))
        self.pids.append(pid)
        return pid

    def wait_for(self, test, what: str, timeout: float = 60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = test()
            if value:
                return value
            time.sleep(0.05)
        raise AssertionError(f"timed out waiting for {what}")

    def close(self) -> None:
        if self.status() is not None:
            self.run("server", "stop", timeout=60)
        for pid in self.pids:  # whatever stop did not end
            if client.process_alive(pid):
                os.kill(pid, signal.SIGKILL)
        shutil.rmtree(self.root, ignore_errors=True)


@pytest.fixture()
def runtime():
    rt = Runtime()
    try:
        yield rt
    finally:
        rt.close()


@pytest.fixture(scope="module")
def server():
    """A server for the module (not warmed: a job loads the kernels it needs, as in its own
    process)."""
    rt = Runtime()
    try:
        rt.start("--warm", "none", "--idle", "10m")
        yield rt
    finally:
        rt.close()


@pytest.fixture(scope="session")
def pictures(tmp_path_factory) -> Path:
    """A folder with small.png (a 128x160 crop of the astronaut), clip.mp4 (8 frames of a
    camera panning across it, 96x64) and long.mp4 (the same, 160 frames: a job that is still
    running when a test signals it)."""
    import cv2

    from brushwork.io.images import write_image
    from brushwork.io.video import VideoWriter

    folder = tmp_path_factory.mktemp("pictures")
    img = skimage.data.astronaut().astype(np.float32) / 255
    write_image(folder / "small.png", img[60:188, 140:300])
    for name, frames in (("clip.mp4", 8), ("long.mp4", 160)):
        with VideoWriter(folder / name, fps=25) as w:
            for i in range(frames):
                j = i % 100
                crop = img[40 + j:300 + j, 60 + j:400 + j]
                w.write(cv2.resize(crop, (96, 64), interpolation=cv2.INTER_AREA))
    return folder
