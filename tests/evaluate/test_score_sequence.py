"""score_sequence: per-frame rows from the index's ground truth and in-memory predictions."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
import pytest
from evaluate_fakes import FakeEvaluation, FakeIndex, moving_square_masks
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ivos_bench.errors import IvosError
from ivos_bench.evaluate import SCORE_COLUMNS, score_sequence
from ivos_bench.metrics import score_label_maps


def _two_object_index() -> FakeIndex:
    gt = moving_square_masks(6)
    gt[:, 14:20, 20:28] = 2
    gt[:, 0, :] = 255
    return FakeIndex({"tasks/pouring/robot/s01": (gt, {1: "bottle3", 2: "mug12"})})


def test_rows_are_per_object_frame_and_match_the_metrics() -> None:
    idx = _two_object_index()
    seq = "tasks/pouring/robot/s01"
    gt = idx.data[seq][0]
    preds = {i: np.roll(gt[i], 1, axis=1) for i in range(6)}
    preds = {i: np.where(p == 255, 0, p).astype(np.uint8) for i, p in preds.items()}
    ev = FakeEvaluation(seq, (1, 2, 4), (2, 1), "tasks")
    df = score_sequence(idx, ev, preds)
    assert list(df.columns) == list(SCORE_COLUMNS)
    assert list(zip(df["object_id"], df["frame_index"], strict=True)) == [
        (1, 1), (1, 2), (1, 4), (2, 1), (2, 2), (2, 4)]
    assert list(df["instance"]) == ["bottle3"] * 3 + ["mug12"] * 3
    assert list(df["name"][:3]) == ["00001", "00002", "00004"]
    assert set(df["split"]) == {"tasks"}
    assert df["frame_index"].dtype == np.int64 and df["J"].dtype == np.float64
    for row in df.itertuples():
        s = score_label_maps(gt[row.frame_index], preds[row.frame_index], [row.object_id])[0]
        assert (row.J, row.F, row.F_precision, row.F_recall) == (
            s.J, s.F, s.F_precision, s.F_recall)
    assert 0 < df["J"].min() < 1


def test_missing_predictions_are_listed_or_scored_empty() -> None:
    idx = FakeIndex({"bear": (moving_square_masks(5), {1: None})})
    ev = FakeEvaluation("bear", (0, 1, 2, 3), (1,), "val")
    preds = {0: idx.mask("bear", 0), 2: idx.mask("bear", 2)}
    with pytest.raises(IvosError, match=r"2 scored frame.*00001, 00003"):
        score_sequence(idx, ev, preds)
    df = score_sequence(idx, ev, preds, allow_missing=True)
    assert list(df["J"]) == [1.0, 0.0, 1.0, 0.0]
    assert list(df["F"]) == [1.0, 0.0, 1.0, 0.0]
    assert df["instance"].isna().all()


def test_binary_0_255_prediction_is_the_single_object() -> None:
    idx = FakeIndex({"bear": (moving_square_masks(3), {1: None})})
    ev = FakeEvaluation("bear", (0, 1, 2), (1,), None)
    preds = {i: (idx.mask("bear", i) * 255).astype(np.uint8) for i in range(3)}
    df = score_sequence(idx, ev, preds)
    assert list(df["J"]) == [1.0, 1.0, 1.0]
    assert df["split"].isna().all()


def test_unknown_id_and_size_mismatch_name_the_file() -> None:
    idx = FakeIndex({"bear": (moving_square_masks(2), {1: None})})
    ev = FakeEvaluation("bear", (0, 1), (1,), "val")
    bad = idx.mask("bear", 0).copy()
    bad[0, 0] = 3
    with pytest.raises(IvosError, match=r"res/bear/00000\.png.*\[3\]"):
        score_sequence(idx, ev, {0: bad, 1: bad}, sources={0: "res/bear/00000.png"})
    with pytest.raises(IvosError, match=r"res/bear/00001\.png.*32x23"):
        score_sequence(idx, ev, {0: idx.mask("bear", 0), 1: np.zeros((23, 32), np.uint8)},
                       sources={1: "res/bear/00001.png"})
    with pytest.raises(IvosError, match="no object id"):
        score_sequence(idx, FakeEvaluation("bear", (0,), (2,), "val"), {0: bad})


def test_empty_frame_list_gives_typed_empty_table() -> None:
    idx = FakeIndex({"bear": (moving_square_masks(2), {1: None})})
    df = score_sequence(idx, FakeEvaluation("bear", (), (1,), "val"), {})
    assert len(df) == 0 and list(df.columns) == list(SCORE_COLUMNS)
    assert isinstance(df, pd.DataFrame)


def _rows(columns: tuple[str, ...], keys: list[tuple[Any, ...]]) -> dict[str, list[Any]]:
    """Score rows with the given (sequence_id, object_id, frame_index[, predicted_id])."""
    rows: dict[str, list[Any]] = {c: [] for c in columns}
    for n, key in enumerate(keys):
        seq, obj, fi, *pred = key
        values = {"sequence_id": seq, "split": None if n % 3 == 0 else "val",
                  "frame_index": fi, "name": f"{fi:05d}", "object_id": obj,
                  "instance": None if obj == 1 else f"thing{obj}", "predicted_id": pred[:1],
                  **{c: 0.25 + n / 7 for c in ("J", "F", "F_precision", "F_recall",
                                               "region_precision", "region_recall")}}
        for c in columns:
            rows[c].append(values[c][0] if c == "predicted_id" else values[c])
    return rows


@pytest.mark.parametrize("keys", [
    [("s", 1, 0), ("s", 1, 1), ("s", 1, 2)],                      # in order already
    [("s", 1, 0), ("s", 2, 0), ("s", 1, 1), ("s", 2, 1)],         # objects interleaved
    [("b", 2, 3), ("a", 1, 1), ("b", 2, 3), ("a", 1, 0)],         # ties keep their order
    []])
def test_typed_rows_is_the_table_pandas_builds(keys: list[tuple[Any, ...]]) -> None:
    """SequenceScorer.take's table: the dtypes, order and values of _typed(DataFrame)."""
    from ivos_bench.evaluate import scoring as sc

    rows = _rows(SCORE_COLUMNS, keys)
    pd.testing.assert_frame_equal(sc.typed_rows(rows, sc.SORT_KEYS),
                                  sc._typed(pd.DataFrame(rows), sc.SORT_KEYS))
    pairs = _rows(sc.PAIR_COLUMNS, [(*k, 5 - n % 2) for n, k in enumerate(keys)])
    pd.testing.assert_frame_equal(sc.typed_rows(pairs, sc.PAIR_SORT_KEYS),
                                  sc._typed(pd.DataFrame(pairs), sc.PAIR_SORT_KEYS))


