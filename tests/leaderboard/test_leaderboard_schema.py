"""Entry schema: the shipped entries, the published numbers, and clear refusals."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.leaderboard.schema import (
    entry_from_dict,
    entry_to_dict,
    entry_to_json,
    read_entry,
)
from ivos_bench.leaderboard.store import entry_id, load_entries, save_entry, slug
from ivos_bench.resources import data_dir
from ivos_bench.vocab import SCORE_KEYS

BOARD = data_dir("leaderboard")
SCHEMA = json.loads((BOARD / "schema.json").read_text())


def measured() -> dict[str, Any]:
    return {
        "schema_version": 1, "name": "All foreground", "description": "lower bound",
        "link": "https://example.org/x", "kind": "measured", "protocol": "hri",
        "dataset": {"name": "ivos-synth-small", "fingerprint": "0123456789abcdef"},
        "segmenter": {"spec": "all-foreground", "params": {"p": 1.0}},
        "scores": {"scale": {"mIoU": 12.5, "J-Mean": 12.5, "J-Decay": -3.0}},
        "date": "2026-12-15", "package_version": "0.1.0",
        "source": {"run": "2026-12-15T00:30:00Z baselines.simple:AllForeground"},
    }


def shipped() -> dict[tuple[str, str, str], Any]:
    return {(s.entry.dataset.name, s.entry.protocol, s.entry.name): s.entry
            for s in load_entries(BOARD)}


def test_published_numbers_match_design() -> None:
    e = shipped()
    for name, values in {"Baseline": (14.5, 13.8, 14.7), "MotAdapt-1": (63.8, 49.5, 30.2),
                         "MotAdapt-2": (69.0, 51.5, 40.6)}.items():
        scores = e[("ivos", "hri", name)].scores
        assert tuple(scores[s]["mIoU"] for s in ("scale", "rotation", "tasks")) == values
    davis = e[("davis-2016", "unsupervised", "MotAdapt-2")].scores["val"]
    assert (davis["J-Mean"], davis["F-Mean"]) == (77.2, 77.4)
    assert e[("fbms", "unsupervised", "MotAdapt")].scores["test"]["F"] == 79.0


def test_every_method_row_of_the_paper_is_shipped() -> None:
    e = shipped()
    assert {n for d, _, n in e if d == "ivos"} == {"Baseline", "MotAdapt-1", "MotAdapt-2"}
    assert {n for d, _, n in e if d == "davis-2016"} == {
        "NLC", "SFL", "LMP", "FSeg", "LVO", "ARP", "Baseline", "MotAdapt-1", "MotAdapt-2"}
    assert {n for d, _, n in e if d == "fbms"} == {
        "FST", "CVOS", "CUT", "MPNet-V", "LVO", "Baseline", "MotAdapt"}
    assert e[("davis-2016", "unsupervised", "ARP")].scores["val"]["J-Recall"] == 91.1
    assert e[("fbms", "unsupervised", "LVO")].scores["test"] == {"P": 92.1, "R": 67.4, "F": 77.8}
    published = [x for (d, _, _), x in e.items() if d in ("ivos", "davis-2016", "fbms")]
    assert all(x.kind == "reported" and x.dataset.fingerprint is None for x in published)


def test_shipped_measured_entries_are_the_bundled_segmenters_on_the_synthetic_world() -> None:
    measured = [x for x in shipped().values() if x.kind == "measured"]
    assert {x.name for x in measured} == {"All-foreground", "Motion (DIS flow)", "Baseline",
                                          "MotAdapt-1", "MotAdapt-2"}
    assert {x.dataset.name for x in measured} == {"ivos-synth-small"}
    assert len({x.dataset.fingerprint for x in measured}) == 1
    assert all(x.protocol == "hri" and x.dataset.fingerprint for x in measured)


def test_shipped_files_validate_against_json_schema_and_round_trip() -> None:
    for item in load_entries(BOARD):
        data = json.loads(item.path.read_text())
        jsonschema.validate(data, SCHEMA)
        assert item.path.read_text() == entry_to_json(item.entry), "not in canonical form"
        assert item.id == entry_id(item.entry)
    jsonschema.validate(measured(), SCHEMA)
    entry = entry_from_dict(measured())
    assert entry_from_dict(entry_to_dict(entry)) == entry


MUTATIONS: list[tuple[str, Any, str]] = [
    ("kind", "guessed", "'kind'"),
    ("protocol", "hri2", "'protocol'"),
    ("name", "  ", "'name'"),
    ("link", "javascript:alert(1)", "'link'"),
    ("schema_version", 2, "'schema_version'"),
    ("extra", 1, "'extra': unknown field"),
    ("scores", {}, "'scores'"),
    ("scores", {"scale": {"mIoU": 101.0}}, "'scores.scale.mIoU'"),
    ("scores", {"scale": {"mIoU": "12"}}, "'scores.scale.mIoU'"),
    ("scores", {"scale": {"J-Decay": -101}}, "'scores.scale.J-Decay'"),
    ("scores", {"scale": {"miou": 1.0}}, "'scores.scale.miou': unknown score"),
    ("scores", {"../x": {"mIoU": 1.0}}, "'scores'"),
    ("dataset", {"name": "ivos", "fingerprint": "XYZ"}, "'dataset.fingerprint'"),
    ("dataset", {"name": "ivos", "fingerprint": None}, "'dataset.fingerprint': required"),
    ("dataset", {"name": "a b"}, "'dataset.name'"),
    ("segmenter", None, "'segmenter': required"),
    ("segmenter", {"spec": "x", "params": []}, "'segmenter.params'"),
    ("package_version", None, "'package_version': required"),
    ("date", "15/12/2026", "'date'"),
    ("source", {"url": "x"}, "'source.url'"),
]


@pytest.mark.parametrize(("key", "value", "message"), MUTATIONS)
def test_bad_fields_are_refused_by_both_validators(key: str, value: Any, message: str) -> None:
    data = measured()
    data[key] = value
    with pytest.raises(IvosError, match=rf"bad\.json: field {message}"):
        entry_from_dict(data, "bad.json")
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, SCHEMA)


def test_missing_required_field_and_impossible_date() -> None:
    for key in ("name", "scores", "dataset", "kind", "date"):
        data = measured()
        del data[key]
        with pytest.raises(IvosError, match=f"field '{key}': missing"):
            entry_from_dict(data, "e.json")
    data = measured()
    data["date"] = "2026-02-30"
    with pytest.raises(IvosError, match="not a valid date"):
        entry_from_dict(data, "e.json")


def test_read_entry_errors_name_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "broken.json"
    bad.write_text('{"name": 1,\n  oops}')
    with pytest.raises(InputUnreadable, match=r"broken\.json:2:3: not valid JSON"):
        read_entry(bad)
    dup = tmp_path / "dup.json"
    dup.write_text('{"name": "a", "name": "b"}')
    with pytest.raises(InputUnreadable, match="duplicate key 'name'"):
        read_entry(dup)
    (tmp_path / "board").mkdir()
    wrong = tmp_path / "board" / "wrong.json"
    data = measured()
    data["scores"]["scale"]["mIoU"] = float("nan")
    wrong.write_text(json.dumps(data))
    with pytest.raises(IvosError, match=r"wrong\.json: field 'scores\.scale\.mIoU'"):
        load_entries(tmp_path / "board")


def test_save_refuses_an_existing_entry_unless_replace(tmp_path: Path) -> None:
    entry = entry_from_dict(measured())
    path = save_entry(entry, tmp_path)
    assert path.name == "measured--ivos-synth-small--hri--all-foreground.json"
    with pytest.raises(IvosError, match="already exists"):
        save_entry(entry, tmp_path)
    assert save_entry(entry, tmp_path, replace=True) == path
    assert [s.entry for s in load_entries(tmp_path)] == [entry]


def test_derived_j_and_f() -> None:
    entry = entry_from_dict(measured() | {"scores": {"val": {"J-Mean": 70.0, "F-Mean": 80.0}}})
    assert entry.score("val", "J&F-Mean") == 75.0 and entry.derived("val", "J&F-Mean")
    assert entry.score("val", "mIoU") is None and entry.score("nope", "J-Mean") is None


@given(st.text(max_size=40))
def test_slug_is_filename_safe(text: str) -> None:
    s = slug(text)
    assert s and all(c.isascii() and (c.isalnum() or c == "-") for c in s)
    assert not s.startswith("-") and "--" not in s


@given(st.dictionaries(st.sampled_from(SCORE_KEYS),
                       st.floats(min_value=0, max_value=100, allow_nan=False), min_size=1))
def test_scores_round_trip_through_json(values: dict[str, float]) -> None:
    data = copy.deepcopy(measured())
    data["scores"] = {"scale": values}
    entry = entry_from_dict(json.loads(entry_to_json(entry_from_dict(data))))
    assert entry.scores == {"scale": values}
