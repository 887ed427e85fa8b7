"""Multi-object label maps: per-object scores, void, binary 0/255 masks, unknown ids."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from metrics_reference import ref_jaccard, ref_prf

from ivos_bench.errors import IvosError
from ivos_bench.metrics import prediction_labels, score_label_maps


def _scene() -> tuple[np.ndarray, np.ndarray]:
    gt = np.zeros((30, 40), np.uint8)
    gt[2:12, 3:15] = 1
    gt[15:28, 20:38] = 2
    gt[10:14, 10:25] = 255  # void band across both objects
    pred = np.zeros_like(gt)
    pred[3:13, 4:16] = 1
    pred[16:25, 18:36] = 2
    return gt, pred


def test_each_object_is_scored_against_its_own_id_with_void_removed() -> None:
    gt, pred = _scene()
    scores = score_label_maps(gt, pred, [1, 2], bound_th=2)
    void = gt == 255
    for k, s in zip([1, 2], scores, strict=True):
        j = s.J
        assert j == pytest.approx(ref_jaccard(gt == k, pred == k, void), abs=1e-12)
        assert (s.F_precision, s.F_recall, s.F) == pytest.approx(
            ref_prf(gt == k, pred == k, void, 2), abs=1e-12)


def test_object_missing_from_prediction_scores_as_empty() -> None:
    gt, pred = _scene()
    pred[pred == 2] = 0
    s = score_label_maps(gt, pred, [1, 2])[1]
    assert (s.J, s.F, s.F_precision, s.F_recall) == (0.0, 0.0, 1.0, 0.0)


def test_binary_0_255_mask_is_one_object_not_object_255() -> None:
    pred = np.zeros((8, 8), np.uint8)
    pred[2:5, 2:6] = 255
    labels = prediction_labels(pred, [1], source="res/seq/00003.png")
    assert set(np.unique(labels)) == {0, 1}
    assert np.array_equal(labels == 1, pred == 255)
    # for a scored object with another id (a task sequence), 255 is that object
    assert set(np.unique(prediction_labels(pred, [4], allowed_ids=[3, 4]))) == {0, 4}
    assert set(np.unique(prediction_labels(pred.astype(bool), [2]))) == {0, 2}


def test_unknown_id_names_the_file() -> None:
    pred = np.zeros((8, 8), np.uint8)
    pred[0, 0] = 1
    pred[1, 1] = 7
    with pytest.raises(IvosError, match=r"res/seq/00003\.png.*\[7\]"):
        prediction_labels(pred, [1, 2], source="res/seq/00003.png")
    pred[1, 1] = 255  # 255 with several objects is not a binary mask
    with pytest.raises(IvosError, match="255"):
        prediction_labels(pred, [1, 2], source="x.png")
    assert prediction_labels(pred[:1], [1, 2], allowed_ids=[1, 2]) is not None


def test_bad_shapes_and_dtypes_are_errors() -> None:
    with pytest.raises(IvosError, match="single-channel"):
        prediction_labels(np.zeros((4, 4, 3), np.uint8), [1], source="a.png")
    with pytest.raises(IvosError, match="negative"):
        prediction_labels(np.full((4, 4), -1, np.int32), [1], source="a.png")
    with pytest.raises(IvosError, match="integer"):
        prediction_labels(np.zeros((4, 4), np.float32), [1], source="a.png")
    with pytest.raises(IvosError, match=r"a\.png.*5x4"):
        score_label_maps(np.zeros((4, 6), np.uint8), np.zeros((4, 5), np.uint8), [1],
                         source="a.png")


@settings(max_examples=150, deadline=None)
@given(arrays(np.uint8, st.tuples(st.integers(1, 8), st.integers(1, 8)),
              elements=st.sampled_from([0, 1, 2, 3, 5, 255])),
       st.sets(st.sampled_from([1, 2, 3, 4, 5]), min_size=1))
def test_prediction_check_accepts_exactly_the_known_ids(pred: np.ndarray, allowed: set[int]
                                                        ) -> None:
    scored = sorted(allowed)[:1]
    present = set(np.unique(pred).tolist()) - {0}
    if present == {255}:
        assert np.array_equal(prediction_labels(pred, scored, allowed) == scored[0], pred == 255)
    elif present <= allowed:
        assert prediction_labels(pred, scored, allowed) is pred
    else:
        with pytest.raises(IvosError, match=str(sorted(present - allowed)[0])):
            prediction_labels(pred, scored, allowed, source="p.png")
