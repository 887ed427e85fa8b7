"""VIA's own quirks are read, each with a warning (code ``via-quirk``); anything else
malformed stays a located error. One minimal file per quirk."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ivos_bench.annotations import ReadIssue, ShapeKind, check_via_file, read_via
from ivos_bench.annotations.model import base_name
from ivos_bench.errors import IvosError
from tests.cli_main import run_main

CSV_HEAD = ("filename,file_size,file_attributes,region_count,region_id,"
            "region_shape_attributes,region_attributes\n")
RECT_CELL = '"{""name"":""rect"",""x"":1,""y"":2,""width"":3,""height"":4}"'
RECT_CELL2 = '"{""name"":""rect"",""x"":5,""y"":2,""width"":3,""height"":4}"'


def _read(path: Path) -> tuple[list, list[ReadIssue]]:
    warnings: list[ReadIssue] = []
    project = read_via(path, warnings=warnings)
    assert all(w.severity == "warning" and w.code == "via-quirk" for w in warnings)
    return project.regions, warnings


def test_undefined_in_csv_attributes_keeps_the_shape(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text(CSV_HEAD + f'a.jpg,10,"{{}}",2,0,{RECT_CELL},'
                 '"{""role"":""object"",""category"":undefined}"\n'
                 f'a.jpg,10,undefined,2,1,{RECT_CELL2},undefined\n')
    regions, warnings = _read(p)
    assert [(r.index, r.shape.kind, r.role, r.category) for r in regions] == [
        (0, ShapeKind.RECT, "object", None), (1, ShapeKind.RECT, None, None)]
    assert regions[0].attributes == {"role": "object"}
    assert [(w.frame, w.region, w.line) for w in warnings] == [("a.jpg", 0, 2), ("a.jpg", 1, 3)]
    assert "'category' is undefined" in warnings[0].message
    # validate: warnings only -> exit status 0 with --schema none
    problems = check_via_file(p, schema="none")
    assert {(q.severity, q.code) for q in problems} == {("warning", "via-quirk")}


def test_undefined_in_a_shape_or_broken_attribute_json_stays_an_error(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text(CSV_HEAD + 'a.jpg,10,"{}",1,0,"{""name"":""rect"",""x"":undefined}","{}"\n')
    with pytest.raises(IvosError, match=r"a\.csv:2, frame a\.jpg: region_shape_attributes is "
                       "not valid JSON"):
        read_via(p)
    p.write_text(CSV_HEAD + f'a.jpg,10,"{{}}",1,0,{RECT_CELL},"{{""role"":undefined,}}"\n')
    with pytest.raises(IvosError, match=r"a\.csv:2, frame a\.jpg, region 0: region_attributes "
                       "is not valid JSON"):
        read_via(p)


def test_nan_attribute_value_is_taken_as_missing(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text(CSV_HEAD + f'a.jpg,10,"{{}}",1,0,{RECT_CELL},"{{""role"":NaN,""x"":""1""}}"\n')
    regions, warnings = _read(p)
    assert regions[0].attributes == {"x": "1"} and regions[0].role is None
    assert len(warnings) == 1 and "'role' is NaN" in warnings[0].message
    # NaN in a shape stays an error
    p.write_text(CSV_HEAD + 'a.jpg,10,"{}",1,0,"{""name"":""circle"",""cx"":NaN,""cy"":1,'
                 '""r"":2}","{}"\n')
    with pytest.raises(IvosError, match="circle cx is not finite"):
        read_via(p)


def _export(entries: dict) -> str:
    return json.dumps(entries)


def test_numbers_as_strings_warn_once_per_file(tmp_path: Path) -> None:
    rect = {"name": "rect", "x": "1", "y": "2", "width": "3", "height": 4}
    p = tmp_path / "a.json"
    p.write_text(_export({f"{n}.jpg": {"filename": f"{n}.jpg", "size": "12", "regions": [
        {"shape_attributes": rect, "region_attributes": {}}]} for n in "ab"}))
    regions, warnings = _read(p)
    assert [r.shape.params for r in regions] == [{"x": 1.0, "y": 2.0, "width": 3.0,
                                                  "height": 4.0}] * 2
    assert read_via(p).files[0].size == 12
    msgs = sorted(w.message for w in warnings)
    assert len(msgs) == 2
    assert msgs[0].startswith("file size written as a string") and "(2 times" in msgs[0]
    assert msgs[1].startswith("numbers written as strings") and "(6 times" in msgs[1]
    assert [(w.frame, w.region) for w in warnings if "numbers" in w.message] == [("a.jpg", 0)]
    rect["x"] = "one"
    p.write_text(_export({"a.jpg": {"filename": "a.jpg", "regions": [
        {"shape_attributes": rect}]}}))
    with pytest.raises(IvosError, match=r"frame a\.jpg, region 0: rect x must be a number"):
        read_via(p)


def test_via3_shape_id_as_string(tmp_path: Path) -> None:
    p = tmp_path / "v3.json"
    p.write_text(json.dumps({"file": {"1": {"fid": "1", "fname": "a.jpg", "type": 2}},
                             "view": {"1": {"fid_list": ["1"]}}, "attribute": {},
                             "metadata": {"1_a": {"vid": "1", "z": [],
                                                  "xy": ["2", 1, 2, 3, 4], "av": {}}}}))
    regions, warnings = _read(p)
    assert regions[0].shape.kind == ShapeKind.RECT and len(warnings) == 1


def test_empty_regions_as_object_or_list(tmp_path: Path) -> None:
    closed = {"name": "polygon", "all_points_x": [0, 4, 4, 0], "all_points_y": [0, 0, 4, 0]}
    p = tmp_path / "a.json"
    p.write_text(_export({
        "a.jpg": {"filename": "a.jpg", "size": -1, "regions": {}},
        "b.jpg": {"filename": "b.jpg", "size": -1, "regions": [
            {}, {"shape_attributes": {}, "region_attributes": {}}, [],
            {"shape_attributes": closed, "region_attributes": {}}]}}))
    project = read_via(p)
    # {} on a.jpg does not make this a VIA 1 file: the repeated vertex is kept (VIA 2)
    assert project.version == 2 and len(project.regions[0].shape.points) == 4
    assert project.regions[0].index == 3  # empty regions keep their positions
    assert [f.size for f in project.files] == [None, None]  # -1: unknown, without a word
    _, warnings = _read(p)
    assert [(w.frame, w.region) for w in warnings] == [("b.jpg", 0), ("b.jpg", 1),
                                                       ("b.jpg", 2), ("a.jpg", None)]
    # CSV: a region row whose shape is {}
    c = tmp_path / "a.csv"
    c.write_text(CSV_HEAD + 'a.jpg,-1,"{}",2,0,"{}","{}"\n'
                 + f'a.jpg,-1,"{{}}",2,1,{RECT_CELL},"{{}}"\n' + 'b.jpg,-1,"{}",0,0,"{}","{}"\n')
    regions, warnings = _read(c)
    assert [r.index for r in regions] == [1]
    assert [(w.frame, w.region, w.line) for w in warnings] == [("a.jpg", 0, 2)]


def test_via1_fileref_objects(tmp_path: Path) -> None:
    p = tmp_path / "a.json"
    p.write_text(_export({"a.jpg1": {"fileref": {}, "size": 1, "filename": "a.jpg",
                                     "base64_img_data": "", "file_attributes": {},
                                     "regions": {"0": {"shape_attributes": {
                                         "name": "point", "cx": 1, "cy": 2},
                                         "region_attributes": {}}}}}))
    regions, warnings = _read(p)
    assert read_via(p).version == 1 and regions[0].shape.kind == ShapeKind.POINT
    assert len(warnings) == 1 and "'fileref' is an object" in warnings[0].message


def test_url_and_file_names_match_frames_by_base_name(tmp_path: Path) -> None:
    names = ["https://example.org/data/000000.jpg?raw=1", "file:///home/u/my%20frame.jpg"]
    assert [base_name(n) for n in names] == ["000000.jpg", "my frame.jpg"]
    assert base_name("C:\\data\\a.jpg") == "a.jpg" and base_name("a/b.jpg") == "b.jpg"
    p = tmp_path / "a.json"
    p.write_text(_export({n: {"filename": n, "size": -1, "regions": [{"shape_attributes": {
        "name": "rect", "x": 1, "y": 1, "width": 2, "height": 2}}]} for n in names}))
    regions, warnings = _read(p)
    assert [r.file for r in regions] == names  # kept verbatim
    assert len(warnings) == 1 and "are URLs" in warnings[0].message
    problems = check_via_file(p, frames=["000000.jpg", "my frame.jpg"], schema="none")
    assert [q.code for q in problems] == ["via-quirk"]

    from ivos_bench.index.regions import parse_regions

    parsed = parse_regions(str(p), 30.0, ["000000.jpg", "my frame.jpg"])
    assert parsed.columns["frame_index"] == [0, 1]
    assert any("are URLs" in w for w in parsed.warnings)


def test_validate_cli_exits_0_on_quirk_warnings(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "a.csv"
    p.write_text(CSV_HEAD + f'a.jpg,10,"{{}}",1,0,{RECT_CELL},"{{""role"":undefined}}"\n')
    code, out, _ = run_main(["validate", str(p), "--schema", "none"], capsys)
    assert code == 0
    assert f"warning {p}:2, frame a.jpg, region 0: region_attributes: attribute 'role' is " \
           "undefined" in out
    code, _, _ = run_main(["validate", str(p), "--schema", "none", "--strict"], capsys)
    assert code == 1
