"""Encoding and scoring a unit's outputs beside the segmenter.

:class:`FramePost` takes each validated output of a scored frame and, on one helper
thread (zlib, the PNG decoder and the metrics release the GIL), encodes its files
(RUN_DIR-relative paths, docs/runs.md) and then scores it (its ground truth read and J/F
computed as it arrives; the table built once per evaluated sequence), so the segmenter
waits for neither and little is left to do when a sequence ends. One hand-off per frame:
a thread each for encoding and scoring cost two (the wake-ups, not the work, dominate on
small frames).
"""

from __future__ import annotations

import contextlib
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ivos_bench import run_folder as rf
from ivos_bench.harness.outputs import Output
from ivos_bench.index.protocols import Evaluation
from ivos_bench.png import encode_grey_png, encode_label_png

#: Scored frames waiting for encoding/scoring at most.
IN_FLIGHT = 8

if TYPE_CHECKING:
    from ivos_bench.evaluate.scoring import SequenceScorer


class FramePost:
    """Encodes and scores the scored frames on one helper thread, in submission order
    (each frame encoded, then scored); at most :data:`IN_FLIGHT` frames are pending.
    ``files`` (a list the caller owns) fills in frame order, ``scores`` with one table per
    evaluated sequence (at :meth:`end_evaluation`); ``on_frame(1)`` is called as each frame
    is scored.
    ``merge``: the frame's sequence is predicted by several units, so its probability is
    staged for the merge instead of written as a prediction."""

    def __init__(self, idx: Any, ordinal: int, save_probabilities: bool,
                 files: list[tuple[str, bytes]], scores: list[Any],
                 on_frame: Callable[[int], None] | None) -> None:
        self.idx, self.ordinal, self.save_probabilities = idx, ordinal, save_probabilities
        self.files, self.scores, self.on_frame = files, scores, on_frame
        self.frames = 0
        self.helper = ThreadPoolExecutor(1, thread_name_prefix="ivos-post")
        self.pending: deque[Future[None]] = deque()
        self.scorer_of: SequenceScorer | None = None

    def _submit(self, fn: Callable[..., None], *args: Any) -> None:
        while len(self.pending) >= IN_FLIGHT:
            self.pending.popleft().result()
        self.pending.append(self.helper.submit(fn, *args))

    def frame(self, ev: Any, i: int, name: str, out: Output, label: int, merge: bool) -> None:
        """Hand over scored frame ``i`` (called ``name``) of ``ev``, predicted as ``label``."""
        # q now: out.arr may be the segmenter's buffer, reused for its next frame
        q = out.q() if merge or self.save_probabilities else None
        self._submit(self._frame, ev, i, name, out.fg, q, label, merge)

    def end_evaluation(self, ev: Any) -> None:
        """Score what is left of ``ev``'s frames."""
        self._submit(self._flush, ev)

    def _frame(self, ev: Any, i: int, name: str, fg: NDArray[np.bool_],
               q: NDArray[np.uint8] | None, label: int, merge: bool) -> None:
        """Encode, then score, one frame; the frame is scored even when its encoding
        fails, and the encoding's error is the one raised (the first, in frame order)."""
        try:
            self._encode(ev.sequence_id, name, fg, q, label, merge)
        except BaseException:
            with contextlib.suppress(Exception):
                self._score(ev, i, fg, label)
            raise
        self._score(ev, i, fg, label)

    def _encode(self, seq: str, name: str, fg: NDArray[np.bool_], q: NDArray[np.uint8] | None,
                label: int, merge: bool) -> None:
        if merge:
            assert q is not None
            self.files.append((rf.staging_file(self.ordinal, label, seq, name),
                               encode_grey_png(q)))
        else:
            labels = fg.view(np.uint8) if label == 1 else fg.view(np.uint8) * np.uint8(label)
            self.files.append((rf.prediction_file(seq, name), encode_label_png(labels)))
        if q is not None and self.save_probabilities:
            self.files.append((rf.probability_file(seq, label, name), encode_grey_png(q)))

    def _score(self, ev: Any, i: int, fg: NDArray[np.bool_], label: int) -> None:
        if self.scorer_of is None:
            from ivos_bench.evaluate.scoring import SequenceScorer

            self.scorer_of = SequenceScorer(self.idx, Evaluation(
                ev.sequence_id, (), tuple(sorted(int(o) for o in ev.object_ids)),
                None if ev.split is None else str(ev.split)))
        # one scored object: the boolean map (no id check needed); else the label map
        self.scorer_of.frame(i, fg if len(ev.object_ids) == 1 else
                             fg.view(np.uint8) * np.uint8(label))
        self.frames += 1
        if self.on_frame is not None:
            self.on_frame(1)

    def _flush(self, ev: Any) -> None:
        if self.scorer_of is not None:
            self.scores.append(self.scorer_of.take())
            self.scorer_of = None

    def drain(self) -> tuple[list[tuple[str, bytes]], list[Any]]:
        """Wait for the work handed over so far and take its files and score tables out
        of ``files`` and ``scores`` (which are emptied)."""
        while self.pending:
            self.pending.popleft().result()
        files, scores = list(self.files), list(self.scores)
        self.files.clear()
        self.scores.clear()
        return files, scores

    def finish(self) -> None:
        """Wait for everything; re-raises the first error of the helper thread."""
        try:
            while self.pending:
                self.pending.popleft().result()
        finally:
            self.close()

    def close(self) -> None:
        """Stop the helper thread (pending work is cancelled)."""
        self.helper.shutdown(wait=True, cancel_futures=True)
