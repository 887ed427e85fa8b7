"""Scoring a human segmenter against an index's human regions."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from baselines.motadapt.human_eval import PixelCounts, human_truth, score_human_segmenter
from ivos_bench.errors import IvosError

H, W = 8, 10


class TinyIndex:
    """Two sequences, two annotated frames each; object 2 is the human."""

    def __init__(self) -> None:
        self.masks: dict[tuple[str, int], np.ndarray] = {}
        for sid in ("teaching/a", "tasks/b"):
            for f in (0, 1):
                m = np.zeros((H, W), np.uint8)
                m[1:4, 1:4] = 1                  # the object
                if sid == "teaching/a":
                    m[5:8, 5 + f:8 + f] = 2      # the human
                m[0, :] = 255                    # void
                self.masks[sid, f] = m

    def sequences(self) -> pd.DataFrame:
        return pd.DataFrame({"sequence_id": ["teaching/a", "tasks/b"],
                             "setting": ["teaching", "task"],
                             "illumination": ["indoor", None], "actor": [None, "robot"]})

    def objects(self, sequence: str) -> pd.DataFrame:
        return pd.DataFrame({"object_id": [1, 2], "role": ["object", "human"]})

    def frames(self, sequence: str) -> pd.DataFrame:
        return pd.DataFrame({"frame_index": [0, 1, 2], "annotated": [True, True, False]})

    def mask(self, sequence: str, frame: int) -> np.ndarray:
        return self.masks[sequence, frame]

    def image(self, sequence: str, frame: int) -> np.ndarray:
        # the "frame" carries its truth in the red channel, so a segmenter can cheat exactly
        rgb = np.zeros((H, W, 3), np.uint8)
        rgb[..., 0] = self.masks[sequence, frame]
        return rgb


def test_a_perfect_segmenter_scores_one_and_void_is_never_counted() -> None:
    report = score_human_segmenter(TinyIndex(), lambda rgb: rgb[..., 0] == 2)
    df = report.to_pandas().set_index("group")
    assert list(df.index) == ["task/robot", "teaching/indoor", "all"]
    assert df.loc["all", "precision"] == 1.0 and df.loc["all", "recall"] == 1.0
    assert df.loc["all", "frames"] == 4 and df.loc["all", "frames_with_human"] == 2
    # everything marked: the void row is left out, frames without a human add FPs
    everything = score_human_segmenter(TinyIndex(), lambda rgb: np.ones(rgb.shape[:2], bool))
    t = everything.total
    assert t.tp == 2 * 9 and t.fn == 0 and t.fp == 4 * (H - 1) * W - 2 * 9
    assert np.isnan(everything.groups["task/robot"].recall)


def test_a_segmenter_of_the_wrong_size_is_a_located_error() -> None:
    with pytest.raises(IvosError, match="teaching/a frame 0"):
        score_human_segmenter(TinyIndex(), lambda rgb: np.zeros((2, 2), bool))


def test_frame_step_and_sequence_choice() -> None:
    calls: list[Any] = []

    def seg(rgb: np.ndarray) -> np.ndarray:
        calls.append(rgb)
        return np.zeros(rgb.shape[:2], bool)
    score_human_segmenter(TinyIndex(), seg, sequence_ids=["tasks/b"], frame_step=2)
    assert len(calls) == 1


@settings(max_examples=100, deadline=None)
@given(arrays(bool, (5, 6)), arrays(bool, (5, 6)), arrays(bool, (5, 6)))
def test_pixel_counts_match_a_plain_count(pred: np.ndarray, truth: np.ndarray,
                                          valid: np.ndarray) -> None:
    c = PixelCounts()
    c.add(pred, truth, valid)
    cells = list(zip(pred.ravel(), truth.ravel(), valid.ravel(), strict=True))
    assert c.tp == sum(p and t and v for p, t, v in cells)
    assert c.fp == sum(p and not t and v for p, t, v in cells)
    assert c.fn == sum(t and not p and v for p, t, v in cells)
    if c.tp + c.fp:
        assert c.precision == c.tp / (c.tp + c.fp)


@given(st.lists(st.integers(0, 255), min_size=1, max_size=20))
def test_human_truth_takes_the_human_ids_and_leaves_void_out(values: list[int]) -> None:
    labels = np.array(values, np.uint8).reshape(1, -1)
    truth, valid = human_truth(labels, [3, 7])
    assert truth.tolist() == [[v in (3, 7) for v in values]]
    assert valid.tolist() == [[v != 255 for v in values]]
