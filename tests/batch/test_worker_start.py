"""A local pool's workers start loaded: forked from a fork server that imported numba (its
CPU target built), PyAV, OpenCV and brushwork's task modules once; the command line starts
that server as soon as it reads ``--workers`` above 1."""

from __future__ import annotations

import sys

import pytest

from brushwork.batch.executors import LocalPool
from brushwork.cli.batch import _local_pool_wanted


def _loaded() -> dict:
    from brushwork.jit import numba_loaded

    return {"numba": numba_loaded(), "modules": sorted(
        m for m in ("av", "cv2", "brushwork.video.driver", "brushwork.runner")
        if m in sys.modules)}


def test_a_pool_worker_starts_with_numba_pyav_and_opencv_loaded():
    with LocalPool(2) as pool:
        fut = pool.submit(_loaded, key="probe")
        pool.wait([fut])
        state = fut.result()
    assert state == {"numba": True, "modules": ["av", "brushwork.runner",
                                                "brushwork.video.driver", "cv2"]}


@pytest.mark.parametrize("args, wanted", [
    (["in", "out", "--workers", "2"], True),
    (["in", "out", "--workers=4", "--force"], True),
    (["in", "out", "--workers", "1"], False),
    (["in", "out"], False),
    (["in", "out", "--workers", "2", "--scheduler", "local:2"], False),
    (["in", "out", "--scheduler=tcp://h:8786", "--workers", "3"], False),
    (["in", "out", "--workers"], False),
])
def test_the_command_line_reads_a_local_pool_from_its_arguments(args, wanted):
    assert _local_pool_wanted(args) is wanted
