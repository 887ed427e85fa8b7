"""validate walks folders and raw datasets as the layout reads them; documented exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from ivos_layout_builders import make_raw, via2
from PIL import Image

from ivos_bench.cli import main
from ivos_bench.layouts.validate import validate_path

EXAMPLES = Path(__file__).resolve().parents[2] / "annotations" / "examples"
OBJ = {"category": "bottle", "instance": "bottle2", "role": "object"}


def _poly(xs, ys, attrs=OBJ):
    return {"shape_attributes": {"name": "polygon", "all_points_x": xs, "all_points_y": ys},
            "region_attributes": dict(attrs)}


def _run(args: list[str], capsys) -> tuple[int, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    return int(exc.value.code or 0), capsys.readouterr().out

def _frames(folder: Path, n: int, size=(16, 12), skip=()) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        if i not in skip:
            Image.new("RGB", size).save(folder / f"{i:06d}.png")

def test_frames_folder_sizes_outside_missing_frames_and_gaps(tmp_path):
    _frames(tmp_path / "frames", 12)
    tri = ([2, 10, 6], [2, 2, 9])
    regions = {f"{i:06d}.png": [_poly(*tri)] for i in (0, 2, 4, 10)}
    regions["000004.png"] = [_poly([2, 30, 6], [2, 2, 9])]  # reaches past x = 16
    regions["000099.png"] = [_poly(*tri)]
    (tmp_path / "annotations.json").write_text(json.dumps(via2(regions)))
    probs = validate_path(tmp_path)
    got = {(p.severity, p.code, p.frame) for p in probs}
    assert ("warning", "outside-image", "000004.png") in got
    assert ("error", "frame-not-on-disk", "000099.png") in got
    assert ("warning", "annotation-gap", "000004.png") in got  # 4 -> 10 where the step is 2
    assert len(probs) == 3

def _dataset(root: Path) -> Path:
    root.mkdir()
    (root / "dataset.json").write_text(json.dumps({"layout": "ivos-raw", "layout_version": 1,
                                                   "name": "t", "fps": 30.0}))
    s = root / "teaching/bottle/bottle2/scale/indoor"
    _frames(s / "frames", 4, skip=())
    Image.new("RGB", (20, 12)).save(s / "frames" / "000003.png")  # wrong size
    (s / "session.json").write_text(json.dumps({
        "kind": "teaching", "category": "bottle", "instance": "bottle2",
        "transformation": "scale", "illumination": "indoor", "fps": 30.0, "width": 16,
        "height": 12, "num_frames": 5}))
    regions = {"000000.png": [_poly([2, 10, 6], [2, 2, 9]),
                              _poly([3, 9, 6], [3, 3, 8], {"category": "bottle",
                                                           "instance": "bottle3",
                                                           "role": "object"})]}
    (s / "annotations.json").write_text(json.dumps(via2(regions)))
    t = root / "tasks/pouring/human/s01"
    _frames(t / "frames", 2)
    (t / "session.json").write_text(json.dumps({"kind": "task", "task": "pouring",
                                                "actor": "human", "session": "s01",
                                                "width": 16, "height": 12, "num_frames": 2}))
    (t / "annotations.json").write_text('{"000000.png-1": {"filename": "000000.png", ')
    return root

def test_dataset_root_session_checks(tmp_path):
    root = _dataset(tmp_path / "ds")
    probs = validate_path(root)
    got = {(p.severity, p.code) for p in probs}
    assert ("error", "image-size") in got
    assert ("error", "frame-count") in got
    assert ("error", "instance-mismatch") in got
    assert ("error", "unreadable") in got
    size = next(p for p in probs if p.code == "image-size")
    assert size.frame == "000003.png" and "20x12" in size.message

def test_cli_exit_codes_summary_and_json(tmp_path, capsys):
    rc, out = _run(["validate", str(EXAMPLES / "via3_export.csv")], capsys)
    assert rc == 0 and "0 error(s)" in out
    root = _dataset(tmp_path / "ds")
    rc, out = _run(["validate", str(root)], capsys)
    assert rc == 2  # one annotation file is unreadable
    assert "image-size" in out and "severity" in out
    rc, out = _run(["validate", "--json", str(root)], capsys)
    data = json.loads(out)
    assert rc == 2 and data["summary"]["errors"] == sum(
        p["severity"] == "error" for p in data["problems"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(via2({"a.png": [_poly([1, 5, 1], [1, 5, 1])]})))
    rc, out = _run(["validate", str(bad)], capsys)
    assert rc == 1 and "frame a.png, region 0" in out and "Traceback" not in out
    rc, _ = _run(["validate", str(tmp_path / "missing")], capsys)
    assert rc == 2

def test_empty_polygon_on_a_known_size_frame_is_reported_not_crashed(tmp_path):
    _frames(tmp_path, 1)
    (tmp_path / "annotations.json").write_text(json.dumps(via2({"000000.png": [
        _poly([], [])]})))
    (p,) = validate_path(tmp_path)
    assert (p.code, p.frame, p.region) == ("few-vertices", "000000.png", 0)

def test_via_names_with_folders_match_frames_by_base_name(tmp_path):
    _frames(tmp_path / "frames", 3)
    (tmp_path / "annotations.json").write_text(json.dumps(via2({
        "frames/000001.png": [_poly([2, 10, 6], [2, 2, 9])],
        "C:\\\\data\\\\000002.png": [_poly([2, 10, 6], [2, 2, 9])]})))
    assert validate_path(tmp_path) == []


def test_one_session_folder_is_checked_without_its_dataset(tmp_path):
    root = make_raw(tmp_path / "ds")
    folder = root / "teaching/bottle/bottle1/scale/indoor"
    assert [p.code for p in validate_path(folder)] == ["annotation-gap"]  # frames 0 1 2 4
    meta = json.loads((folder / "session.json").read_text())
    (folder / "session.json").write_text(json.dumps({**meta, "illumination": "daylight",
                                                     "num_frames": 5}))
    codes = [p.code for p in validate_path(folder)]
    assert codes == ["frame-count", "annotation-gap"]  # and no path checks
