"""``build_index(root, out)``: read a dataset in any layout into the unified index.

Per sequence: frame list (sizes from session.json checked against the first and last
frame's header, or read from the first frame's header; images are never decoded), VIA
regions (raw) or mask files (release, DAVIS), objects, robot trajectories; then splits.
Tables are sorted (schema.SORT_KEYS) and written without pandas metadata, with their
provenance (schema version, table name, dataset fingerprint) as Parquet key-value
metadata, so an unchanged dataset gives byte-identical files. Output is atomic (a failed
build leaves the previous index as it was).
"""

from __future__ import annotations

import io
import itertools
import json
import logging
import mmap
import os
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ivos_bench.annotations.schema import merge_attribute_maps
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.index.fingerprint import Fingerprint
from ivos_bench.index.regions import (
    POINT_COLUMNS,
    ParsedRegions,
    parse_regions,
    parse_regions_job,
)
from ivos_bench.index.schema import (
    INFO_PATH,
    SCHEMA_VERSION,
    SORT_KEYS,
    TABLES,
    IndexInfo,
    provenance,
    with_metadata,
    with_provenance,
)
from ivos_bench.index.splits import SplitSet, assign, default_split_sets, primary_split
from ivos_bench.jpeg_header import HEAD_BYTES, jpeg_size
from ivos_bench.layouts import load_layout
from ivos_bench.layouts.base import LoadedDataset, SequenceSource
from ivos_bench.masks import read_region_values
from ivos_bench.parallel import process_map, start_forkserver
from ivos_bench.progress import progress_bar
from ivos_bench.storage import (
    AnyPath,
    StorePath,
    as_path,
    output_dir,
    relative,
    write_bytes,
    write_text,
)
from ivos_bench.version import __version__

_log = logging.getLogger(__name__)

#: The compression of every table's Parquet file.
PARQUET_COMPRESSION = "zstd"


def parquet_options(schema: pa.Schema) -> dict[str, Any]:
    """``pq.ParquetWriter``/``pq.write_table`` options of a table of ``schema``: zstd, and
    float lists (the region points) as BYTE_STREAM_SPLIT instead of a dictionary of their
    values: 19% smaller and a fifth cheaper to write on the ``full`` synthetic world
    (benchmarks/results/index.md)."""
    float_lists = [f.name for f in schema
                   if pa.types.is_list(f.type) and pa.types.is_floating(f.type.value_type)]
    if not float_lists:
        return {"compression": PARQUET_COMPRESSION}
    return {"compression": PARQUET_COMPRESSION,
            "use_dictionary": [f.name for f in schema if f.name not in float_lists],
            "column_encoding": {f"{name}.list.element": "BYTE_STREAM_SPLIT"
                                for name in float_lists}}


#: Point values per coordinate column at which the regions parsed so far become a row group
#: of ``regions.parquet``, encoded while the next files are parsed instead of all at the
#: end (the files of the ``full`` synthetic world: 21 row groups). Fewer values: one.
REGION_ROW_GROUP_VALUES = 1 << 20


class Reporter:
    """Collects warnings; with ``strict`` the first warning is raised as an IvosError.
    Each goes to ``sink`` when one is given, else to the ``ivos_bench.index.build``
    logger at WARNING."""

    def __init__(self, strict: bool, sink: Callable[[str], None] | None) -> None:
        self.strict = strict
        self.sink = sink
        self.warnings: list[str] = []

    def warn(self, message: str) -> None:
        if self.strict:
            raise IvosError(f"{message} (a warning; --strict makes it an error)")
        self.warnings.append(message)
        if self.sink is not None:
            self.sink(message)
        else:
            _log.warning("%s", message)


