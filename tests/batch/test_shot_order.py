"""A video's shots go to the workers longest first (the longest-processing-time rule): a long
shot submitted last would be rendered alone while the other workers wait."""

from __future__ import annotations

import cv2

from brushwork.batch.executors import LocalPool
from brushwork.batch.work import longest_first, run_batch
from brushwork.io.video import VideoReader, VideoWriter
from brushwork.request import RenderRequest
from brushwork.video.driver import ShotPlan
from helpers import clip


class _Recording(LocalPool):
    """The one-worker pool (tasks run in the order submitted), noting each shot task."""

    def __init__(self):
        super().__init__(1)
        self.shots: list[int] = []

    def submit(self, fn, /, *args, key: str):
        if fn.__name__ == "shot_task":
            self.shots.append(args[1])
        return super().submit(fn, *args, key=key)


def test_the_order_counts_a_segments_lead_and_keeps_frame_order_on_ties():
    shots = [ShotPlan(0, 0, 10, ()), ShotPlan(1, 10, 30, ()), ShotPlan(2, 30, 40, ()),
             ShotPlan(3, 40, 52, (), lead=9)]
    assert longest_first(shots) == [3, 1, 0, 2]  # 21, 20, then 10 and 10 in frame order


def test_a_batch_submits_the_longest_shot_first(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    # three shots of real footage, 6, 14 and 9 frames long
    with VideoWriter(folder / "three.mp4", fps=25, crf=10) as w:
        for name, start, n in (("bigbuckbunny.mp4", 40, 6), ("bikes.mp4", 0, 14),
                               ("bigbuckbunny.mp4", 100, 9)):
            with VideoReader(clip(name), start=start, stop=start + n) as r:
                for f in r:
                    w.write(cv2.resize(f, (64, 48), interpolation=cv2.INTER_AREA))
    request = RenderRequest.build("abstraction:toon")
    pool = _Recording()
    res = run_batch(request, folder, tmp_path / "out", executor=pool,
                    video={"temporal": "flow-blend", "cuts": {"min_shot_length": 4}})
    assert [f.status for f in res.files] == ["done"] and res.files[0].shots == 3
    assert pool.shots == [1, 2, 0]