def test_scorer_take_matches_score_sequence() -> None:
    from ivos_bench.evaluate.scoring import SequenceScorer

    idx = _two_object_index()
    seq = "tasks/pouring/robot/s01"
    gt = idx.data[seq][0]
    preds = {i: np.where(gt[i] == 255, 0, gt[i]).astype(np.uint8) for i in (4, 1, 2)}
    ev = FakeEvaluation(seq, (4, 1, 2), (2, 1), "tasks")
    scorer = SequenceScorer(idx, ev)
    for i, p in preds.items():  # out of frame order: take sorts
        scorer.frame(i, p)
    pd.testing.assert_frame_equal(scorer.take(), score_sequence(idx, ev, preds))


def _plain_sorted(df: pd.DataFrame, columns: tuple[str, ...], keys: list[str]) -> pd.DataFrame:
    """The canonical table the plain way: each column cast, a stable sort, a fresh index."""
    from ivos_bench.evaluate import scoring as sc

    typed = pd.DataFrame({c: df[c].astype("string" if c in sc._STRINGS else
                                          "float64" if c in sc._FLOATS else "int64")
                          for c in columns})
    return typed.sort_values(keys, kind="stable").reset_index(drop=True)


_KEY_ROWS = st.lists(st.tuples(st.sampled_from(["a", "b", "B", "seq-10", "seq-9", "Ä"]),
                               st.integers(1, 3), st.integers(0, 4)), max_size=12)


@settings(max_examples=150, deadline=None)
@given(keys=_KEY_ROWS, ordered=st.booleans(), typed=st.booleans(), missing=st.booleans())
# typed tables one step out of order, by each key in turn
@example(keys=[("b", 1, 0), ("a", 1, 0)], ordered=False, typed=True, missing=False)
@example(keys=[("a", 2, 0), ("a", 1, 0)], ordered=False, typed=True, missing=False)
@example(keys=[("a", 1, 1), ("a", 1, 0)], ordered=False, typed=True, missing=False)
@example(keys=[("a", 1, 0), ("a", 1, 1), ("a", 1, 0)], ordered=False, typed=True, missing=False)
def test_sorted_tables_are_the_plain_cast_and_stable_sort(
        keys: list[tuple[Any, ...]], ordered: bool, typed: bool, missing: bool) -> None:
    """sort_scores / sort_pairs on tables typed or not, in key order or not (a table that is
    both is returned as it is, re-indexed), a sequence id missing or not."""
    from ivos_bench.evaluate import scoring as sc

    if ordered:
        keys = sorted(keys, key=lambda k: k)  # ties: equal tuples, any order is stable
    for columns, sort_keys, make in ((sc.SCORE_COLUMNS, sc.SORT_KEYS, sc.sort_scores),
                                     (sc.PAIR_COLUMNS, sc.PAIR_SORT_KEYS, sc.sort_pairs)):
        rows = _rows(columns, [(*k, 2 - n % 2) for n, k in enumerate(keys)])
        df = pd.DataFrame(rows)
        if typed and len(df):
            df = _plain_sorted(df, columns, []).set_axis(range(10, 10 + len(df)))
        if missing and len(df):
            df.loc[df.index[-1], "sequence_id"] = None
        expected = (_plain_sorted(df, columns, sort_keys) if len(df) else
                    make(pd.DataFrame({c: [] for c in columns})))
        pd.testing.assert_frame_equal(make(df), expected, check_exact=True)
