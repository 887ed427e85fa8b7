"""FramePost: a unit's scored frames encoded and scored beside the segmenter, on one
helper thread, in frame order."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pandas as pd
import pytest

from ivos_bench.harness import post as post_module
from ivos_bench.harness.outputs import validate
from ivos_bench.harness.post import IN_FLIGHT, FramePost
from ivos_bench.index.protocols import Evaluation
from ivos_bench.png import decode_png

N, H, W = 12, 10, 14


class _Index:
    """One sequence of N frames with a moving square (object 2)."""

    def __init__(self) -> None:
        self.masks = np.zeros((N, H, W), np.uint8)
        for i in range(N):
            self.masks[i, 2:6, i % 8:i % 8 + 4] = 2

    def frames(self, sequence: str) -> pd.DataFrame:
        return pd.DataFrame({"sequence_id": [sequence] * N, "frame_index": list(range(N)),
                             "name": [f"{i:05d}" for i in range(N)]})

    def objects(self, sequence: str) -> pd.DataFrame:
        return pd.DataFrame({"sequence_id": [sequence], "object_id": [2], "instance": [None]})

    def mask(self, sequence: str, frame: int) -> np.ndarray:
        return self.masks[frame]


def _predictions(idx: _Index) -> list[np.ndarray]:
    return [np.roll(idx.masks[i] == 2, i % 3, axis=1) for i in range(N)]


def test_frames_are_encoded_and_scored_in_order_on_one_thread() -> None:
    from ivos_bench.evaluate import score_sequence

    idx, ev = _Index(), Evaluation("s", tuple(range(N)), (2,), "val")
    files: list[tuple[str, bytes]] = []
    scores: list[Any] = []
    counted: list[int] = []
    helpers: set[str] = set()
    before = set(threading.enumerate())
    post = FramePost(idx, 0, False, files, scores, counted.append)
    preds = _predictions(idx)
    for i, pred in enumerate(preds):
        post.frame(ev, i, f"{i:05d}", validate(pred, (H, W)), 2, False)
        assert len(post.pending) <= IN_FLIGHT
        helpers |= {t.name.rsplit("_", 1)[0] for t in set(threading.enumerate()) - before}
    post.end_evaluation(ev)
    post.finish()
    assert helpers == {"ivos-post"}  # one helper thread: one hand-off per frame
    assert [name for name, _ in files] == [f"predictions/s/{i:05d}.png" for i in range(N)]
    for (_, data), pred in zip(files, preds, strict=True):
        np.testing.assert_array_equal(decode_png(data), pred.astype(np.uint8) * 2)
    want = score_sequence(idx, ev, {i: p.astype(np.uint8) * 2 for i, p in enumerate(preds)})
    [got] = scores
    pd.testing.assert_frame_equal(got, want)
    assert post.frames == N and counted == [1] * N


def test_an_encoding_error_is_raised_and_its_frame_still_scored(
        monkeypatch: pytest.MonkeyPatch) -> None:
    idx, ev = _Index(), Evaluation("s", tuple(range(N)), (2,), None)
    real = post_module.encode_label_png
    calls = []

    def failing(labels: Any) -> bytes:
        calls.append(1)
        if len(calls) in (N - 1, N):  # the last two: both still pending at finish
            raise ValueError(f"cannot encode #{len(calls)}")
        return real(labels)

    monkeypatch.setattr(post_module, "encode_label_png", failing)
    post = FramePost(idx, 0, False, [], [], None)
    for i, pred in enumerate(_predictions(idx)):
        post.frame(ev, i, f"{i:05d}", validate(pred, (H, W)), 2, False)
    with pytest.raises(ValueError, match=f"#{N - 1}"):  # the first error, in frame order
        post.finish()
    assert post.frames == N  # the frames whose encoding failed were scored too
