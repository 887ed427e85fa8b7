"""Any VIA schema: validate runs the IVOS attribute checks only where a file uses them
(--schema auto|ivos|none), and an attribute map reads other attribute names, from the
command line or dataset.json (the command line wins field by field)."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from ivos_layout_builders import make_raw, poly, via2

from ivos_bench.annotations import check_via_file
from ivos_bench.annotations.schema import merge_attribute_maps, parse_attribute_map
from ivos_bench.errors import IvosError
from ivos_bench.index.build import build_index
from ivos_bench.layouts.validate import validate_path
from tests.cli_main import run_main

EXAMPLES = Path(__file__).resolve().parents[2] / "annotations" / "examples"
MAP = "category=class,instance=object_id,role=kind"


def _plain(tmp_path: Path, **attrs: str) -> Path:
    p = tmp_path / "plain.json"
    p.write_text(json.dumps(via2({"a.jpg": [poly(1, 1, 5, 5, **attrs)],
                                  "b.jpg": [poly(2, 1, 6, 5, **attrs)]})))
    return p


def _codes(problems: list) -> set[str]:
    return {p.code for p in problems}


def test_parse_attribute_map_forms_and_bad_values() -> None:
    assert parse_attribute_map(MAP) == {"category": "class", "instance": "object_id",
                                        "role": "kind"}
    assert parse_attribute_map(" role = kind ,") == {"role": "kind"}
    assert parse_attribute_map({"category": "class"}) == {"category": "class"}
    assert parse_attribute_map(None) == {} and parse_attribute_map("") == {}
    for spec, msg in [("category", "entry 'category' must be FIELD=ATTRIBUTE"),
                      ("colour=c", "unknown IVOS field 'colour'"),
                      ("role=", "field 'role' needs a non-empty attribute name"),
                      ("role=a,role=b", "field 'role' is given twice"),
                      ("category=x,role=x", "fields 'category' and 'role' would both read "
                                            "attribute 'x'"),
                      ("category=role", "fields 'category' and 'role' would both read")]:
        with pytest.raises(IvosError, match=msg):
            parse_attribute_map(spec)
    with pytest.raises(IvosError, match=r'dataset\.json: "attribute_map": must be an object'):
        parse_attribute_map(["x"], what='"attribute_map"', file="dataset.json")  # type: ignore[arg-type]
    with pytest.raises(IvosError, match="needs a non-empty attribute name, not 3"):
        parse_attribute_map({"role": 3}, what='"attribute_map"')
    # the command line wins field by field; a merge that collides is refused
    assert merge_attribute_maps({"category": "class", "role": "kind"}, {"role": "type"}) == {
        "category": "class", "role": "type"}
    with pytest.raises(IvosError, match="would both read attribute 'kind'"):
        merge_attribute_maps({"role": "kind"}, {"category": "kind"})


def test_schema_auto_skips_ivos_checks_on_other_schemas(tmp_path: Path) -> None:
    p = _plain(tmp_path, label="cup")
    assert check_via_file(p) == []  # generic checks only, nothing wrong
    assert check_via_file(p, schema="none") == []
    assert {"missing-role", "missing-category", "missing-instance"} <= _codes(
        check_via_file(p, schema="ivos"))
    # the generic checks still run
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(via2({"a.jpg": [poly(1, 1, 1, 5, label="cup")]})))
    assert _codes(check_via_file(bad)) == {"few-vertices"}
    for f in EXAMPLES.iterdir():  # the IVOS examples: the checks run and pass
        assert check_via_file(f) == [], f.name


def test_schema_auto_runs_where_a_field_is_used_or_declared(tmp_path: Path) -> None:
    p = _plain(tmp_path, role="object")  # uses role -> checks run
    assert _codes(check_via_file(p)) == {"missing-category", "missing-instance"}
    assert check_via_file(p, schema="none") == []
    proj = tmp_path / "proj.json"  # declares category in _via_attributes, uses nothing
    proj.write_text(json.dumps({"_via_settings": {}, "_via_img_metadata": via2(
        {"a.jpg": [poly(1, 1, 5, 5)]}), "_via_attributes": {
        "region": {"category": {"type": "text"}}, "file": {}}}))
    assert "missing-role" in _codes(check_via_file(proj))


def test_attribute_map_reads_other_names(tmp_path: Path) -> None:
    p = _plain(tmp_path, **{"class": "bottle", "object_id": "bottle2", "kind": "object"})
    amap = parse_attribute_map(MAP)
    assert check_via_file(p, attribute_map=amap, schema="ivos") == []
    p2 = _plain(tmp_path, **{"class": "bottle", "kind": "object"})
    problems = check_via_file(p2, attribute_map=amap)
    assert [(q.code, q.frame, q.region) for q in problems] == [
        ("missing-instance", "a.jpg", 0), ("missing-instance", "b.jpg", 0)]
    assert problems[0].message == "region has no 'object_id' (IVOS instance) attribute"


def test_validate_cli_schema_and_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = _plain(tmp_path, **{"class": "bottle", "object_id": "bottle2", "kind": "object"})
    assert run_main(["validate", str(p)], capsys)[0] == 0
    code, out, _ = run_main(["validate", str(p), "--schema", "ivos"], capsys)
    assert code == 1 and "[missing-role]" in out
    assert run_main(["validate", str(p), "--schema", "ivos", "--attribute-map", MAP],
                    capsys)[0] == 0
    code, out, err = run_main(["validate", str(p), "--attribute-map", "colour=x"], capsys)
    assert code == 1 and "--attribute-map: unknown IVOS field 'colour'" in out + err
    assert "Traceback" not in out + err


def _renamed_raw(tmp_path: Path) -> Path:
    """make_raw with every annotation file's IVOS attributes renamed class/object_id/kind."""
    root = make_raw(tmp_path / "raw")
    for f in root.rglob("annotations.json"):
        data = json.loads(f.read_text())
        for e in data.values():
            for r in e["regions"]:
                a = r["region_attributes"]
                r["region_attributes"] = {"class": a["category"], "object_id": a["instance"],
                                          "kind": a["role"]}
        f.write_text(json.dumps(data))
    return root


