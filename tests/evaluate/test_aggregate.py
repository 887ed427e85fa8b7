"""DAVIS, mIoU and FBMS aggregations on hand-computed tables; EvaluationResult outputs."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench.errors import IvosError
from ivos_bench.evaluate import DAVIS_COLUMNS, EvaluationResult, global_table, per_object_table


def _scores() -> pd.DataFrame:
    rows = []

    def add(seq: str, split: str, obj: int, js: list[float], fs: list[float]) -> None:
        for i, (j, f) in enumerate(zip(js, fs, strict=True)):
            rows.append({"sequence_id": seq, "split": split, "frame_index": i, "name": f"{i:05d}",
                         "object_id": obj, "instance": None, "J": j, "F": f, "F_precision": f,
                         "F_recall": f, "region_precision": 1.0, "region_recall": 0.5})

    add("A", "scale", 1, [1.0, 0.5, 0.0, 0.5], [1.0, 1.0, 0.0, 0.0])
    add("A", "scale", 2, [0.2, 0.2], [0.4, 0.4])
    add("B", "rotation", 1, [0.9, 0.9, 0.9], [0.6, 0.6, 0.6])
    return pd.DataFrame(rows).sample(frac=1.0, random_state=3)  # order must not matter


def test_per_object_statistics() -> None:
    t = per_object_table(_scores()).set_index(["Sequence", "Object"])
    a1 = t.loc[("A", 1)]
    assert (a1["J-Mean"], a1["J-Recall"], a1["J-Decay"]) == pytest.approx((0.5, 0.25, 0.5))
    assert (a1["F-Mean"], a1["F-Recall"], a1["F-Decay"]) == pytest.approx((0.5, 0.5, 1.0))
    assert a1["J&F-Mean"] == pytest.approx(0.5)
    assert t.loc[("A", 2), "J-Decay"] == pytest.approx(0.0)
    assert t.loc[("B", 1), "Frames"] == 3


def test_davis_averages_objects_and_miou_averages_sequences() -> None:
    g = global_table(_scores()).set_index("Split")
    assert list(g.index) == ["all", "rotation", "scale"]
    assert g.loc["all", "J-Mean"] == pytest.approx(1.6 / 3)  # per object, not per frame (5.1/9)
    assert g.loc["all", "F-Mean"] == pytest.approx(0.5)
    assert g.loc["all", "J&F-Mean"] == pytest.approx((1.6 / 3 + 0.5) / 2)
    assert g.loc["scale", "J-Mean"] == pytest.approx(0.35)
    assert g.loc["scale", "mIoU"] == pytest.approx(0.4)  # (2.0 + 0.4) / 6 frames of sequence A
    assert g.loc["rotation", "mIoU"] == pytest.approx(0.9)
    assert g.loc["all", "mIoU"] == pytest.approx(0.65)
    assert (g.loc["all", "FBMS-Precision"], g.loc["all", "FBMS-Recall"],
            g.loc["all", "FBMS-F"]) == pytest.approx((1.0, 0.5, 2 / 3))
    assert (g.loc["scale", "Sequences"], g.loc["scale", "Objects"], g.loc["scale", "Frames"]) == (
        1, 2, 4)


def test_result_accessors_and_outputs(tmp_path: Path) -> None:
    res = EvaluationResult.from_scores(_scores(), protocol="hri", frame_rule="rule")
    assert res.miou_per_split() == pytest.approx({"rotation": 0.9, "scale": 0.4})
    assert res.miou("scale") == pytest.approx(0.4)
    assert res.davis()["J-Mean"] == pytest.approx(1.6 / 3)
    out = res.write(tmp_path / "out")
    names = sorted(p.name for p in out.iterdir())
    assert names == ["evaluation.json", "global_results-val.csv", "global_results.csv",
                     "per-sequence_results-val.csv", "per-sequence_results.csv",
                     "scores.parquet"]
    g = pd.read_csv(out / "global_results.csv")
    assert list(g.columns[4:11]) == DAVIS_COLUMNS
    assert g.loc[0, "J-Mean"] == pytest.approx(1.6 / 3, abs=1e-15)  # full precision on disk
    back = pd.read_parquet(out / "scores.parquet")
    pd.testing.assert_frame_equal(back, res.per_frame())
    summary = json.loads((out / "evaluation.json").read_text())
    assert summary["global"][0]["Split"] == "all" and summary["protocol"] == "hri"
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(IvosError, match="not empty"):
        res.write(out)
    res.write(out, force=True)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == first  # same inputs, same bytes
    assert "J&F-Mean" in res.format_table()


def test_empty_table_aggregates_to_nan_not_errors() -> None:
    res = EvaluationResult.from_scores(_scores().iloc[0:0])
    g = res.global_table()
    assert list(g["Split"]) == ["all"] and pd.isna(g.loc[0, "J-Mean"])
    json.loads(res.to_json())


def _reference_per_object(scores: pd.DataFrame) -> pd.DataFrame:
    """The per-object table by a pandas group-by, the plain way to write it."""
    from ivos_bench.evaluate.aggregate import PER_OBJECT_COLUMNS
    from ivos_bench.metrics import statistics

    rows = []
    df = scores.assign(_split=scores["split"].astype("string").fillna("")).sort_values(
        ["_split", "sequence_id", "object_id", "frame_index"], kind="stable")
    for (split, seq, obj), g in df.groupby(["_split", "sequence_id", "object_id"], sort=True):
        jm, jr, jd = statistics(g["J"].to_numpy())
        fm, fr, fd = statistics(g["F"].to_numpy())
        inst = g["instance"].iloc[0]
        rows.append({"Sequence": seq, "Object": int(obj),
                     "Instance": None if pd.isna(inst) else str(inst), "Split": split or None,
                     "Frames": len(g), "J&F-Mean": (jm + fm) / 2, "J-Mean": jm, "J-Recall": jr,
                     "J-Decay": jd, "F-Mean": fm, "F-Recall": fr, "F-Decay": fd})
    return pd.DataFrame(rows, columns=PER_OBJECT_COLUMNS)


@st.composite
def score_tables(draw: st.DrawFn) -> pd.DataFrame:
    rows = []
    for s in range(draw(st.integers(1, 4))):
        seq = draw(st.sampled_from(["A", "B", "b", "seq-10", "seq-9", "Ä"]))
        split = draw(st.sampled_from([None, "scale", "rotation", "val"]))
        for obj in draw(st.sets(st.integers(1, 5), min_size=1, max_size=3)):
            inst = draw(st.sampled_from([None, "cup", "toy"]))
            for i in range(draw(st.integers(1, 12))):
                j, f = draw(st.floats(0, 1)), draw(st.floats(0, 1))
                rows.append({"sequence_id": f"{seq}{s}", "split": split, "frame_index": i,
                             "name": f"{i:05d}", "object_id": obj, "instance": inst, "J": j,
                             "F": f, "F_precision": f, "F_recall": f,
                             "region_precision": j, "region_recall": f})
    df = pd.DataFrame(rows)
    df = df.sample(frac=1.0, random_state=draw(st.integers(0, 99))).reset_index(drop=True)
    for c in ("sequence_id", "split", "name", "instance"):
        df[c] = df[c].astype("string")
    return df


@settings(max_examples=80, deadline=None)
@given(score_tables())
def test_per_object_and_global_tables_equal_the_plain_group_by(scores: pd.DataFrame) -> None:
    from ivos_bench.evaluate.aggregate import _summary_row

    per_object = per_object_table(scores)
    pd.testing.assert_frame_equal(per_object, _reference_per_object(scores), check_exact=True)
    table = global_table(scores)
    row = table.iloc[0]
    assert row["Frames"] == len(scores[["sequence_id", "frame_index"]].drop_duplicates())
    assert row["Sequences"] == scores["sequence_id"].nunique()
    keys = scores["split"].fillna("")
    for split in sorted(set(keys) - {""}):  # each split row as if computed on its own rows
        mine = table.set_index("Split").loc[split]
        alone = _summary_row(split, scores[keys == split].reset_index(drop=True),
                             _reference_per_object(scores[keys == split]))
        assert [mine[c] for c in alone if c != "Split"] == pytest.approx(
            [alone[c] for c in alone if c != "Split"], nan_ok=True, rel=0, abs=0)


def _reference_summary(scores: pd.DataFrame) -> dict[str, float]:
    """Row ``all`` of the global table by plain pandas calls over the plain per-object table."""
    per_object = _reference_per_object(scores)
    row = {c: float(per_object[c].mean()) for c in DAVIS_COLUMNS[1:]}
    row["J&F-Mean"] = (row["J-Mean"] + row["F-Mean"]) / 2
    row["Sequences"] = scores["sequence_id"].nunique()
    row["Objects"] = len(per_object)
    row["Frames"] = len(scores[["sequence_id", "frame_index"]].drop_duplicates())
    row["mIoU"] = float(scores.groupby("sequence_id", sort=True)["J"].mean().mean())
    p, r = float(scores["region_precision"].mean()), float(scores["region_recall"].mean())
    row.update({"FBMS-Precision": p, "FBMS-Recall": r,
                "FBMS-F": 0.0 if p + r == 0 else 2 * p * r / (p + r)})
    return row


@settings(max_examples=80, deadline=None)
@given(score_tables())
def test_row_all_equals_plain_pandas_to_the_bit(scores: pd.DataFrame) -> None:
    from ivos_bench.evaluate.aggregate import GLOBAL_COLUMNS

    row = global_table(scores).iloc[0]
    expected = _reference_summary(scores)
    assert set(expected) == set(GLOBAL_COLUMNS) - {"Split"}
    assert [row[c] for c in expected] == pytest.approx(list(expected.values()), rel=0, abs=0,
                                                      nan_ok=True)


def test_frames_are_counted_per_sequence_however_far_apart_their_numbers() -> None:
    scores = _scores().reset_index(drop=True)
    scores["frame_index"] = scores["frame_index"] * 2**61  # no single int64 key fits
    row = global_table(scores).iloc[0]
    assert row["Frames"] == len(scores[["sequence_id", "frame_index"]].drop_duplicates()) == 7
    assert row["Sequences"] == 2