def _anonymous_map(size: int) -> mmap.mmap:
    """``size`` bytes of private anonymous memory (a shared one could not grow: mremap
    does not extend its backing object, and reading past that is a SIGBUS)."""
    if hasattr(mmap, "MAP_PRIVATE"):
        return mmap.mmap(-1, size, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    return mmap.mmap(-1, size)


class _FlatList:
    """A list<float32> column appended in blocks (each block: its lists' lengths and their
    values, flat). The values go into one anonymous memory map that grows in place
    (mremap, where there is one): the column ends contiguous, as Parquet needs it for the
    same bytes, without a concatenation holding every block and the result at once. Its
    pages not written to are not resident, so growing by doubling costs no memory."""

    def __init__(self) -> None:
        self._map = _anonymous_map(1 << 20)
        self._lengths: list[np.ndarray] = []
        self.n_values = 0

    def extend(self, lengths: np.ndarray, values: np.ndarray) -> None:
        """Append lists of ``lengths`` whose values, concatenated, are ``values``."""
        values = np.ascontiguousarray(values, dtype=np.float32)
        assert int(np.sum(lengths)) == len(values), "lengths do not add up to the values"
        end = (self.n_values + len(values)) * 4
        if end > len(self._map):
            self._grow(max(end, 2 * len(self._map)))
        self._map.seek(self.n_values * 4)
        self._map.write(values.data)
        self._lengths.append(np.asarray(lengths, np.int64))
        self.n_values += len(values)

    def _grow(self, size: int) -> None:
        try:
            self._map.resize(size)
        except (OSError, SystemError, ValueError):  # no mremap (not Linux): a copy
            bigger = _anonymous_map(size)
            bigger.write(memoryview(self._map)[:self.n_values * 4])
            self._map.close()
            self._map = bigger

    def take_arrow(self, type: pa.DataType) -> pa.Array:
        """The column as one ListArray of ``type``, over the map's memory (no copy)."""
        lengths = np.concatenate(self._lengths) if self._lengths else np.zeros(0, np.int64)
        offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32)
        values = np.frombuffer(self._map, np.float32, self.n_values)
        self._lengths = []
        return pa.ListArray.from_arrays(pa.array(offsets), pa.array(values), type=type)


class _RowGroupStream:
    """A Parquet file written one row group at a time into memory, its provenance known
    only at the end (the dataset fingerprint is complete once every file is read). The
    footer then gets the provenance keys and pyarrow's ``ARROW:schema`` of the schema
    with them, so that the file reads as one written whole by ``pq.write_table``."""

    def __init__(self, schema: pa.Schema) -> None:
        self.schema = schema
        self.sink = pa.BufferOutputStream()
        self.writer = pq.ParquetWriter(self.sink, schema, **parquet_options(schema))

    def write(self, table: pa.Table) -> None:
        self.writer.write_table(table, row_group_size=max(1, table.num_rows))

    def close(self, metadata: dict[str, str]) -> bytes:
        import base64

        described = with_metadata(self.schema.empty_table(), metadata).schema
        arrow_schema = base64.b64encode(described.serialize().to_pybytes()).decode("ascii")
        self.writer.add_key_value_metadata({**metadata, "ARROW:schema": arrow_schema})
        self.writer.close()
        return bytes(self.sink.getvalue().to_pybytes())


