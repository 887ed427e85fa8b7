"""Point lists converted in bulk read exactly as value by value: the same coordinates, the
same warnings and the same located errors, whether or not the file lets the bulk path
skip its scan for bools (``via_read._bools_in_arrays``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ivos_bench.annotations import via_read
from ivos_bench.annotations.via_read import _bools_in_arrays, read_via
from ivos_bench.errors import IvosError

_SETTINGS = {"ui": {"image_grid": {"show_region_shape": True, "show_image_policy": "all"}},
             "core": {"buffer_size": 18, "filepath": {}, "default_filepath": ""}}

_json_scalars = st.none() | st.booleans() | st.integers(-10**6, 10**6) | \
    st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=8)
_json_values = st.recursive(_json_scalars, lambda inner: st.lists(inner, max_size=4)
                            | st.dictionaries(st.text(max_size=5), inner, max_size=4),
                            max_leaves=20)


def _has_bool_in_a_list(value: Any) -> bool:
    if isinstance(value, list):
        return any(isinstance(v, bool) or _has_bool_in_a_list(v) for v in value)
    if isinstance(value, dict):
        return any(_has_bool_in_a_list(v) for v in value.values())
    return False


@settings(max_examples=400, deadline=None)
@given(_json_values, st.sampled_from([None, 0, 1, 2]), st.booleans())
def test_a_bool_in_any_json_array_is_never_missed(value: Any, indent: int | None,
                                                  compact: bool) -> None:
    text = json.dumps(value, indent=indent,
                      separators=(",", ":") if compact and indent is None else None)
    if _has_bool_in_a_list(value):
        assert _bools_in_arrays(text)


@pytest.mark.parametrize("text, expected", [
    ('{"a": true, "b": [1, 2]}', False),
    ('{"a": [1,\n\t true]}', True),
    ('{"a": [false]}', True),
    ('{"a": "x, true"}', True),  # inside a string: a false alarm, never a miss
    ('{"untrue": 1, "b": "falsetto"}', False),
    ("", False),
])
def test_bools_in_arrays_cases(text: str, expected: bool) -> None:
    assert _bools_in_arrays(text) is expected


def _project(xs: list[Any], ys: list[Any]) -> dict[str, Any]:
    """A VIA 2 project (its settings hold object-valued bools) with one polygon."""
    region = {"shape_attributes": {"name": "polygon", "all_points_x": xs, "all_points_y": ys},
              "region_attributes": {}}
    return {"_via_settings": _SETTINGS, "_via_attributes": {"region": {}, "file": {}},
            "_via_img_metadata": {"a.jpg1": {"filename": "a.jpg", "size": 1,
                                             "regions": [region], "file_attributes": {}}}}


def _outcome(path: Path) -> tuple[Any, ...]:
    warnings: list[Any] = []
    try:
        project = read_via(path, warnings=warnings)
    except IvosError as exc:
        return ("error", str(exc))
    return ("ok", [r.shape.points.tobytes() for r in project.regions],
            [w.message for w in warnings])


_coordinate: st.SearchStrategy[Any] = (
    st.integers(-10**20, 10**20) | st.floats(allow_nan=False, allow_infinity=False)
    | st.sampled_from([True, False, None, "12", " 3.5 ", "x", [1], {}, 10**400, -0.0]))


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(_coordinate, min_size=1, max_size=6), st.data())
def test_bulk_points_read_as_value_by_value(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            xs: list[Any], data: st.DataObject) -> None:
    ys = data.draw(st.lists(_coordinate, min_size=len(xs), max_size=len(xs)))
    path = tmp_path / "a.json"
    path.write_text(json.dumps(_project(xs, ys)))
    fast = _outcome(path)
    with monkeypatch.context() as m:  # always scan for bools, as before the bulk path
        m.setattr(via_read, "_bools_in_arrays", lambda text: True)
        scanned = _outcome(path)
    with monkeypatch.context() as m:  # never the bulk path: value by value
        m.setattr(via_read, "_bulk", lambda ctx, first, second=None: None)
        by_value = _outcome(path)
    assert fast == scanned == by_value


def test_a_bool_point_is_refused_where_bools_are_also_settings(tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    path.write_text(json.dumps(_project([1, 2, True], [4, 5, 6])))
    with pytest.raises(IvosError, match=r"frame a\.jpg, region 0: polygon all_points_x must "
                                        r"be a number, got true"):
        read_via(path)


def test_plain_points_skip_the_bool_scan(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                         ) -> None:
    """A file whose only bools are object values converts its points without the scan
    for bools (its types are never looked at)."""
    path = tmp_path / "a.json"
    path.write_text(json.dumps(_project([1, 2.5, 3], [4, 5, 6.25])))
    scans: list[int] = []

    class Counting(frozenset[type]):
        def issuperset(self, other: Any) -> bool:
            scans.append(1)
            return super().issuperset(other)

    monkeypatch.setattr(via_read, "_PLAIN_NUMBERS", Counting((int, float)))
    region = read_via(path).regions[0]
    assert region.shape.points.tolist() == [[1, 4], [2.5, 5], [3, 6.25]]
    assert scans == []
