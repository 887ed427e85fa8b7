"""The unified index's on-disk schema: ``meta/info.json`` and the Parquet tables.

Every table's columns and Arrow types are defined here, once; docs/index-schema.md
documents them column by column. Bump :data:`SCHEMA_VERSION` when a table changes.
Each Parquet file also carries its provenance in its key-value metadata
(:data:`PROVENANCE_KEYS`: schema version, table name, dataset fingerprint), so a table
copied out of its index still says what it is.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

import pyarrow as pa

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath, as_path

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

#: Key-value metadata of every index Parquet file: field -> key. Values are UTF-8 text:
#: the schema version (decimal), the table's name, the dataset fingerprint (sha256 hex
#: of the dataset's files, never of the Parquet bytes). No ivos-bench version: the same
#: inputs under the same schema version give the same bytes.
PROVENANCE_KEYS: dict[str, str] = {
    "schema_version": "ivos_bench.schema_version",
    "table": "ivos_bench.table",
    "fingerprint": "ivos_bench.fingerprint",
}


def provenance(table: str, fingerprint: str) -> dict[str, str]:
    """The provenance metadata of ``table`` of the dataset with ``fingerprint`` (key -> value)."""
    values = {"schema_version": str(SCHEMA_VERSION), "table": table, "fingerprint": fingerprint}
    return {PROVENANCE_KEYS[k]: v for k, v in values.items()}


def with_metadata(data: pa.Table, metadata: dict[str, str]) -> pa.Table:
    """``data`` with ``metadata`` (key -> value, UTF-8) added to its schema metadata, keys
    sorted; other keys (pandas metadata, if any) are kept, the given ones replace earlier
    values of the same keys."""
    meta: dict[bytes, bytes] = dict(data.schema.metadata or {})
    meta.update({k.encode(): v.encode() for k, v in metadata.items()})
    return data.replace_schema_metadata(dict(sorted(meta.items())))


def with_provenance(data: pa.Table, table: str, fingerprint: str) -> pa.Table:
    """``data`` with :func:`provenance` added to its schema metadata (:func:`with_metadata`)."""
    return with_metadata(data, provenance(table, fingerprint))


def check_provenance(path: object, table: str, metadata: dict[bytes, bytes] | None,
                     info: IndexInfo) -> None:
    """IvosError naming ``path`` when the table's provenance metadata disagrees with the
    index's ``info`` (another table, schema version or dataset) or lacks one of the keys.
    A table with none of the keys (an index written before they existed) passes."""
    got = {k.decode("utf-8", "replace"): v.decode("utf-8", "replace")
           for k, v in (metadata or {}).items()}
    if not any(key in got for key in PROVENANCE_KEYS.values()):
        return
    missing = [key for key in PROVENANCE_KEYS.values() if key not in got]
    if missing:
        raise IvosError(f"the Parquet metadata has some ivos_bench keys but not "
                        f"{', '.join(missing)}: rebuild the index with "
                        "`ivos-bench index --force`", file=path)
    want = provenance(table, info.fingerprint)
    want[PROVENANCE_KEYS["schema_version"]] = str(info.schema_version)
    expected_by = {"table": "its file name", "schema_version": INFO_PATH,
                   "fingerprint": INFO_PATH}
    for field_name, key in PROVENANCE_KEYS.items():
        if got[key] != want[key]:
            raise IvosError(f"the Parquet metadata says {field_name} {got[key]!r}, "
                            f"{expected_by[field_name]} says {want[key]!r}: the file belongs to "
                            "another index or table (copy whole index folders, or rebuild "
                            "with `ivos-bench index --force`)", file=path)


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
    def read(cls, index_path: str | AnyPath) -> IndexInfo:
        """Read ``<index>/meta/info.json``; IvosError when missing or of another schema."""
        path = as_path(index_path) / INFO_PATH
        if not path.is_file():
            raise InputUnreadable("not an ivos-bench index (no meta/info.json); build one "
                                  "with `ivos-bench index ROOT -o INDEX`", file=index_path)
        try:
            data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise InputUnreadable(f"cannot read: {exc}", file=path) from exc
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
