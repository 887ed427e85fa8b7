from __future__ import annotations

import json
from pathlib import Path

import pytest
from ivos_layout_builders import make_raw

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.layouts.raw import find_sessions, is_raw_root, session_problems


def test_find_sessions_lists_sessions_sorted_with_files(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    sessions = find_sessions(root)
    ids = [s.sequence_id for s in sessions]
    assert ids == sorted(ids)
    assert "tasks/pouring/robot/s01" in ids
    assert "teaching/bottle/bottle1/scale/indoor" in ids
    assert len(ids) == 6
    task = next(s for s in sessions if s.kind == "task")
    assert task.waypoints_path == root / "tasks/pouring/robot/s01/waypoints.csv"
    assert task.trajectory_path is not None
    assert [p.name for p in task.frames] == [f"{i:06d}.jpg" for i in range(6)]
    assert task.frame_bytes == [p.stat().st_size for p in task.frames]
    assert task.meta["manipulated"] == "bottle1"
    teach = sessions[-1]
    assert teach.waypoints_path is None and teach.annotation_path is not None
    assert all(not session_problems(s) for s in sessions)


def test_frames_sorted_by_name_not_creation(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    frames = root / "teaching/mug/mug1/translation/indoor/frames"
    (frames / "000010.png").write_bytes((frames / "000000.jpg").read_bytes())
    (frames / "notes.txt").write_text("x")
    s = next(s for s in find_sessions(root) if s.sequence_id.startswith("teaching/mug"))
    assert [p.name for p in s.frames][-1] == "000010.png"
    assert len(s.frames) == 7
    assert any("num_frames" in p for p in session_problems(s))


def test_not_a_raw_dataset(tmp_path: Path) -> None:
    with pytest.raises(InputUnreadable, match=r"dataset\.json"):
        find_sessions(tmp_path)
    (tmp_path / "dataset.json").write_text('{"layout": "other"}')
    assert not is_raw_root(tmp_path)
    with pytest.raises(IvosError, match="ivos-raw"):
        find_sessions(tmp_path)


def test_broken_session_json_is_located(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    bad = root / "teaching/mug/mug1/translation/indoor/session.json"
    bad.write_text('{"kind": "teaching",\n "fps": }')
    with pytest.raises(IvosError) as err:
        find_sessions(root)
    assert str(bad) in str(err.value) and ":2" in str(err.value)


def test_path_metadata_mismatch_is_a_problem(tmp_path: Path) -> None:
    root = make_raw(tmp_path / "ds")
    p = root / "teaching/mug/mug1/translation/indoor/session.json"
    meta = json.loads(p.read_text())
    meta["illumination"] = "daylight"
    p.write_text(json.dumps(meta))
    s = next(s for s in find_sessions(root) if s.sequence_id.startswith("teaching/mug"))
    assert any("illumination" in msg for msg in session_problems(s))
