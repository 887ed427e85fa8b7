"""``regions.parquet`` streamed by row groups while the VIA files are parsed reads as the
table written whole: the same rows, schema and provenance, the same bytes whatever the
number of workers; sequences not in id order are held and sorted instead."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest
from ivos_layout_builders import make_davis, make_raw

from ivos_bench.errors import IvosError
from ivos_bench.index import build
from ivos_bench.index.api import open_index
from ivos_bench.index.build import build_index
from ivos_bench.index.schema import PROVENANCE_KEYS, TABLES, IndexInfo


def _files(idx: Path) -> dict[str, bytes]:
    return {p.relative_to(idx).as_posix(): p.read_bytes() for p in sorted(idx.rglob("*"))
            if p.is_file()}


@pytest.fixture(scope="module")
def raw(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_raw(tmp_path_factory.mktemp("stream") / "ds")


def test_streamed_regions_read_as_the_table_written_whole(
        raw: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    whole = tmp_path / "whole"
    build_index(raw, whole)
    monkeypatch.setattr(build, "REGION_ROW_GROUP_VALUES", 1)  # a row group per sequence
    streamed = tmp_path / "streamed"
    build_index(raw, streamed)

    a, b = pq.ParquetFile(whole / "regions.parquet"), pq.ParquetFile(streamed / "regions.parquet")
    assert a.metadata.num_row_groups == 1
    assert b.metadata.num_row_groups == 6  # the 6 annotated sequences of make_raw
    # rows, schema and its metadata (the provenance) as the table written whole
    assert b.read().equals(a.read(), check_metadata=True)
    assert pq.read_schema(streamed / "regions.parquet").metadata == \
        pq.read_schema(whole / "regions.parquet").metadata
    fingerprint = IndexInfo.read(streamed).fingerprint
    footer = b.metadata.metadata
    assert footer[PROVENANCE_KEYS["fingerprint"].encode()] == fingerprint.encode()
    assert footer[PROVENANCE_KEYS["table"].encode()] == b"regions"
    # every other file has the same bytes; the index reads the same regions and masks
    others = {k: v for k, v in _files(whole).items() if k != "regions.parquet"}
    assert others == {k: v for k, v in _files(streamed).items() if k != "regions.parquet"}
    ia, ib = open_index(whole), open_index(streamed)
    assert ib.regions().equals(ia.regions())
    frames = ia.frames()
    for seq, fi in zip(frames["sequence_id"], frames["frame_index"], strict=True):
        if ia.frames(sequence=seq).set_index("frame_index").loc[fi, "annotated"]:
            assert (ib.mask(seq, fi) == ia.mask(seq, fi)).all()


def test_streamed_regions_have_the_same_bytes_with_workers(
        raw: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(build, "REGION_ROW_GROUP_VALUES", 50)
    build_index(raw, tmp_path / "one", workers=1)
    build_index(raw, tmp_path / "two", workers=2)
    build_index(raw, tmp_path / "again", workers=1)
    assert pq.ParquetFile(tmp_path / "one" / "regions.parquet").metadata.num_row_groups > 1
    assert _files(tmp_path / "one") == _files(tmp_path / "two") == _files(tmp_path / "again")


def test_sequences_out_of_id_order_are_held_and_sorted(
        raw: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    build_index(raw, tmp_path / "ordered")
    real = build.load_layout

    def reversed_layout(root: Any, layout: Any) -> Any:
        data = real(root, layout)
        return dataclasses.replace(data, sequences=list(reversed(data.sequences)))

    monkeypatch.setattr(build, "REGION_ROW_GROUP_VALUES", 1)
    monkeypatch.setattr(build, "load_layout", reversed_layout)
    build_index(raw, tmp_path / "reversed")
    got = pq.ParquetFile(tmp_path / "reversed" / "regions.parquet")
    assert got.metadata.num_row_groups == 1  # not streamed: one sorted row group
    for name in TABLES:  # the same rows in the same order (only the fingerprint differs)
        want = pq.read_table(tmp_path / "ordered" / f"{name}.parquet")
        assert pq.read_table(tmp_path / "reversed" / f"{name}.parquet").equals(want), name


def test_a_streamed_table_of_another_index_is_refused(
        raw: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(build, "REGION_ROW_GROUP_VALUES", 1)
    build_index(raw, tmp_path / "raw")
    davis = tmp_path / "davis"
    build_index(make_davis(tmp_path / "davis-ds"), davis)
    shutil.copyfile(tmp_path / "raw" / "regions.parquet", davis / "regions.parquet")
    with pytest.raises(IvosError, match=r"regions\.parquet.*fingerprint"):
        open_index(davis)


def test_region_points_are_byte_stream_split_in_both_paths(
        raw: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The point columns are written without a dictionary, as BYTE_STREAM_SPLIT (smaller
    and cheaper than a dictionary of float values), whole or streamed; every other
    column keeps its dictionary."""
    build_index(raw, tmp_path / "whole")
    monkeypatch.setattr(build, "REGION_ROW_GROUP_VALUES", 1)
    build_index(raw, tmp_path / "streamed")
    for idx in ("whole", "streamed"):
        meta = pq.ParquetFile(tmp_path / idx / "regions.parquet").metadata
        for g in range(meta.num_row_groups):
            group = meta.row_group(g)
            for c in range(group.num_columns):
                col = group.column(c)
                if col.path_in_schema.startswith("points_"):
                    assert "BYTE_STREAM_SPLIT" in col.encodings, col.path_in_schema
                    assert not col.has_dictionary_page, col.path_in_schema
                else:
                    assert col.has_dictionary_page, col.path_in_schema


def test_parquet_options_name_only_float_list_columns() -> None:
    opts = build.parquet_options(TABLES["regions"])
    assert opts["column_encoding"] == {"points_x.list.element": "BYTE_STREAM_SPLIT",
                                       "points_y.list.element": "BYTE_STREAM_SPLIT"}
    assert "points_x" not in opts["use_dictionary"] and "sequence_id" in opts["use_dictionary"]
    assert build.parquet_options(TABLES["sequences"]) == {"compression": "zstd"}
