from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from ivos_bench.errors import IvosError
from ivos_bench.index.api import Index, open_index

TASK = "tasks/pouring/robot/s01"
SCALE = "teaching/bottle/bottle1/scale/indoor"


def test_sequences_columns_and_selection(raw_index: Index) -> None:
    seqs = raw_index.sequences()
    assert len(seqs) == 6
    row = seqs.set_index("sequence_id").loc[SCALE]
    assert (row.setting, row.category, row.instance, row.transformation, row.illumination,
            row.split) == ("teaching", "bottle", "bottle1", "scale", "indoor", "scale")
    assert row.task is None and row.actor is None
    assert (row.num_frames, row.num_annotated, row.width, row.height, row.fps) == (6, 4, 32, 24,
                                                                                     10.0)
    assert list(raw_index.sequences(split="rotation").sequence_id) == [
        "teaching/bottle/bottle1/planar_rotation/daylight"]
    assert raw_index.sequence_ids(split=["scale", "tasks"]) == [TASK, SCALE]
    assert raw_index.sequence_ids(transformation="translation", illumination="indoor") == [
        "teaching/bottle/bottle1/translation/indoor", "teaching/mug/mug1/translation/indoor"]
    assert raw_index.sequence_ids(task="pouring", actor="robot") == [TASK]
    assert len(raw_index.frames(split="tasks")) == 6


def test_frames_timestamps_and_annotated(raw_index: Index) -> None:
    f = raw_index.frames(sequence=TASK)
    assert list(f.name) == [f"{i:06d}" for i in range(6)]
    np.testing.assert_allclose(f.timestamp_s, 0.05 + np.arange(6) / 10.0)
    assert list(f.frame_index[f.annotated]) == [0, 3, 5]
    assert f.file.iloc[0] == f"{TASK}/frames/000000.jpg"


def test_objects_are_sorted_by_role_then_instance(raw_index: Index) -> None:
    o = raw_index.objects(sequence=TASK)
    assert list(zip(o.object_id, o.instance, o.role, strict=True)) == [
        (1, "bottle1", "object"), (2, "mug1", "distractor"), (3, None, "human")]


def test_mask_is_rasterized_in_region_order(raw_index: Index) -> None:
    m = raw_index.mask(TASK, 3)
    assert m.dtype == np.uint8 and m.shape == (24, 32)
    # mug box [1,9)x[1,9) painted first, bottle [5,15)x[5,15) over it, human [12,20) on top
    assert m[2, 2] == 2 and m[6, 6] == 1 and m[13, 13] == 3 and m[0, 0] == 0
    assert (m == 1).sum() == 10 * 10 - 3 * 3  # bottle minus the human's corner [12,15)^2
    assert raw_index.instance_mask(TASK, "000003", "mug1").sum() == 8 * 8 - 4 * 4
    assert not raw_index.instance_mask(TASK, 3, "apple1").any()
    with pytest.raises(IvosError, match="not annotated"):
        raw_index.mask(TASK, 1)
    with pytest.raises(IvosError, match="no frame 42"):
        raw_index.mask(TASK, 42)


def test_regions_table(raw_index: Index) -> None:
    r = raw_index.regions(sequence=TASK)
    assert len(r) == 9
    first = r.iloc[0]
    assert first.shape_kind == "polygon" and first.role == "distractor" and first.object_id == 2
    assert list(first.points_x) == [1.0, 9.0, 9.0, 1.0]
    assert (first.bbox_x, first.bbox_y, first.bbox_w, first.bbox_h, first.area) == (
        1.0, 1.0, 8.0, 8.0, 64.0)
    assert json.loads(first.attributes) == {"category": "mug", "instance": "mug1",
                                            "role": "distractor"}


def test_image_is_rgb(raw_index: Index) -> None:
    import cv2

    img = raw_index.image(TASK, 0)
    bgr = cv2.imread(str(raw_index.root / TASK / "frames/000000.jpg"))
    assert img.shape == (24, 32, 3) and img.dtype == np.uint8
    np.testing.assert_array_equal(img[..., ::-1], bgr)


