from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

import numpy as np
import pytest
from ivos_layout_builders import make_davis, make_raw, make_release, poly, via2
from PIL import Image

from ivos_bench.errors import IvosError
from ivos_bench.index.build import build_index
from ivos_bench.index.schema import TABLES, IndexInfo

TASK = "tasks/pouring/robot/s01"


def _files(idx: Path) -> dict[str, bytes]:
    return {p.relative_to(idx).as_posix(): p.read_bytes() for p in sorted(idx.rglob("*"))
            if p.is_file()}


@pytest.mark.parametrize("make", [make_raw, make_release, make_davis])
def test_rebuild_is_byte_identical_and_atomic(tmp_path: Path, make) -> None:  # type: ignore[no-untyped-def]
    root = make(tmp_path / "ds")
    a = build_index(root, tmp_path / "a")
    build_index(root, tmp_path / "b")
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    assert set(_files(tmp_path / "a")) == {f"{t}.parquet" for t in TABLES} | {"meta/info.json"}
    assert IndexInfo.read(tmp_path / "a") == a
    with pytest.raises(IvosError, match="--force"):
        build_index(root, tmp_path / "a")
    build_index(root, tmp_path / "a", force=True)
    assert _files(tmp_path / "a") == _files(tmp_path / "b")


def test_worker_processes_give_the_same_bytes(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    build_index(root, tmp_path / "a", workers=1)
    for n in (2, 3):
        build_index(root, tmp_path / f"w{n}", workers=n)
        assert _files(tmp_path / "a") == _files(tmp_path / f"w{n}")


def test_same_bytes_without_orjson(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ivos_bench.annotations import json_keys

    root = make_raw(tmp_path / "ds")
    build_index(root, tmp_path / "fast", workers=1)
    monkeypatch.setattr(json_keys, "_orjson", None)
    build_index(root, tmp_path / "stdlib", workers=1)
    assert _files(tmp_path / "fast") == _files(tmp_path / "stdlib")


def test_a_worker_reports_a_broken_file_as_one_process_does(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    ann = root / TASK / "annotations.json"
    text = ann.read_text()
    ann.write_text(text[: len(text) // 2])
    messages = []
    for n in (1, 2):
        with pytest.raises(IvosError) as exc:
            build_index(root, tmp_path / f"w{n}", workers=n)
        messages.append(str(exc.value))
    assert messages[0] == messages[1]
    assert messages[0].startswith(f"{ann}:1:") and "JSON syntax error" in messages[0]


def test_fingerprint_changes_with_content_not_location(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    fp0 = build_index(root, tmp_path / "i0").fingerprint
    moved = tmp_path / "moved"
    shutil.copytree(root, moved)
    assert build_index(moved, tmp_path / "i1").fingerprint == fp0
    ann = moved / "teaching/mug/mug1/translation/indoor/annotations.json"
    data = json.loads(ann.read_text())
    first = next(iter(data.values()))
    first["regions"][0]["shape_attributes"]["all_points_x"][0] += 1
    ann.write_text(json.dumps(data))
    fp1 = build_index(moved, tmp_path / "i2").fingerprint
    assert fp1 != fp0
    frame = moved / "teaching/mug/mug1/translation/indoor/frames/000003.jpg"
    frame.write_bytes(frame.read_bytes() + b"\0")  # size changes
    fp2 = build_index(moved, tmp_path / "i3").fingerprint
    assert fp2 != fp1
    wp = moved / TASK / "waypoints.csv"
    wp.write_text(wp.read_text().replace("0.200000,", "0.210000,", 1))
    assert build_index(moved, tmp_path / "i4").fingerprint not in (fp0, fp1, fp2)


def test_fingerprint_covers_mask_files_and_recorded_trajectories(tmp_path: Path) -> None:
    root = make_release(tmp_path / "rel")
    fp0 = build_index(root, tmp_path / "i0").fingerprint
    m = root / "Scale/Masks/mug1/mug1_0002.png"
    arr = np.asarray(Image.open(m)).copy()
    arr[0, 0] = 255
    Image.fromarray(arr).save(m)
    assert build_index(root, tmp_path / "i1").fingerprint != fp0
    raw = make_raw(tmp_path / "raw")
    fp1 = build_index(raw, tmp_path / "i2").fingerprint
    tr = raw / TASK / "trajectory.csv"
    tr.write_text(tr.read_text() + "0.400000," + ",".join(["0.1"] * 7) + "\n")
    assert build_index(raw, tmp_path / "i3").fingerprint != fp1


def test_failed_build_leaves_previous_index(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    build_index(root, tmp_path / "idx")
    before = _files(tmp_path / "idx")
    (root / TASK / "waypoints.csv").write_text("time_s,a1,a2,a3,a4,a5,a6,a7\n0,0,0,0,0,0,0,0\n"
                                               "0,0,0,0,0,0,0,0\n")
    with pytest.raises(IvosError, match="duplicate time stamp") as err:
        build_index(root, tmp_path / "idx", force=True)
    assert "waypoints.csv:3" in str(err.value)
    assert _files(tmp_path / "idx") == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".idx")]


def test_annotation_naming_missing_frame_is_located(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    ann = root / "teaching/mug/mug1/translation/indoor/annotations.json"
    data = json.loads(ann.read_text())
    data.update(via2({"000099.jpg": [poly(1, 1, 5, 5, category="mug", instance="mug1",
                                          role="object")]}))
    ann.write_text(json.dumps(data))
    with pytest.raises(IvosError, match="missing on disk") as err:
        build_index(root, tmp_path / "idx")
    assert str(ann) in str(err.value) and "000099.jpg" in str(err.value)


def test_frame_size_mismatch_is_an_error(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    meta = root / "teaching/mug/mug1/translation/indoor/session.json"
    m = json.loads(meta.read_text())
    m["width"] = 64
    meta.write_text(json.dumps(m))
    with pytest.raises(IvosError, match="32x24 but the sequence is 64x24"):
        build_index(root, tmp_path / "idx")


def test_a_first_frame_that_is_no_image_is_named(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    first = root / "teaching/mug/mug1/translation/indoor/frames/000000.jpg"
    first.write_bytes(b"\xff\xd8 not really a JPEG")
    with pytest.raises(IvosError, match="cannot read the image header") as err:
        build_index(root, tmp_path / "idx")
    assert str(first) in str(err.value)


def test_mask_size_mismatch_and_masks_without_frames(tmp_path: Path) -> None:
    root = make_release(tmp_path / "ds")
    m = root / "Scale/Masks/mug1/mug1_0002.png"
    Image.fromarray(np.zeros((10, 10), np.uint8)).save(m)
    with pytest.raises(IvosError, match="mask is 10x10 but its frame is 32x24") as err:
        build_index(root, tmp_path / "idx")
    assert str(m) in str(err.value)
    root = make_release(tmp_path / "ds2")
    orphan = root / "Scale/Masks/mug1/mug1_0099.png"
    shutil.copy(root / "Scale/Masks/mug1/mug1_0002.png", orphan)
    with pytest.raises(IvosError, match="mask without a frame"):
        build_index(root, tmp_path / "idx2")


def test_warnings_and_strict(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    meta = root / "teaching/mug/mug1/translation/indoor/session.json"
    m = json.loads(meta.read_text())
    m["num_frames"] = 5  # one frame more on disk than stated: a warning
    meta.write_text(json.dumps(m))
    seen: list[str] = []
    build_index(root, tmp_path / "idx", warn=seen.append)
    assert len(seen) == 1 and "num_frames" in seen[0] and str(meta) in seen[0]
    with pytest.raises(IvosError, match="--strict"):
        build_index(root, tmp_path / "idx2", strict=True)
    assert not (tmp_path / "idx2").exists()


def test_warnings_without_a_callback_go_to_logging(tmp_path: Path,
                                                   caplog: pytest.LogCaptureFixture) -> None:
    root = make_raw(tmp_path / "ds")
    meta = root / "teaching/mug/mug1/translation/indoor/session.json"
    meta.write_text(json.dumps({**json.loads(meta.read_text()), "num_frames": 5}))
    with caplog.at_level(logging.WARNING, logger="ivos_bench"):
        build_index(root, tmp_path / "idx")
        records = [(r.name, r.levelno, r.getMessage()) for r in caplog.records]
        caplog.clear()
        build_index(root, tmp_path / "idx", force=True, warn=lambda m: None)
        assert caplog.records == []  # a callback replaces the logger
    assert len(records) == 1 and records[0][:2] == ("ivos_bench.index.build", logging.WARNING)
    assert "num_frames" in records[0][2] and str(meta) in records[0][2]


def test_frames_missing_on_disk(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    (root / "teaching/mug/mug1/translation/indoor/frames/000005.jpg").unlink()
    with pytest.raises(IvosError, match="frames missing on disk: num_frames is 6") as err:
        build_index(root, tmp_path / "idx")
    assert "teaching/mug/mug1/translation/indoor/session.json" in str(err.value)


def test_unknown_layout(tmp_path: Path) -> None:
    (tmp_path / "ds").mkdir()
    with pytest.raises(IvosError, match="unknown layout"):
        build_index(tmp_path / "ds", tmp_path / "idx")
    with pytest.raises(IvosError, match="unknown layout 'coco'"):
        build_index(tmp_path / "ds", tmp_path / "idx", layout="coco")
