"""The plan's cut pass: the change score of every frame of the range, and the cuts they give.

:func:`brushwork.video.driver.plan` finds the scene cuts of the frames it will render with one
pass over them (:func:`scan`): each frame is shrunk, turned into Lab and compared with the one
before (:func:`brushwork.video.shots.change_scores`), then the causal detector decides on the
scores in order (:func:`find_cuts`).  Decoding is most of that pass (3 ms a frame at 640 x
360), and a batch's workers would wait for it, one frame after another: on a cluster, the
whole pass over a long video.

A score depends on two frames only, so the pass can also be split: :func:`split` cuts the
range into pieces of at least :data:`MIN_PIECE_FRAMES` frames, :func:`score_piece` scores
one (any process; each piece but the first decodes from the frame before it, so its first
frame has its score too), and :func:`join` puts their scores together in order.  The decision
stays one causal pass over all the scores, so the cuts are those of the single pass: the
scores are the same numbers (a seek decodes the frames a sequential read decodes, as the
driver's shots already rely on; :func:`join` refuses pieces that do not fit together, and the
plan then makes its own pass).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["MIN_PIECE_FRAMES", "CutPiece", "PieceScores", "scan_start", "scan", "split",
           "score_piece", "join", "find_cuts", "range_cuts"]

MIN_PIECE_FRAMES = 150  # a piece's decoding starts at a keyframe: up to a GOP before it


@dataclass(frozen=True)
class CutPiece:
    """Frames *start* .. *stop* - 1 of *input* (the reader's numbering; *stop* None: to the
    end) to score; *first*: the scanned range's first piece, whose first frame has no score;
    *fps* the frame rate an image sequence is read at (None: the default)."""

    input: str
    start: int
    stop: int | None
    first: bool
    fps: float | None = None

    @property
    def nominal(self) -> int | None:
        """Frames the piece covers if the input has them all (None: to the end)."""
        return None if self.stop is None else self.stop - self.start


@dataclass(frozen=True)
class PieceScores:
    """What :func:`score_piece` found: the piece, the *frames* of it that were read, and the
    change score of each (the first piece's first frame has none)."""

    piece: CutPiece
    frames: int
    scores: tuple[float, ...]


def scan_start(reader, video) -> tuple[int, int]:
    """``(scan_from, look)``: the first frame the pass reads and the warm-up it looks for a
    cut in.  A render from ``start`` with ``seek_warmup`` reads the warm-up and the
    detector's own history before it (its window and shortest shot), so a cut among the
    warm-up frames is found; otherwise the pass reads the range alone."""
    if not (video.start and video.driver.seek_warmup):
        return reader.start, 0
    look = min(video.driver.seek_warmup, reader.start)
    return max(0, reader.start - look - video.cuts.window - video.cuts.min_shot_length), look


def scan(reader, *, progress: bool = True) -> tuple[list[float], int]:
    """One pass over *reader*'s frames: their change scores and how many frames there were
    (with *progress*, reported as "finding cuts")."""
    from ..progress import report
    from .shots import change_scores

    counted = {"n": 0}
    total = reader.frame_count or 0

    def frames():
        for frame in reader:
            counted["n"] += 1
            if progress:
                report(counted["n"], total, "finding cuts")
            yield frame

    scores = change_scores(frames())
    return scores, counted["n"]


def split(input, scan_from: int, stop: int | None, estimate: int | None, pieces: int, *,
          fps: float | None = None) -> list[CutPiece]:
    """The pass over frames *scan_from* .. *stop* - 1 (None: to the end; about *estimate*
    frames) in at most *pieces* pieces of at least :data:`MIN_PIECE_FRAMES` frames, the last
    one open to the range's end; ``[]`` when it is too short to split (or its length is
    unknown)."""
    if estimate is None or pieces < 2:
        return []
    count = min(pieces, estimate // MIN_PIECE_FRAMES)
    if count < 2:
        return []
    bounds = [scan_from + round(k * estimate / count) for k in range(count)]
    stops = bounds[1:] + [stop]
    return [CutPiece(os.fsdecode(input), a, b, k == 0, fps)
            for k, (a, b) in enumerate(zip(bounds, stops))]


def score_piece(piece: CutPiece) -> PieceScores:
    """Decode one piece (from the frame before it, but for the first) and score its frames."""
    from ..io.video import open_reader

    begin = piece.start if piece.first else piece.start - 1
    reader = open_reader(piece.input, start=begin, stop=piece.stop, fps=piece.fps)
    try:
        scores, read = scan(reader, progress=False)
    finally:
        reader.close()
    return PieceScores(piece, read if piece.first else max(read - 1, 0), tuple(scores))


def join(results: Sequence[PieceScores], scan_from: int,
         stop: int | None) -> tuple[list[float], int] | None:
    """The scores of the whole pass from its pieces' (in order) and its frame count, as
    :func:`scan` gives them; None when the pieces do not make the range *scan_from* ..
    *stop* - 1 (one missing or out of order, a score too many or too few, frames after a
    piece that ended early)."""
    if not results or results[-1].piece.stop != stop:
        return None
    scores: list[float] = []
    pos, ended = scan_from, False
    for k, got in enumerate(results):
        piece = got.piece
        if ended:
            if got.frames:
                return None
            continue
        expected = max(got.frames - 1, 0) if piece.first else got.frames
        if piece.start != pos or piece.first != (k == 0) or len(got.scores) != expected:
            return None
        scores.extend(got.scores)
        pos += got.frames
        ended = piece.nominal is None or got.frames < piece.nominal
    return scores, pos - scan_from


def find_cuts(scores: Sequence[float], params) -> list[int]:
    """The causal detector's cuts over a pass's scores (frame 0 is the pass's first)."""
    from .shots import SceneCutDetector

    detector = SceneCutDetector(params)
    for score in scores:
        detector.push(score)
    return list(detector.cuts)


def range_cuts(found: Sequence[int], frames: int, offset: int,
               look: int) -> tuple[list[int], int, int]:
    """The range's cuts, frame count and warm-up from the pass's cuts *found* over *frames*
    frames that began *offset* frames before the range: the warm-up goes back to the latest
    cut at or before the range's start, at most *look* frames."""
    lead = look
    for c in found:
        if offset - look <= c <= offset:
            lead = offset - c
    return [c - offset for c in found if c > offset], frames - offset, lead