def _objects(index: Path) -> set[tuple]:
    t = pq.read_table(index / "objects.parquet").to_pylist()
    return {(o["instance"], o["category"], o["role"]) for o in t}


def test_index_reads_through_dataset_json_map_and_cli_wins(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = _renamed_raw(tmp_path)
    plain = build_index(root, tmp_path / "i0", warn=lambda m: None)
    meta = json.loads((root / "dataset.json").read_text())
    meta["attribute_map"] = {"category": "class", "instance": "object_id", "role": "kind"}
    (root / "dataset.json").write_text(json.dumps(meta))
    mapped = build_index(root, tmp_path / "i1")
    assert ("bottle1", "bottle", "object") in _objects(tmp_path / "i1")
    assert ("mug1", "mug", "object") in _objects(tmp_path / "i1")
    assert plain.fingerprint != mapped.fingerprint
    assert validate_path(root) == validate_path(root, attribute_map={"role": "kind"})
    assert not [p for p in validate_path(root) if p.code.startswith("missing-")]
    # the command line wins over dataset.json, field by field
    meta["attribute_map"]["role"] = "nope"
    (root / "dataset.json").write_text(json.dumps(meta))
    build_index(root, tmp_path / "i2", warn=lambda m: None)
    assert {o[2] for o in _objects(tmp_path / "i2")} == {"object"}  # no role: object
    code, _, err = run_main(["index", str(root), "-o", str(tmp_path / "i3"),
                             "--attribute-map", "role=kind"], capsys)
    assert code == 0, err
    assert _objects(tmp_path / "i3") == _objects(tmp_path / "i1")
    # a bad map in dataset.json: a located error, in index and validate
    meta["attribute_map"] = {"role": ""}
    (root / "dataset.json").write_text(json.dumps(meta))
    code, out, err = run_main(["index", str(root), "-o", str(tmp_path / "i4")], capsys)
    assert code == 1 and f"{root / 'dataset.json'}: \"attribute_map\": field 'role'" in err
    assert "Traceback" not in out + err
    (bad,) = validate_path(root)
    assert (bad.code, bad.file) == ("attribute-map", str(root / "dataset.json"))
