"""The unified index's on-disk schema: ``meta/info.json`` and the Parquet tables.

Every table's columns and Arrow types are defined here, once; docs/index-schema.md
documents them column by column. Bump :data:`SCHEMA_VERSION` when a table changes.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import pyarrow as pa

from ivos_bench.errors import InputUnreadable, IvosError

SCHEMA_VERSION = 1
INFO_PATH = "meta/info.json"

_S = pa.string()
_I = pa.int32()
_F = pa.float64()
_JOINTS = range(1, 8)

TABLES: dict[str, pa.Schema] = {
    "sequences": pa.schema([
        ("sequence_id", _S), ("setting", _S), ("category", _S), ("instance", _S),
        ("transformation", _S), ("illumination", _S), ("task", _S), ("actor", _S),
        ("session", _S), ("group", _S), ("split", _S), ("imagesets", pa.list_(_S)),
        ("num_frames", _I), ("num_annotated", _I), ("width", _I), ("height", _I),
        ("fps", _F), ("start_time_s", _F), ("annotation_file", _S), ("mask_source", _S),
        ("has_trajectory", pa.bool_()),
    ]),
    "frames": pa.schema([
        ("sequence_id", _S), ("frame_index", _I), ("name", _S), ("file", _S),
        ("timestamp_s", _F), ("annotated", pa.bool_()), ("width", _I), ("height", _I),
        ("bytes", pa.int64()),
    ]),
    "objects": pa.schema([
        ("sequence_id", _S), ("object_id", _I), ("instance", _S), ("category", _S),
        ("role", _S), ("source_value", _I), ("num_frames", _I),
    ]),
    "regions": pa.schema([
        ("sequence_id", _S), ("frame_index", _I), ("name", _S), ("region_index", _I),
        ("object_id", _I), ("shape_kind", _S), ("points_x", pa.list_(pa.float32())),
        ("points_y", pa.list_(pa.float32())), ("params", _S), ("bbox_x", _F),
        ("bbox_y", _F), ("bbox_w", _F), ("bbox_h", _F), ("area", _F), ("category", _S),
        ("instance", _S), ("role", _S), ("attributes", _S),
    ]),
    "masks": pa.schema([
        ("sequence_id", _S), ("frame_index", _I), ("name", _S), ("file", _S), ("kind", _S),
        ("width", _I), ("height", _I),
    ]),
    "trajectories": pa.schema(
        [("sequence_id", _S), ("kind", _S), ("row", _I), ("frame_index", _I),
         ("time_s", _F), ("source_line", _I)]
        + [(f"q{j}", _F) for j in _JOINTS] + [(f"dq{j}", _F) for j in _JOINTS]
        + [(f"ddq{j}", _F) for j in _JOINTS]),
    "splits": pa.schema([("split_set", _S), ("split", _S), ("sequence_id", _S)]),
}

#: Row order of each table (what the build sorts by), for byte-identical rebuilds.
SORT_KEYS: dict[str, tuple[str, ...]] = {
    "sequences": ("sequence_id",),
    "frames": ("sequence_id", "frame_index"),
    "objects": ("sequence_id", "object_id"),
    "regions": ("sequence_id", "frame_index", "region_index"),
    "masks": ("sequence_id", "frame_index"),
    "trajectories": ("sequence_id", "kind", "row"),
    "splits": ("split_set", "split", "sequence_id"),
}


@dataclass
class IndexInfo:
    """``meta/info.json``: what the index is and what it was built from.

    ``root`` is the dataset folder (absolute, as given at build time); ``fingerprint`` the
    sha256 hex of the dataset's content (docs/index-schema.md); ``counts`` rows per
    table plus ``annotated_frames``; ``split_sets`` the split files applied.
    """

    schema_version: int
    name: str
    layout: str
    root: str
    fingerprint: str
    counts: dict[str, int] = field(default_factory=dict)
    split_sets: list[str] = field(default_factory=list)
    created_by: str = ""

    def to_json(self) -> str:
        """Canonical JSON (sorted keys, 2-space indent, trailing newline)."""
        return json.dumps(asdict(self), indent=2, sort_keys=True) + "\n"

    @classmethod
    def read(cls, index_path: str | Path) -> IndexInfo:
        """Read ``<index>/meta/info.json``; IvosError when missing or of another schema."""
        path = Path(index_path) / INFO_PATH
        if not path.is_file():
            raise InputUnreadable("not an ivos-bench index (no meta/info.json); build one "
                                  "with `ivos-bench index ROOT -o INDEX`", file=index_path)
        try:
            data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        except ValueError as exc:
            raise InputUnreadable(f"not valid JSON: {exc}", file=path) from exc
        version = data.get("schema_version") if isinstance(data, dict) else None
        if version != SCHEMA_VERSION:
            raise IvosError(f"index schema version {version!r}, this ivos-bench reads "
                            f"{SCHEMA_VERSION}: rebuild it with `ivos-bench index --force`",
                            file=path)
        try:
            return cls(**{k: data[k] for k in cls.__dataclass_fields__ if k in data})
        except TypeError as exc:
            raise IvosError(f"malformed info: {exc}", file=path) from exc
