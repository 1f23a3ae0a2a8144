"""With several workers a batch splits a video's cut pass into pieces scored at once, then
plans from their scores: the same cuts and the same output as one worker's single pass."""

from __future__ import annotations

import cv2

from brushwork.batch.executors import LocalPool
from brushwork.batch.work import run_batch
from brushwork.io.video import VideoReader, VideoWriter
from brushwork.request import RenderRequest
from brushwork.video import cut_pass
from helpers import clip


class _Recording(LocalPool):
    """Tasks run here in the order submitted (the one-worker pool), but the batch is told of
    *workers* workers, so it plans as it would for a pool of them."""

    def __init__(self, workers: int):
        super().__init__(1)
        self.workers = workers
        self.calls: list[tuple[str, tuple]] = []

    def submit(self, fn, /, *args, key: str):
        self.calls.append((fn.__name__, args))
        return super().submit(fn, *args, key=key)


def test_two_workers_plan_from_pieces_and_write_what_one_worker_writes(tmp_path, monkeypatch):
    monkeypatch.setattr(cut_pass, "MIN_PIECE_FRAMES", 12)
    folder = tmp_path / "in"
    folder.mkdir()
    with VideoWriter(folder / "two.mp4", fps=25, crf=10) as w:  # a cut at frame 16
        for name, start, n in (("bigbuckbunny.mp4", 40, 16), ("bikes.mp4", 0, 14)):
            with VideoReader(clip(name), start=start, stop=start + n) as r:
                for f in r:
                    w.write(cv2.resize(f, (64, 48), interpolation=cv2.INTER_AREA))
    request = RenderRequest.build("abstraction:toon")
    video = {"temporal": "flow-blend", "cuts": {"min_shot_length": 4}}
    results = {}
    for workers in (1, 2):
        pool = _Recording(workers)
        res = run_batch(request, folder, tmp_path / f"out{workers}", executor=pool, video=video)
        assert [f.status for f in res.files] == ["done"] and res.files[0].shots == 2
        results[workers] = (pool.calls, (tmp_path / f"out{workers}" / "two.mp4").read_bytes())
    one, two = results[1][0], results[2][0]
    assert [name for name, _ in one][:1] == ["plan_task"] and len(one[0][1]) == 3  # no scores
    names = [name for name, _ in two]
    assert names[:4] == ["pieces_task", "score_task", "score_task", "plan_task"]
    scores = two[3][1][3]
    assert [s.piece.start for s in scores] == [0, 15] and sum(s.frames for s in scores) == 30
    assert results[1][1] == results[2][1]  # the same cuts, shots and frames