def test_trajectories_keep_waypoints_samples_recorded(raw_index: Index) -> None:
    t = raw_index.trajectories(sequence=TASK)
    assert sorted(set(t.kind)) == ["recorded", "sample", "waypoint"]
    wp = t[t.kind == "waypoint"]
    s = t[t.kind == "sample"].sort_values("row")
    assert len(wp) == 4 and len(s) == 6 and len(t[t.kind == "recorded"]) == 4
    assert list(wp.source_line) == [2, 3, 4, 5]
    spline = CubicSpline(wp.time_s.to_numpy(), wp.q3.to_numpy(), bc_type="clamped")
    inside = s.time_s <= wp.time_s.max()
    np.testing.assert_allclose(s.q3[inside], spline(s.time_s[inside]), atol=1e-12)
    np.testing.assert_allclose(s.dq3[inside], spline(s.time_s[inside], 1), atol=1e-12)
    last = s[~inside]  # the frame at 0.55 s, after the last way-point (0.5 s): held
    assert len(last) == 1
    assert last.q3.iloc[0] == pytest.approx(wp.q3.iloc[-1]) and last.dq3.iloc[0] == 0.0
    assert list(s.frame_index) == list(range(6))
    assert raw_index.trajectories(sequence=SCALE).empty


def test_release_index(release_index: Index) -> None:
    seqs = release_index.sequences()
    assert set(seqs.split) == {"translation", "scale", "rotation", "tasks"}
    assert release_index.sequence_ids(split="rotation") == [
        "Rotation/bottle1", "Rotation/bottle2", "Rotation/mug1"]
    o = release_index.objects(sequence="Tasks/group1/pour")
    assert list(zip(o.object_id, o.instance, o.source_value, strict=True)) == [
        (1, "bottle2", 4), (2, "mug1", 12)]
    m = release_index.mask("Tasks/group1/pour", 0)
    assert m[3, 3] == 1 and m[15, 15] == 2 and m[0, 0] == 0
    m = release_index.mask("Scale/mug1", 2)
    assert set(np.unique(m)) == {0, 1} and (m == 1).sum() == 9 * 10
    f = release_index.frames(sequence="Scale/mug1")
    assert list(f.annotated) == [True, False, True, True]


def test_davis_index(davis_index: Index) -> None:
    s = davis_index.sequences().set_index("sequence_id")
    assert s.loc["bear", "imagesets"].tolist() == ["2016/train", "2017/train"]
    assert s.loc["dogs", "split"] == "val" and s.loc["bear", "split"] == "train"
    assert davis_index.sequence_ids(split="davis-2016:val") == ["cows"]
    assert davis_index.sequence_ids(split="val") == ["cows", "dogs"]
    m = davis_index.mask("dogs", 0)
    assert set(np.unique(m)) == {0, 1, 2, 255}
    assert list(davis_index.objects(sequence="dogs").object_id) == [1, 2]


def test_user_split_file(davis_index: Index, tmp_path: Path) -> None:
    from ivos_bench.index.selection import Selection

    p = tmp_path / "mine.json"
    p.write_text(json.dumps({"format": "ivos-bench-splits", "name": "mine",
                             "splits": {"hard": {"sequence": ["dogs", "cows"]}}}))
    sel = Selection(split=("hard",), splits_files=(str(p),))
    assert davis_index.sequence_ids(sel) == ["cows", "dogs"]
    assert davis_index.sequence_ids(split="hard") == []


def test_open_errors(tmp_path: Path, raw_index: Index) -> None:
    with pytest.raises(IvosError, match="not an ivos-bench index"):
        open_index(tmp_path)
    bad = tmp_path / "bad"
    (bad / "meta").mkdir(parents=True)
    info = json.loads((raw_index.path / "meta/info.json").read_text())
    info["schema_version"] = 99
    (bad / "meta/info.json").write_text(json.dumps(info))
    with pytest.raises(IvosError, match="schema version 99"):
        open_index(bad)
