"""The plan's cut pass in pieces (:mod:`brushwork.video.cut_pass`): scored apart, the pieces
give the one pass's scores bit for bit, so the plan finds the same cuts; pieces that do not
make the range are refused and the plan reads the frames itself."""

from __future__ import annotations

import dataclasses

import cv2
import pytest

from brushwork.io.video import VideoReader, VideoWriter, open_reader
from brushwork.request import RenderRequest
from brushwork.video import cut_pass, driver
from brushwork.video.shots import SceneCutDetector, change_scores
from helpers import clip

CUTS = {"min_shot_length": 4}


@pytest.fixture(scope="module")
def three_shots(tmp_path_factory):
    """Real footage: Big Buck Bunny, bikes, Big Buck Bunny again (20, 30 and 25 frames)."""
    path = tmp_path_factory.mktemp("cutpass") / "three.mp4"
    with VideoWriter(path, fps=25, crf=10) as w:
        for name, start, n in (("bigbuckbunny.mp4", 40, 20), ("bikes.mp4", 0, 30),
                               ("bigbuckbunny.mp4", 100, 25)):
            with VideoReader(clip(name), start=start, stop=start + n) as r:
                for f in r:
                    w.write(cv2.resize(f, (80, 48), interpolation=cv2.INTER_AREA))
    return path


@pytest.fixture
def small_pieces(monkeypatch):
    monkeypatch.setattr(cut_pass, "MIN_PIECE_FRAMES", 10)


def _pieces(request, path, out, n):
    pieces = driver.cut_pieces(request, path, out, pieces=n)
    return pieces, [driver.score_cuts(p) for p in pieces]


def test_pushing_the_scores_finds_the_cuts_updating_with_frames_finds(three_shots):
    frames = list(open_reader(three_shots))
    updated = SceneCutDetector(CUTS)
    for f in frames:
        updated.update(f)
    pushed = SceneCutDetector(CUTS)
    for s in change_scores(frames):
        pushed.push(s)
    assert updated.cuts == pushed.cuts == [20, 50]
    assert updated.scores == pushed.scores


@pytest.mark.parametrize("video", [{}, {"start": 30, "driver": {"seek_warmup": 12}},
                                   {"start": 5, "stop": 70}])
def test_pieces_scored_apart_give_the_one_pass_scores_and_plan(three_shots, tmp_path, video,
                                                                small_pieces):
    request = RenderRequest.build("abstraction:toon", video={"cuts": CUTS, **video})
    whole = driver.plan(request, three_shots, tmp_path / "a.mp4")
    pieces, scored = _pieces(request, three_shots, tmp_path / "b.mp4", 4)
    assert len(pieces) >= 3 and pieces[0].first and not any(p.first for p in pieces[1:])
    assert [p.stop for p in pieces[:-1]] == [p.start for p in pieces[1:]]  # contiguous
    # the scores themselves, bit for bit, against one pass over the same frames
    v = request.for_video().video
    with open_reader(three_shots, start=v.start, stop=v.stop) as reader:
        scan_from, _ = cut_pass.scan_start(reader, v)
        stop = reader.stop
    with open_reader(three_shots, start=scan_from, stop=stop) as reader:
        one_pass = cut_pass.scan(reader)
    assert cut_pass.join(scored, scan_from, stop) == one_pass
    split = driver.plan(request, three_shots, tmp_path / "b.mp4", cut_scores=scored)
    assert split.cuts == whole.cuts and split.shots == whole.shots
    assert whole.cuts  # the footage's cuts are in the range


def test_pieces_that_do_not_make_the_range_are_refused(three_shots, tmp_path, small_pieces):
    request = RenderRequest.build("abstraction:toon", video={"cuts": CUTS})
    pieces, scored = _pieces(request, three_shots, tmp_path / "o.mp4", 4)
    start = pieces[0].start
    assert cut_pass.join(scored, start, None) is not None
    assert cut_pass.join(scored[:-1], start, None) is None  # the last one missing
    assert cut_pass.join(scored[1:], start, None) is None  # the first one missing
    assert cut_pass.join([scored[0], scored[2], scored[1], *scored[3:]], start, None) is None
    short = dataclasses.replace(scored[1], scores=scored[1].scores[:-1])
    assert cut_pass.join([scored[0], short, *scored[2:]], start, None) is None
    assert cut_pass.join(scored, start + 1, None) is None
    # the plan then reads the frames itself: the same cuts as without pieces
    whole = driver.plan(request, three_shots, tmp_path / "a.mp4")
    again = driver.plan(request, three_shots, tmp_path / "o.mp4", cut_scores=scored[:-1])
    assert again.cuts == whole.cuts == (20, 50)


def test_no_pieces_when_not_worth_it_or_already_planned(three_shots, tmp_path, small_pieces,
                                                        monkeypatch):
    request = RenderRequest.build("abstraction:toon", video={"cuts": CUTS})
    out = tmp_path / "o.mp4"
    assert driver.cut_pieces(request, three_shots, out, pieces=1) == []
    assert len(driver.cut_pieces(request, three_shots, out, pieces=3)) == 3
    driver.plan(request, three_shots, out)  # the job folder now holds this render's plan
    assert driver.cut_pieces(request, three_shots, out, pieces=3, resume=True) == []
    assert len(driver.cut_pieces(request, three_shots, out, pieces=3)) == 3  # not resuming
    monkeypatch.setattr(cut_pass, "MIN_PIECE_FRAMES", 40)  # 75 frames: one piece of 40
    assert driver.cut_pieces(request, three_shots, out, pieces=3) == []
