"""The VIA writer emits each VIA layout exactly as VIA itself does."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from ivos_bench.annotations import Region, Shape, ShapeKind, ViaFile, ViaProject, write_via
from ivos_bench.errors import IvosError


def _project() -> ViaProject:
    tri = Shape(ShapeKind.POLYGON, np.array([[1.0, 2.0], [10.5, 2.0], [5.0, 9.0]]))
    rect = Shape(ShapeKind.RECT, params={"x": 1.0, "y": 2.0, "width": 3.0, "height": 4.0})
    return ViaProject(2, "project", files=[ViaFile("000000.jpg", 1234), ViaFile("000001.jpg")],
                      regions=[Region("000000.jpg", tri, 0, {"category": "bottle",
                                      "instance": "bottle2", "role": "object"}),
                               Region("000000.jpg", rect, 1, {}, category="mug",
                                      role="distractor")])


def test_via1_export_repeats_first_vertex_and_uses_region_dict(tmp_path):
    write_via(_project(), tmp_path / "a.json", version=1)
    data = json.loads((tmp_path / "a.json").read_text())
    entry = data["000000.jpg1234"]
    assert set(entry["regions"]) == {"0", "1"}
    poly = entry["regions"]["0"]["shape_attributes"]
    assert poly["all_points_x"] == [1, 10.5, 5, 1] and poly["all_points_y"] == [2, 2, 9, 2]
    assert entry["regions"]["1"]["region_attributes"] == {"category": "mug", "role": "distractor"}
    assert data["000001.jpg-1"]["size"] == -1


def test_via2_project_has_settings_metadata_and_ivos_attributes(tmp_path):
    write_via(_project(), tmp_path / "p.json", version=2)
    data = json.loads((tmp_path / "p.json").read_text())
    assert {"_via_settings", "_via_img_metadata", "_via_attributes"} <= set(data)
    regions = data["_via_img_metadata"]["000000.jpg1234"]["regions"]
    assert isinstance(regions, list)
    assert regions[0]["shape_attributes"]["all_points_x"] == [1, 10.5, 5]
    attrs = data["_via_attributes"]["region"]
    assert attrs["category"]["type"] == "dropdown" and "yogurt" in attrs["category"]["options"]
    assert attrs["role"]["type"] == "radio"


def test_via2_export_is_the_bare_metadata(tmp_path):
    write_via(_project(), tmp_path / "e.json", version=2, variant="export")
    data = json.loads((tmp_path / "e.json").read_text())
    assert list(data) == ["000000.jpg1234", "000001.jpg-1"]


@pytest.mark.parametrize("version", [1, 2])
def test_via12_csv_cells_are_json_with_doubled_quotes(tmp_path, version):
    write_via(_project(), tmp_path / "a.csv", version=version, fmt="csv")
    text = (tmp_path / "a.csv").read_text()
    assert text.startswith("#filename," if version == 1 else "filename,")
    assert '"{""name"":""rect""' in text
    rows = list(csv.reader(io.StringIO(text)))
    assert len(rows) == 4 and rows[3][3:] == ["0", "0", "{}", "{}"]
    assert json.loads(rows[2][5]) == {"name": "rect", "x": 1, "y": 2, "width": 3, "height": 4}


def test_via3_project_stores_attribute_and_option_ids(tmp_path):
    write_via(_project(), tmp_path / "v3.json", version=3)
    data = json.loads((tmp_path / "v3.json").read_text())
    assert set(data) == {"project", "config", "attribute", "file", "view", "metadata"}
    names = {a["aname"]: aid for aid, a in data["attribute"].items()}
    cat = data["attribute"][names["category"]]
    first = data["metadata"]["1_0"]
    assert first["xy"] == [7, 1, 2, 10.5, 2, 5, 9] and first["z"] == []
    assert cat["options"][first["av"][names["category"]]] == "bottle"
    assert first["av"][names["instance"]] == "bottle2"
    assert [f["fname"] for f in data["file"].values()] == ["000000.jpg", "000001.jpg"]


def test_same_project_same_bytes(tmp_path):
    for version, fmt in [(1, "json"), (2, "json"), (3, "json"), (1, "csv"), (2, "csv"), (3, "csv")]:
        write_via(_project(), tmp_path / "a", version=version, fmt=fmt)
        write_via(_project(), tmp_path / "b", version=version, fmt=fmt)
        assert (tmp_path / "a").read_bytes() == (tmp_path / "b").read_bytes()


def test_non_finite_coordinate_is_refused_and_nothing_written(tmp_path):
    bad = ViaProject(2, "project", regions=[Region("a.jpg", Shape(
        ShapeKind.POLYGON, np.array([[0.0, 0.0], [np.nan, 1.0], [2.0, 2.0]])))])
    with pytest.raises(IvosError):
        write_via(bad, tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()