class _Tables:
    """Column lists per table, appended row by row; or, for a table given whole blocks of
    rows (the regions of a sequence: :meth:`add_block`), Arrow chunks per column and
    :class:`_FlatList` for its float lists."""

    def __init__(self, stream_values: dict[str, int] | None = None) -> None:
        self.cols: dict[str, dict[str, list[Any]]] = {
            name: {f.name: [] for f in schema} for name, schema in TABLES.items()}
        self.chunks: dict[str, dict[str, list[pa.Array]]] = {}
        self.flat: dict[str, dict[str, _FlatList]] = {}
        self.chunk_rows: dict[str, int] = {}
        #: table -> list values per column at which its pending blocks become a row group
        self.stream_values = dict(stream_values or {})
        self.streams: dict[str, _RowGroupStream] = {}
        self.rows_streamed: dict[str, int] = {}

    def add(self, table: str, **row: Any) -> None:
        cols = self.cols[table]
        for name, values in cols.items():
            values.append(row.get(name))

    def extend(self, table: str, n: int, **columns: list[Any] | Any) -> None:
        """Append ``n`` rows of ``table`` column by column (what ``n`` calls of :meth:`add`
        append): each column a list of ``n`` values, or one value for every row; a column
        not given is None."""
        for name, values in self.cols[table].items():
            given = columns.get(name)
            if isinstance(given, list):
                if len(given) != n:
                    raise ValueError(f"{table}.{name}: {len(given)} values for {n} rows")
                values.extend(given)
            else:
                values.extend([given] * n)

    def add_block(self, table: str, n: int, columns: dict[str, list[Any]],
                  lists: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
        """Append ``n`` rows of ``table`` at once, converted to Arrow now (compact: no
        Python object per value is kept): ``columns`` maps each column to a list of ``n``
        values, but ``lists`` each list<float32> column to ``(lengths, flat values)``.
        A table takes rows either by :meth:`add` or by this, not both."""
        assert not any(self.cols[table].values()), f"{table} has rows added one by one"
        chunks = self.chunks.setdefault(table, {f.name: [] for f in TABLES[table]
                                                if f.name not in lists})
        flat = self.flat.setdefault(table, {c: _FlatList() for c in lists})
        for f in TABLES[table]:
            if f.name in lists:
                flat[f.name].extend(*lists[f.name])
            else:
                chunks[f.name].append(pa.array(columns[f.name], type=f.type))
        self.chunk_rows[table] = self.chunk_rows.get(table, 0) + n
        limit = self.stream_values.get(table)
        if limit is not None and max(f.n_values for f in flat.values()) >= limit:
            self._write_row_group(table)

    def _write_row_group(self, table: str) -> None:
        """Encode the pending blocks of ``table`` as one row group of its stream (in key
        order: the caller streams a table only when its blocks come in key order)."""
        rows = self.chunk_rows.get(table, 0)
        stream = self.streams.get(table)
        if stream is None:
            stream = self.streams[table] = _RowGroupStream(TABLES[table])
        stream.write(self.take_arrow(table))
        self.rows_streamed[table] = self.rows_streamed.get(table, 0) + rows

    def parquet_bytes(self, table: str, fingerprint: str) -> bytes:
        """Table ``table`` with its provenance as the bytes of its Parquet file (its rows
        are taken out of here): one row group, or, for a table that was streamed, the row
        groups written so far and the rest as the last one."""
        if table not in self.streams:
            return _parquet_bytes(with_provenance(self.take_arrow(table), table, fingerprint))
        if self.chunk_rows.get(table, 0):
            self._write_row_group(table)
        return self.streams.pop(table).close(provenance(table, fingerprint))

    def count(self, table: str) -> int:
        if table in self.chunk_rows or table in self.rows_streamed:
            return self.chunk_rows.get(table, 0) + self.rows_streamed.get(table, 0)
        return len(self.cols[table]["sequence_id" if table != "splits" else "split"])

    def take_arrow(self, table: str) -> pa.Table:
        """Table ``table`` as Arrow, sorted by its keys; its rows are taken out of here
        (each column freed once converted or concatenated: the region points are the bulk
        of an index's memory, and are then held once, not twice)."""
        schema = TABLES[table]
        arrays = []
        columns = self.cols[table]
        chunks = self.chunks.pop(table, None)
        flat = self.flat.pop(table, {})
        self.chunk_rows.pop(table, None)
        for f in schema:
            if f.name in flat:
                arrays.append(flat.pop(f.name).take_arrow(f.type))
            elif chunks is not None:
                parts = chunks.pop(f.name)
                arrays.append(pa.concat_arrays(parts) if parts else pa.array([], f.type))
                del parts
            else:
                values = columns[f.name]
                columns[f.name] = []
                arrays.append(pa.array(values, type=f.type))
                del values
        t = pa.Table.from_arrays(arrays, schema=schema)
        if not t.num_rows:
            return t
        import pyarrow.compute as pc

        keys = [(k, "ascending") for k in SORT_KEYS[table]]
        order = pc.sort_indices(t.select(list(SORT_KEYS[table])), sort_keys=keys)
        if np.array_equal(order.to_numpy(), np.arange(t.num_rows)):
            return t  # already in key order (the usual case): no copy of the points
        return t.take(order)


def _image_size(path: AnyPath, data: bytes | None = None) -> tuple[int, int]:
    """(width, height) from the image header only (``data``: the file's bytes when read
    already; in a store: one ranged read of the first bytes where the JPEG frame header
    is there, else the whole file)."""
    from PIL import Image, UnidentifiedImageError

    if data is not None:
        source: Any = io.BytesIO(data)
    elif isinstance(path, StorePath):
        try:
            size = jpeg_size(path.read_range(0, HEAD_BYTES))
            if size is not None:
                return size
            source = io.BytesIO(path.read_bytes())
        except OSError as exc:
            raise InputUnreadable(f"cannot read the image header: {exc}", file=path) from exc
    else:
        source = path
    try:
        with Image.open(source) as im:
            return int(im.size[0]), int(im.size[1])
    except (OSError, UnidentifiedImageError) as exc:
        raise InputUnreadable(f"cannot read the image header: {exc}", file=path) from exc


def _read_text_file(path: AnyPath) -> bytes:
    """A small text file's bytes (way-points), read once for the fingerprint and the parser."""
    try:
        return path.read_bytes()
    except OSError as exc:
        raise InputUnreadable(f"cannot read: {exc.strerror or exc}", file=path) from exc


def _read_mask(path: AnyPath, data: bytes) -> tuple[np.ndarray, str]:
    """Pixel values of a mask PNG (its bytes ``data``; palette indices, not colours) and
    the PIL mode."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(io.BytesIO(data)) as im:
            mode = im.mode
            if mode not in ("P", "L", "1", "I", "I;16"):
                raise IvosError(f"mask must be an indexed or grayscale PNG, not mode {mode}",
                                file=path)
            return np.asarray(im), mode
    except (OSError, UnidentifiedImageError) as exc:
        raise InputUnreadable(f"cannot read the mask: {exc}", file=path) from exc


class _Builder:
    def __init__(self, data: LoadedDataset, reporter: Reporter,
                 attribute_map: dict[str, str]) -> None:
        self.data = data
        self.attribute_map = attribute_map
        self.root = data.root
        self.rep = reporter
        # regions are streamed by row groups when their blocks (one per sequence) come in
        # key order, i.e. the sequences in id order; else held and sorted at the end
        ids = [s.sequence_id for s in data.sequences if s.annotation_path is not None]
        in_order = all(a < b for a, b in itertools.pairwise(ids))
        self.t = _Tables({"regions": REGION_ROW_GROUP_VALUES} if in_order else None)
        self.fp = Fingerprint(data.root, data.layout)
        for f in data.meta_files:
            self.fp.file("meta", f, data.file_bytes.get(str(f)))
        if attribute_map:  # the regions' fields depend on it (absent: fingerprints as before)
            self.fp.line("attribute_map", json.dumps(attribute_map, sort_keys=True))
        self.seq_rows: list[dict[str, Any]] = []

    def rel(self, p: AnyPath) -> str:
        return relative(p, self.root)

    def rel_all(self, paths: list[AnyPath]) -> list[str]:
        """:meth:`rel` of each of ``paths`` (local files below the root: by their text,
        without pathlib's per-path parsing; a sequence's frames are thousands of them)."""
        root = self.root
        if isinstance(root, Path):
            head = str(root).rstrip(os.sep) + os.sep
            texts = [str(p) for p in paths]
            if all(isinstance(p, Path) for p in paths) and all(t.startswith(head) for t in texts):
                rel = [t[len(head):] for t in texts]
                return rel if os.sep == "/" else [r.replace(os.sep, "/") for r in rel]
        return [relative(p, root) for p in paths]

    # -- frames -------------------------------------------------------------------------
    def _size(self, s: SequenceSource) -> tuple[int | None, int | None]:
        if not s.frames:
            return s.width, s.height
        first = _image_size(s.frames[0])
        if s.width is None or s.height is None:
            w, h = first
        else:
            w, h = s.width, s.height
        checks = [s.frames[0]] + ([s.frames[-1]] if len(s.frames) > 1 else [])
        for f in checks:
            got = first if f == s.frames[0] else _image_size(f)
            if got != (w, h):
                raise IvosError(f"frame is {got[0]}x{got[1]} but the sequence is {w}x{h} "
                                "(session.json width/height or its first frame)", file=f)
        return w, h

    # -- one sequence -------------------------------------------------------------------
    def sequence(self, s: SequenceSource, parsed: ParsedRegions | None = None) -> None:
        self.fp.line("sequence", s.sequence_id)
        for f in s.meta_files:
            self.fp.file("meta", f, s.file_bytes.get(str(f)))
        names = [p.stem for p in s.frames]
        self.fp.frames([p.name for p in s.frames], s.frame_bytes)
        w, h = self._size(s)
        annotated: set[int] = set()
        mask_source = "none"
        if s.annotation_path is not None:
            if parsed is None:
                parsed = parse_regions(str(s.annotation_path), s.fps, [p.name for p in s.frames],
                                       self.attribute_map)
            annotated = self._regions(s, parsed)
            mask_source = "regions"
        elif s.mask_files:
            annotated = self._masks(s, w, h)
            mask_source = "files"
        has_traj = self._trajectories(s)
        n = len(s.frames)
        self.t.extend("frames", n, sequence_id=s.sequence_id, frame_index=list(range(n)),
                      name=names, file=self.rel_all(s.frames),
                      timestamp_s=[s.start_time_s + i / s.fps for i in range(n)],
                      annotated=[i in annotated for i in range(n)], width=w, height=h,
                      bytes=list(s.frame_bytes))
        row = dict(sequence_id=s.sequence_id, setting=s.setting, category=s.category,
                   instance=s.instance, transformation=s.transformation,
                   illumination=s.illumination, task=s.task, actor=s.actor, session=s.session,
                   group=s.group, split=s.extra.get("split"), imagesets=list(s.imagesets),
                   num_frames=len(s.frames), num_annotated=len(annotated), width=w, height=h,
                   fps=s.fps, start_time_s=s.start_time_s,
                   annotation_file=(None if s.annotation_path is None
                                    else self.rel(s.annotation_path)),
                   mask_source=mask_source, has_trajectory=has_traj)
        self.seq_rows.append(row)

    def _regions(self, s: SequenceSource, parsed: ParsedRegions) -> set[int]:
        assert s.annotation_path is not None
        self.fp.file("annotation", s.annotation_path, digest=parsed.sha256)
        for w in parsed.warnings:
            self.rep.warn(w)
        n = len(parsed.columns["frame_index"])
        if n:
            lengths = np.diff(parsed.point_offsets)
            self.t.add_block("regions", n, dict(parsed.columns, sequence_id=[s.sequence_id] * n),
                             {c: (lengths, getattr(parsed, c)) for c in POINT_COLUMNS})
        for oid, inst, cat, role, nf in parsed.objects:
            self.t.add("objects", sequence_id=s.sequence_id, object_id=oid, instance=inst,
                       category=cat, role=role, source_value=None, num_frames=nf)
        return set(parsed.annotated)

    def _masks(self, s: SequenceSource, w: int | None, h: int | None) -> set[int]:
        values: dict[int, set[int]] = {}  # pixel value -> frames
        # DAVIS 2016 masks are grayscale 0/255, not palette: then 255 is the one object
        grey_binary = True
        for fi, m in sorted(s.mask_files.items()):
            data = m.read_bytes()
            self.fp.file("mask", m, data)
            if s.mask_kind == "binary":
                mw, mh = _image_size(m, data)
                present = [255]
            elif s.mask_kind == "fbms":  # region codes: grey values or packed RGB
                codes = read_region_values(m)
                mh, mw = codes.shape
                present = [int(v) for v in np.unique(codes)]
            else:
                arr, mode = _read_mask(m, data)
                mh, mw = arr.shape[:2]
                present = [int(v) for v in np.unique(arr) if v != 0]
                grey_binary &= mode != "P" and set(present) <= {255}
            if (mw, mh) != (w, h):
                raise IvosError(f"mask is {mw}x{mh} but its frame is {w}x{h}", file=m,
                                frame=s.frames[fi].name)
            for v in present:
                values.setdefault(v, set()).add(fi)
            self.t.add("masks", sequence_id=s.sequence_id, frame_index=fi,
                       name=s.frames[fi].stem, file=self.rel(m), kind=s.mask_kind,
                       width=mw, height=mh)
        kind = s.mask_kind or "palette"
        if kind == "palette" and grey_binary:
            kind = "binary"
            col = self.t.cols["masks"]
            for i in range(len(col["kind"]) - len(s.mask_files), len(col["kind"])):
                col["kind"][i] = "binary"
        self._mask_objects(s, kind, values)
        return set(s.mask_files)

    def _mask_objects(self, s: SequenceSource, kind: str, values: dict[int, set[int]]) -> None:
        def add(oid: int, inst: str | None, cat: str | None, role: str | None, src: int,
                frames: set[int]) -> None:
            self.t.add("objects", sequence_id=s.sequence_id, object_id=oid, instance=inst,
                       category=cat, role=role, source_value=src, num_frames=len(frames))

        if kind == "fbms":
            self._fbms_objects(s, values, add)
        elif kind == "binary":
            frames = set().union(*values.values()) if values else set()
            add(1, s.instance, s.category, "object", 255, frames)
        elif kind == "semantic":
            for oid, v in enumerate(sorted(values), start=1):
                cat, inst = self.data.semantic_ids.get(v, (None, None))
                if cat is None:
                    self.rep.warn(f"{s.folder}: semantic id {v} is in no documented range "
                                  "(bottle 3-6, bowl 7-11, mug 12-18)")
                elif inst is None:
                    self.rep.warn(f"{s.folder}: semantic id {v} ({cat}) has no instance "
                                  "folder in Translation/Scale/Rotation")
                add(oid, inst, cat, "object" if cat else None, v, values[v])
        else:
            for v in sorted(values):
                if v == 255:
                    continue  # void
                add(v, None, None, "object", v, values[v])

    def _fbms_objects(self, s: SequenceSource, values: dict[int, set[int]],
                      add: Callable[[int, str | None, str | None, str | None, int, set[int]],
                                    None]) -> None:
        """Region k >= 1 of the Def.dat is object k (region 0 is the background); codes in
        the images that are no region are read as background, with a warning."""
        regions: list[int] = s.extra.get("fbms_regions", [])
        for oid, code in enumerate(regions[1:], start=1):
            add(oid, None, None, "object", code, values.get(code, set()))
        unknown = sorted(set(values) - set(regions))
        if unknown:
            frames = sorted(set().union(*(values[v] for v in unknown)))
            more = f" and {len(unknown) - 8} more" if len(unknown) > 8 else ""
            names = [s.frames[i].name for i in frames[:8]]
            self.rep.warn(f"{s.extra.get('def_file') or s.folder}: ground-truth codes "
                          f"{unknown[:8]}{more} (in {len(frames)} frames, {names}) are no "
                          "region of the Def.dat: read as background")

    def _trajectories(self, s: SequenceSource) -> bool:
        if s.waypoints_path is None and s.trajectory_path is None:
            if s.setting == "task" and s.actor == "robot":
                self.rep.warn(f"{s.folder}: robot task without waypoints.csv")
            return False
        from ivos_bench.trajectory import fit_spline, read_waypoints, sample  # scipy: when needed
        limits_file = s.meta_files[0] if s.meta_files else None
        if s.waypoints_path is not None:
            data = _read_text_file(s.waypoints_path)
            self.fp.file("waypoints", s.waypoints_path, data)
            wp = read_waypoints(s.waypoints_path, s.joint_limits, limits_file=limits_file,
                                data=data)
            self._traj_rows(s, "waypoint", None, wp.t, wp.lines, wp.q, None, None)
            times = s.start_time_s + np.arange(len(s.frames)) / s.fps
            pos, vel, acc = sample(fit_spline(wp), times)
            self._traj_rows(s, "sample", list(range(len(times))), times, None, pos, vel, acc)
        if s.trajectory_path is not None:
            data = _read_text_file(s.trajectory_path)
            self.fp.file("trajectory", s.trajectory_path, data)
            tr = read_waypoints(s.trajectory_path, s.joint_limits, limits_file=limits_file,
                                data=data)
            self._traj_rows(s, "recorded", None, tr.t, tr.lines, tr.q, None, None)
        return True

    def _traj_rows(self, s: SequenceSource, kind: str, frames: list[int] | None,
                   times: Any, lines: Any, q: Any, dq: Any, ddq: Any) -> None:
        """One trajectories row per time of ``times``: joint angles ``q`` (rows x 7) and,
        for spline samples, velocities ``dq`` and accelerations ``ddq`` (None: missing)."""
        n = len(times)
        cols: dict[str, Any] = {}
        for prefix, values in (("q", q), ("dq", dq), ("ddq", ddq)):
            arr = None if values is None else np.asarray(values, np.float64).reshape(n, 7)
            for j in range(7):
                cols[f"{prefix}{j + 1}"] = None if arr is None else arr[:, j].tolist()
        self.t.extend("trajectories", n, sequence_id=s.sequence_id, kind=kind,
                      row=list(range(n)), frame_index=frames,
                      time_s=[float(t) for t in times],
                      source_line=None if lines is None else list(lines), **cols)

    # -- splits -------------------------------------------------------------------------
    def splits(self, split_sets: list[SplitSet]) -> None:
        for row in self.seq_rows:
            if row["split"] is None:
                row["split"] = primary_split(row, split_sets)
            self.t.add("sequences", **row)
        for set_name, split, sid in assign(self.seq_rows, split_sets):
            self.t.add("splits", split_set=set_name, split=split, sequence_id=sid)


PARALLEL_BYTES = 32 << 20
#: Imported once by the forkserver, so that each worker starts with them loaded.
_PRELOAD = ["ivos_bench.index.regions", "ivos_bench.annotations.via_read"]


def _parsed_regions(seqs: list[SequenceSource], workers: int | None,
                    attribute_map: dict[str, str]
                    ) -> AbstractContextManager[Iterator[ParsedRegions]]:
    """The parsed VIA file of each sequence of ``seqs`` that has one, in order
    (:func:`ivos_bench.parallel.process_map`): in worker processes when worth it (default:
    the CPU count up to 4 when the files total more than :data:`PARALLEL_BYTES`)."""
    import os

    jobs = [(_job_path(s.annotation_path), s.fps, [p.name for p in s.frames], attribute_map)
            for s in seqs if s.annotation_path is not None]
    if any(isinstance(s.annotation_path, StorePath) and s.annotation_path.process_local
           for s in seqs):
        workers = 1  # memory:// files exist in this process only
    if workers is None:
        size = sum(s.annotation_path.stat().st_size for s in seqs
                   if s.annotation_path is not None)
        workers = min(4, os.cpu_count() or 1) if size > PARALLEL_BYTES else 1
    return process_map(parse_regions_job, jobs, workers, _PRELOAD)


def _job_path(path: AnyPath) -> str | AnyPath:
    """What a parsing job names its file by: a local path as text (cheap to send), a store
    path itself (its filesystem, with the storage options, travels with it)."""
    return str(path) if isinstance(path, Path) else path


def build_index(root: str | AnyPath, out: str | AnyPath, *, layout: str | None = None,
                strict: bool = False, force: bool = False,
                split_sets: list[SplitSet] | None = None,
                warn: Callable[[str], None] | None = None,
                progress: bool | None = None, workers: int | None = None,
                attribute_map: dict[str, str] | None = None) -> IndexInfo:
    """Index the dataset at ``root`` into the folder ``out``; return its info.

    ``layout`` overrides detection; ``strict`` turns warnings into errors; ``force``
    replaces an existing ``out``; ``split_sets`` replaces the built-in split files of the
    layout; ``warn`` receives each warning line (default: the ``ivos_bench.index.build``
    logger, at WARNING); ``progress`` shows a bar (default: when
    stderr is a terminal); ``workers`` processes parse the VIA files (default: the CPU
    count, up to 4, when the annotation files total more than 32 MB; else 1). The result
    does not depend on ``workers``. ``attribute_map`` (IVOS field -> VIA region attribute,
    :func:`ivos_bench.annotations.schema.parse_attribute_map`) names the attributes the
    regions' category/instance/role are read from; it wins field by field over a raw
    dataset's ``dataset.json`` ``attribute_map``.
    """
    root_p = as_path(root)
    root_p = root_p.resolve() if isinstance(root_p, Path) else root_p.listed()
    rep = Reporter(strict, warn)
    if workers is not None and workers > 1:  # the workers' start overlaps the folder walk
        start_forkserver(_PRELOAD)
    data = load_layout(root_p, layout)
    for w in data.warnings:
        rep.warn(w)
    amap = merge_attribute_maps(data.attribute_map, attribute_map or {})
    b = _Builder(data, rep, amap)
    with _parsed_regions(data.sequences, workers, amap) as parsed:
        for s in progress_bar(data.sequences, desc="index", unit="seq", show=progress):
            b.sequence(s, None if s.annotation_path is None else next(parsed))
    sets = default_split_sets(data.layout) if split_sets is None else split_sets
    b.splits(sets)
    counts = {name: b.t.count(name) for name in TABLES}
    counts["annotated_frames"] = sum(bool(a) for a in b.t.cols["frames"]["annotated"])
    info = IndexInfo(schema_version=SCHEMA_VERSION, name=data.name, layout=data.layout,
                     root=str(root_p), fingerprint=b.fp.hexdigest(), counts=counts,
                     split_sets=[s.name for s in sets], created_by=f"ivos-bench {__version__}")
    with output_dir(out, force=force, commit=INFO_PATH) as tmp:
        for name in TABLES:
            write_bytes(tmp / f"{name}.parquet", b.t.parquet_bytes(name, info.fingerprint))
        write_text(tmp / INFO_PATH, info.to_json())
    return info


def _parquet_bytes(table: pa.Table) -> bytes:
    """A table as the bytes of one Parquet file (:func:`parquet_options`; written in one
    piece, on a disk or as one object in a store)."""
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **parquet_options(table.schema))
    return bytes(sink.getvalue().to_pybytes())
