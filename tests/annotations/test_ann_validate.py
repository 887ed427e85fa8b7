"""validate finds each kind of annotation problem, located, with the documented exit codes."""

from __future__ import annotations

import json
import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from ivos_bench.annotations import validate_path
from ivos_bench.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "annotations" / "examples"
OBJ = {"category": "bottle", "instance": "bottle2", "role": "object"}


def _poly(xs, ys, attrs=OBJ):
    return {"shape_attributes": {"name": "polygon", "all_points_x": xs, "all_points_y": ys},
            "region_attributes": dict(attrs)}


def _via2(regions_by_file: dict[str, list]) -> dict:
    return {f"{n}-1": {"filename": n, "size": -1, "regions": regs, "file_attributes": {}}
            for n, regs in regions_by_file.items()}


def _codes(problems) -> set[tuple[str, str]]:
    return {(p.severity, p.code) for p in problems}


def _run(args: list[str], capsys) -> tuple[int, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    return int(exc.value.code or 0), capsys.readouterr().out


def test_examples_are_clean():
    for f in EXAMPLES.iterdir():
        assert validate_path(f) == [], f.name


def test_each_region_problem_is_found_with_frame_and_region(tmp_path):
    good = [10, 20, 20, 10], [10, 10, 20, 20]
    regions = {"000000.jpg": [
        _poly(*good),                                                  # 0 fine
        _poly([1, 5, 1], [1, 5, 1]),                                   # 1 < 3 distinct
        _poly([0, 5, 10], [0, 5, 10]),                                 # 2 zero area
        _poly([0, 10, 0, 10], [0, 10, 10, 0]),                         # 3 bow-tie
        _poly(*good),                                                  # 4 duplicate of 0
        _poly([1, 2, 3], [1, 2], OBJ),                                 # 5 malformed
        _poly([30, 40, 35], [30, 30, 40], {"category": "car", "instance": "car1",
                                           "role": "object"}),        # 6 unknown category
        _poly([30, 40, 35], [50, 50, 60], {"category": "mug", "instance": "x",
                                           "role": "boss"}),          # 7 instance + role
        _poly([30, 40, 35], [70, 70, 80], {"role": "distractor"}),     # 8 missing fields
    ]}
    path = tmp_path / "a.json"
    path.write_text(json.dumps(_via2(regions)).replace("[1, 2]", "[1, NaN]", 0))
    probs = validate_path(path)
    where = {(p.code, p.region) for p in probs}
    assert {("few-vertices", 1), ("zero-area", 2), ("self-intersection", 3),
            ("duplicate-region", 4), ("malformed", 5), ("unknown-category", 6),
            ("unknown-instance", 7), ("unknown-role", 7), ("missing-category", 8),
            ("missing-instance", 8)} <= where
    assert not {c for c, r in where if r == 0}
    assert all(p.file == str(path) and p.frame == "000000.jpg" for p in probs)
    assert ("warning", "unknown-category") in _codes(probs)


def test_non_finite_numbers_and_json_syntax_errors(tmp_path):
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(_via2({"a.png": [_poly([0, 5, float("nan")], [0, 0, 5])]})))
    (p,) = validate_path(path)
    assert (p.code, p.frame, p.region) == ("not-finite", "a.png", 0)
    bad = tmp_path / "bad.json"
    bad.write_text('{\n "a": {"filename": "a.png",,}}')
    (p,) = validate_path(bad)
    assert (p.code, p.line, p.column) == ("unreadable", 2, 28)  # the second comma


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
    (tmp_path / "annotations.json").write_text(json.dumps(_via2(regions)))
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
    (s / "annotations.json").write_text(json.dumps(_via2(regions)))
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
    bad.write_text(json.dumps(_via2({"a.png": [_poly([1, 5, 1], [1, 5, 1])]})))
    rc, out = _run(["validate", str(bad)], capsys)
    assert rc == 1 and "frame a.png, region 0" in out and "Traceback" not in out
    rc, _ = _run(["validate", str(tmp_path / "missing")], capsys)
    assert rc == 2


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 2**32 - 1))
def test_validate_never_raises_on_mutated_files(tmp_path, seed):
    rng = random.Random(seed)
    src = rng.choice(sorted(EXAMPLES.iterdir()))
    chars = list(src.read_text())
    for _ in range(rng.randint(1, 6)):
        i = rng.randrange(len(chars))
        if rng.random() < 0.5:
            del chars[i]
        else:
            chars.insert(i, rng.choice('{}[]",:-.0123456789eEnN#\n'))
    path = tmp_path / "m"
    path.write_text("".join(chars))
    problems = validate_path(path)
    assert all(p.severity in ("error", "warning") for p in problems)


def test_empty_polygon_on_a_known_size_frame_is_reported_not_crashed(tmp_path):
    _frames(tmp_path, 1)
    (tmp_path / "annotations.json").write_text(json.dumps(_via2({"000000.png": [
        _poly([], [])]})))
    (p,) = validate_path(tmp_path)
    assert (p.code, p.frame, p.region) == ("few-vertices", "000000.png", 0)


def test_touching_outline_is_a_warning_crossing_an_error(tmp_path):
    pinch = [0, 4, 2, 4, 0, 2], [0, 0, 2, 4, 4, 2]  # two triangles meeting at (2, 2)
    spike = [0, 8, 8, 4, 4.5, 4, 0], [0, 0, 8, 8, 4, 8, 8]  # goes out and back the same way
    path = tmp_path / "t.json"
    path.write_text(json.dumps(_via2({"a.png": [_poly(*pinch), _poly(*spike)]})))
    got = {(p.region, p.severity, p.code) for p in validate_path(path)}
    assert got == {(0, "warning", "self-touching"), (1, "warning", "self-touching")}


def _brute_meet(pts: list[tuple[int, int]]) -> str | None:
    """O(n^2) reference in exact integers: 'cross' if any non-adjacent edges properly
    cross, else 'touch' if any meet, else None."""
    n = len(pts)

    def o(p, q, r):
        v = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        return (v > 0) - (v < 0)

    def on(p, q, r):  # r on segment pq, given collinear
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and \
            min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    found = None
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            a, b, c, d = pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]
            d1, d2, d3, d4 = o(a, b, c), o(a, b, d), o(c, d, a), o(c, d, b)
            if d1 * d2 < 0 and d3 * d4 < 0:
                return "cross"
            if (d1 == 0 and on(a, b, c)) or (d2 == 0 and on(a, b, d)) or \
                    (d3 == 0 and on(c, d, a)) or (d4 == 0 and on(c, d, b)):
                found = "touch"
    return found


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=4, max_size=9))
def test_edge_sweep_matches_brute_force(pts):
    from ivos_bench.annotations.validate import _segments_intersect

    clean = [q for k, q in enumerate(pts) if q != pts[k - 1]]
    if len(clean) < 4:
        return
    hit = _segments_intersect(np.array(clean, dtype=np.float64))
    assert (hit[0] if hit else None) == _brute_meet(clean)


def test_via_names_with_folders_match_frames_by_base_name(tmp_path):
    _frames(tmp_path / "frames", 3)
    (tmp_path / "annotations.json").write_text(json.dumps(_via2({
        "frames/000001.png": [_poly([2, 10, 6], [2, 2, 9])],
        "C:\\\\data\\\\000002.png": [_poly([2, 10, 6], [2, 2, 9])]})))
    assert validate_path(tmp_path) == []
