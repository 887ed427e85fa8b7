"""Duplicate JSON keys are found while parsing and named with both lines: never a region
dropped silently (read_via, validate, index)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench.annotations import check_via_file, read_via
from ivos_bench.annotations.json_keys import find_duplicate_keys, loads_checked
from ivos_bench.errors import IvosError

RECT = '{"shape_attributes": {"name": "rect", "x": 1, "y": 1, "width": 2, "height": 2}}'
DUP_EXPORT = (
    '{"a.jpg1": {"filename": "a.jpg", "size": 1,\n'
    f'  "regions": [{RECT}]}},\n'
    '"b.jpg1": {"filename": "b.jpg", "size": 1, "regions": []},\n'
    f'"a.jpg1": {{"filename": "a.jpg", "size": 1, "regions": [{RECT}]}}}}\n'
)


def test_read_via_names_the_image_key_and_both_lines(tmp_path: Path) -> None:
    p = tmp_path / "dup.json"
    p.write_text(DUP_EXPORT)
    with pytest.raises(IvosError) as exc:
        read_via(p)
    msg = str(exc.value)
    assert msg.startswith(f"{p}:4:1: ")
    assert '"a.jpg1"' in msg and "lines 1 and 4" in msg


def test_validate_reports_each_duplicate_as_a_located_error(tmp_path: Path) -> None:
    p = tmp_path / "dup.json"
    p.write_text(DUP_EXPORT)
    dups = [q for q in check_via_file(p) if q.code == "duplicate-key"]
    assert [(q.severity, q.line, q.column) for q in dups] == [("error", 4, 1)]
    assert "lines 1 and 4" in dups[0].message


def test_duplicate_in_a_nested_object_names_its_path(tmp_path: Path) -> None:
    p = tmp_path / "p.json"
    p.write_text('{"_via_img_metadata": {"a.jpg1": {"filename": "a.jpg", "regions": [\n'
                 '{"shape_attributes": {"name": "rect", "x": 1, "y": 1, "width": 2,\n'
                 '"height": 2, "x": 5}, "region_attributes": {}}]}}}')
    with pytest.raises(IvosError, match=r'"x" in _via_img_metadata > a\.jpg1 > regions > '
                       r'\[0\] > shape_attributes \(lines 2 and 3\)'):
        read_via(p)


def test_via3_duplicate_metadata_id(tmp_path: Path) -> None:
    meta = '"1_a": {"vid": "1", "xy": [2, 1, 1, 2, 2], "z": [], "av": {}}'
    p = tmp_path / "v3.json"
    p.write_text('{"file": {"1": {"fid": "1", "fname": "a.jpg", "type": 2}},\n'
                 '"view": {"1": {"fid_list": ["1"]}},\n'
                 f'"metadata": {{{meta},\n{meta}}}, "attribute": {{}}}}')
    with pytest.raises(IvosError, match=r'"1_a" in metadata \(lines 3 and 4\)'):
        read_via(p)


def test_csv_cell_duplicate_is_located_at_its_row(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text("filename,file_size,file_attributes,region_count,region_id,"
                 "region_shape_attributes,region_attributes\n"
                 'a.jpg,1,"{}",1,0,"{""name"":""rect"",""x"":1,""y"":1,""width"":2,'
                 '""height"":2}","{""role"":""object"",""role"":""human""}"\n')
    with pytest.raises(IvosError, match=r":2: duplicate key \"role\""):
        read_via(p)


def test_no_false_alarm_on_the_examples_and_escaped_keys() -> None:
    text = '{"a": 1, "\\u0062": {"a": 2, "b\\"": [{"a": "x,\\"}"}]}, "b\\\\": 3}'
    assert loads_checked(text) == (json.loads(text), [])
    assert find_duplicate_keys(text) == []
    # "b" and "\u0062" are the same key once decoded
    assert [d.key for d in find_duplicate_keys('{"b": 1, "\\u0062": 2}')] == ["b"]


# ---------------------------------------------------------------- property-based

_keys = st.text(alphabet=st.sampled_from('ab"\\,:{}[] \n\u00e9'), max_size=3)


@st.composite
def _objects(draw: st.DrawFn, depth: int = 0) -> tuple[str, int]:
    """JSON text of an object (pairs written out, so keys may repeat) and how many
    duplicates it holds in all."""
    pairs = draw(st.lists(st.tuples(_keys, st.integers(0, 2)), max_size=5))
    parts, seen, dups = [], set(), 0
    for key, kind in pairs:
        if key in seen:
            dups += 1
        seen.add(key)
        if kind == 2 and depth < 3:
            text, n = draw(_objects(depth + 1))
            dups += n
            value = f"[{text}, 1]" if draw(st.booleans()) else text
        else:
            value = json.dumps(draw(st.one_of(st.integers(), _keys)))
        sep = draw(st.sampled_from([":", " : ", ":\n"]))
        parts.append(f"{json.dumps(key)}{sep}{value}")
    return "{" + ",\n".join(parts) + "}", dups


@settings(max_examples=300, deadline=None)
@given(_objects())
def test_duplicates_are_never_missed_nor_invented(case: tuple[str, int]) -> None:
    text, dups = case
    data, found = loads_checked(text)
    assert data == json.loads(text)
    assert len(found) == dups
    lines = text.split("\n")
    for d in found:
        assert d.first_line < d.line or (d.first_line == d.line)
        assert lines[d.line - 1][d.column - 1:].startswith(json.dumps(d.key))


def test_index_refuses_the_file_with_the_same_location(tmp_path: Path) -> None:
    from ivos_bench.index.regions import parse_regions

    p = tmp_path / "dup.json"
    p.write_text(DUP_EXPORT)
    with pytest.raises(IvosError, match=r'dup\.json:4:1: duplicate key "a\.jpg1"'):
        parse_regions(str(p), 30.0, ["a.jpg", "b.jpg"])
