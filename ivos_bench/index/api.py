"""The Python API over an index folder: ``open_index(path) -> Index`` (docs/index-schema.md).

Tables are read once and kept in memory. Table getters take the selection keywords of
:mod:`ivos_bench.index.selection` (``split, setting, transformation, illumination,
category, instance, task, actor, sequence``; a str or a list each) and return pandas
DataFrames whose missing values are ``None``.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.index.lookup import Grouped
from ivos_bench.index.schema import TABLES, IndexInfo, check_provenance
from ivos_bench.index.selection import KEYS, Selection, sequence_mask
from ivos_bench.storage import AnyPath, arrow_filesystem, as_path

VOID = 255


def _to_pandas(table: Any) -> pd.DataFrame:
    df: pd.DataFrame = table.to_pandas()
    for col in df.columns:
        s = df[col]
        if s.dtype == object or isinstance(s.dtype, pd.StringDtype):
            obj = s.astype(object)
            df[col] = obj.where(s.notna(), None)
    return df


class Index:
    """An opened index. ``path`` the index folder, ``root`` the dataset folder, ``info``
    its :class:`IndexInfo`."""

    def __init__(self, path: str | AnyPath) -> None:
        self.path: AnyPath = as_path(path)
        self.info = IndexInfo.read(self.path)
        self.root: AnyPath = as_path(self.info.root)
        self._tables: dict[str, pd.DataFrame] = {}
        self._extra_splits: dict[tuple[str, ...], pd.DataFrame] = {}
        self._fast: dict[Any, Any] = {}  # derived per-sequence lookups (see _cached)
        for name in TABLES:
            self._check_table_file(name)

    def _check_table_file(self, name: str) -> None:
        """The table's file exists and its provenance metadata (read from the Parquet
        footer only) matches ``meta/info.json``; tables without it (older indexes) pass."""
        import pyarrow.parquet as pq

        path = self.path / f"{name}.parquet"
        fs, where = arrow_filesystem(path)
        if not path.is_file():
            raise IvosError(f"index is incomplete: {name}.parquet is missing (rebuild "
                            "it with `ivos-bench index --force`)", file=self.path)
        try:
            metadata = pq.read_schema(where, filesystem=fs).metadata
        except (OSError, ValueError) as exc:
            raise InputUnreadable(f"cannot read the table: {exc}", file=path) from exc
        check_provenance(path, name, metadata, self.info)

    # -- tables -------------------------------------------------------------------------
    def table(self, name: str) -> pd.DataFrame:
        """A whole table (cached after the first read)."""
        if name not in TABLES:
            raise IvosError(f"no table {name!r}; tables: {', '.join(TABLES)}")
        if name not in self._tables:
            import pyarrow.parquet as pq

            path = self.path / f"{name}.parquet"
            fs, where = arrow_filesystem(path)
            try:
                t = pq.read_table(where, filesystem=fs)
            except (OSError, ValueError) as exc:
                raise InputUnreadable(f"cannot read the table: {exc}", file=path) from exc
            want = TABLES[name]
            if not t.schema.remove_metadata().equals(want):
                raise IvosError(f"{name} table does not have this ivos-bench's schema "
                                "(rebuild the index with `ivos-bench index --force`)", file=path)
            self._tables[name] = _to_pandas(t)
        return self._tables[name]

    def splits(self, selection: Selection | None = None) -> pd.DataFrame:
        """``split_set, split, sequence_id``: the index's splits plus those of the
        selection's ``splits_files`` (assigned to this index's sequences)."""
        base = self.table("splits")
        files = tuple(selection.splits_files) if selection is not None else ()
        if not files:
            return base
        if files not in self._extra_splits:
            from ivos_bench.index.splits import assign, load_split_paths

            rows: list[dict[str, Any]] = [
                {str(k): v for k, v in r.items()}
                for r in self.table("sequences").to_dict("records")]
            extra = assign(rows, load_split_paths(files))
            add = pd.DataFrame(extra, columns=["split_set", "split", "sequence_id"])
            self._extra_splits[files] = pd.concat([base, add], ignore_index=True)
        return self._extra_splits[files]

    def selection(self, selection: Selection | None = None, **sel: Any) -> Selection:
        """Keyword selection (and/or a Selection) as one Selection."""
        kw = Selection.from_mapping(sel) if sel else Selection()
        return kw if selection is None else selection.merged(kw)

    def sequence_ids(self, selection: Selection | None = None, **sel: Any) -> list[str]:
        """Ids of the selected sequences, sorted."""
        seqs = self.sequences(selection, **sel)
        return [str(s) for s in seqs["sequence_id"]]

    def sequences(self, selection: Selection | None = None, **sel: Any) -> pd.DataFrame:
        """One row per selected sequence (columns: docs/index-schema.md)."""
        s = self.selection(selection, **sel)
        seqs = self.table("sequences")
        if s.is_empty():
            return seqs
        ids = self._exact_ids(s)
        if ids is not None:  # only exact sequence ids: their rows, no scan of the table
            return self._take("sequences", ids)
        return seqs[sequence_mask(seqs, s, self.splits(s))].reset_index(drop=True)

    def _exact_ids(self, s: Selection) -> list[str] | None:
        """The selected sequence ids when ``s`` names exact sequence ids and nothing else
        (the per-sequence calls of evaluate, the harness and the viewer); else None."""
        if not s.sequence or s.splits_files or any(getattr(s, k) for k in KEYS if k != "sequence"):
            return None
        if any(v.endswith("/") for v in s.sequence):
            return None
        return [str(v) for v in s.sequence]

    def _take(self, name: str, ids: list[str]) -> pd.DataFrame:
        """The rows of table ``name`` of sequences ``ids`` that the sequences table has, in
        table order (as a boolean filter on ``sequence_id`` gives them)."""
        known = self._grouped("sequences")
        ids = [i for i in ids if i in known]
        df = self.table(name)
        return df.take(self._grouped(name).positions(ids)).reset_index(drop=True)

    def _rows_of(self, name: str, selection: Selection | None, sel: dict[str, Any]) -> pd.DataFrame:
        s = self.selection(selection, **sel)
        df = self.table(name)
        if s.is_empty():
            return df
        exact = self._exact_ids(s)
        if exact is not None:
            return self._take(name, exact)
        ids = set(self.sequences(s)["sequence_id"])
        return df[df["sequence_id"].isin(ids)].reset_index(drop=True)

    def frames(self, selection: Selection | None = None, **sel: Any) -> pd.DataFrame:
        """One row per frame of the selected sequences."""
        return self._rows_of("frames", selection, sel)

    def objects(self, selection: Selection | None = None, **sel: Any) -> pd.DataFrame:
        """One row per object (label-map value) of the selected sequences."""
        return self._rows_of("objects", selection, sel)

    def regions(self, selection: Selection | None = None, **sel: Any) -> pd.DataFrame:
        """One row per VIA region of the selected sequences."""
        return self._rows_of("regions", selection, sel)

    def masks(self, selection: Selection | None = None, **sel: Any) -> pd.DataFrame:
        """One row per mask file (release, DAVIS) of the selected sequences."""
        return self._rows_of("masks", selection, sel)

    def trajectories(self, selection: Selection | None = None, **sel: Any) -> pd.DataFrame:
        """Robot way-points, spline samples and recorded rows of the selected sequences."""
        return self._rows_of("trajectories", selection, sel)

    # -- frames and masks ----------------------------------------------------------------
    # Per-frame access goes through per-sequence lookups built once per opened index
    # (ivos_bench.index.lookup), never a scan of a whole table per call. They are derived
    # from the tables, so pickling drops them (__getstate__) and they are rebuilt lazily.
    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_fast"] = {}
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.__dict__.setdefault("_fast", {})

    def _cached(self, key: Any, make: Any) -> Any:
        got = self._fast.get(key)
        if got is None:
            got = make()
            self._fast[key] = got  # one assignment: threads racing here build equal values
        return got

    def _grouped(self, name: str) -> Grouped:
        """Rows of table ``name`` per sequence, ordered by frame_index where it has one."""
        key = "frame_index" if name in ("frames", "regions", "masks") else None
        return self._cached(f"grouped.{name}", lambda: Grouped(self.table(name), key))

    def _columns(self, name: str, cols: tuple[str, ...]) -> dict[str, np.ndarray]:
        """Columns of table ``name`` as numpy arrays (object arrays for strings/lists)."""
        def make() -> dict[str, np.ndarray]:
            df = self.table(name)
            return {c: df[c].to_numpy() for c in cols}
        return self._cached(("columns", name, cols), make)

    def _frame_position(self, seq: str, frame: int | str) -> int:
        frames = self._grouped("frames")
        if isinstance(frame, str) and not frame.isdigit():
            names = self._fast.get(("names", seq))
            if names is None:
                col = self._columns("frames", _FRAME_COLUMNS)["name"]
                names = {col[i]: int(i) for i in frames.rows(seq)}  # last one wins, as before
                self._fast[("names", seq)] = names
            pos = names.get(frame)
        else:
            pos = frames.last(seq, int(frame))
        if pos is None:
            n = frames.count(seq)
            if not n:
                raise IvosError(f"sequence {seq!r} is not in the index", file=self.path)
            raise IvosError(f"sequence {seq!r} has no frame {frame!r} ({n} frames)",
                            file=self.path)
        return pos

    def _local_files(self, seq: str) -> _LocalFiles | None:
        """``seq``'s frame images and mask files as absolute path strings per frame index
        (what :meth:`image` and :meth:`mask` look up for an int frame, worked out once per
        sequence); None when the dataset is not a local folder."""
        if not isinstance(self.root, Path):
            return None
        got: _LocalFiles | None = self._fast.get(("files", seq))
        if got is None:
            root = str(self.root)
            cols = self._columns("frames", _FRAME_COLUMNS)
            frames, masks = self._grouped("frames"), self._grouped("masks")
            mcols = self._columns("masks", ("file", "kind"))
            images: dict[int, str] = {}
            mask_files: dict[int, tuple[str, str, str, int, int]] = {}
            for fi in dict.fromkeys(int(k) for k in cols["frame_index"][frames.rows(seq)]):
                pos = frames.last(seq, fi)
                assert pos is not None
                if isinstance(cols["file"][pos], str):  # else the general path's error
                    images[fi] = os.path.join(root, cols["file"][pos])
                mpos = masks.last(seq, fi) if cols["annotated"][pos] else None
                if mpos is None:
                    continue
                file, kind = mcols["file"][mpos], mcols["kind"][mpos]
                try:
                    h, w = int(cols["height"][pos]), int(cols["width"][pos])
                except (TypeError, ValueError):  # a missing size: the general path's error
                    continue
                if isinstance(file, str) and isinstance(kind, str) and kind != "fbms":
                    mask_files[fi] = (os.path.join(root, file), file, kind, h, w)
            got = _LocalFiles(images, mask_files)
            self._fast[("files", seq)] = got  # one assignment: threads racing build equal ones
        return got

    def image(self, seq: str, frame: int | str) -> np.ndarray:
        """The frame as uint8 (H, W, 3) RGB. ``frame`` is an index or a frame name."""
        import cv2

        rgb = getattr(cv2, "IMREAD_COLOR_RGB", None)  # OpenCV >= 4.10: decoded as RGB
        flag = cv2.IMREAD_COLOR if rgb is None else rgb
        local = self._local_files(seq) if isinstance(frame, int) else None
        name = None if local is None else local.images.get(int(frame))
        if name is not None:
            img = cv2.imread(name, flag)
            path: AnyPath | None = None
        else:
            pos = self._frame_position(seq, frame)
            path = self.root / self._columns("frames", _FRAME_COLUMNS)["file"][pos]
            if isinstance(path, Path):
                img = cv2.imread(str(path), flag)
            else:
                try:
                    data = path.read_bytes()
                except OSError as exc:
                    raise InputUnreadable(f"cannot read the frame image: {exc}",
                                          file=path) from exc
                img = cv2.imdecode(np.frombuffer(data, np.uint8), flag)
        if img is None:
            if path is None:
                path = self.root / self._columns("frames", _FRAME_COLUMNS)["file"][
                    self._frame_position(seq, frame)]
            raise InputUnreadable("cannot read the frame image", file=path)
        if rgb is None:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        return np.ascontiguousarray(img)

    def mask(self, seq: str, frame: int | str) -> np.ndarray:
        """uint8 (H, W) label map of an annotated frame: 0 background, ``object_id`` per
        object, 255 void. From VIA regions, each area shape is painted in region order (a
        later region overwrites an earlier one); from mask files, values are mapped to
        object ids. IvosError for an unannotated frame."""
        local = self._local_files(seq) if isinstance(frame, int) else None
        got = None if local is None else local.masks.get(int(frame))
        if got is not None:
            full, file, kind, h, w = got
            return self._mask_file(seq, file, kind, h, w, full)
        pos = self._frame_position(seq, frame)
        cols = self._columns("frames", _FRAME_COLUMNS)
        if not cols["annotated"][pos]:
            raise IvosError(f"frame {cols['name'][pos]} of {seq!r} is not annotated",
                            file=self.path)
        fi, h, w = int(cols["frame_index"][pos]), int(cols["height"][pos]), int(cols["width"][pos])
        mpos = self._grouped("masks").last(seq, fi)
        if mpos is not None:
            mcols = self._columns("masks", ("file", "kind"))
            return self._mask_file(seq, str(mcols["file"][mpos]), str(mcols["kind"][mpos]), h, w)
        return self._rasterize(seq, fi, h, w)

    def _rasterize(self, seq: str, fi: int, h: int, w: int) -> np.ndarray:
        from ivos_bench.annotations.model import Shape
        from ivos_bench.annotations.raster import shape_mask

        out = np.zeros((h, w), np.uint8)
        rows = self._grouped("regions").all(seq, fi)
        if not len(rows):
            return out
        cols = self._columns("regions", _REGION_COLUMNS)
        kinds, xs_col, ys_col = cols["shape_kind"], cols["points_x"], cols["points_y"]
        params_col, oids = cols["params"], cols["object_id"]
        for i in rows.tolist():
            kind = _shape_kind(kinds[i])
            if not kind.has_area:
                continue
            pts = np.stack([np.asarray(xs_col[i], np.float64), np.asarray(ys_col[i], np.float64)],
                           axis=1).reshape(-1, 2)
            shape = Shape(kind, pts, _params(params_col[i]))
            out[shape_mask(shape, h, w)] = int(oids[i])
        return out

    def _objects_of(self, seq: str) -> _SequenceObjects:
        got = self._fast.get(("objects", seq))
        if got is None:
            cols = self._columns("objects", ("object_id", "instance", "source_value"))
            rows = self._grouped("objects").rows(seq).tolist()
            by_instance: dict[Any, list[int]] = {}
            values: list[tuple[int, int]] = []
            for i in rows:
                inst, v = cols["instance"][i], cols["source_value"][i]
                oid = int(cols["object_id"][i])
                if inst is not None:
                    by_instance.setdefault(inst, []).append(oid)
                if v is not None and not pd.isna(v):
                    values.append((int(v), oid))
            got = _SequenceObjects(by_instance, values)
            self._fast[("objects", seq)] = got
        return got

    def _mask_file(self, seq: str, file: str, kind: str, h: int, w: int,
                   full: str | None = None) -> np.ndarray:
        """The label map of mask ``file`` (``full``: its absolute local path, when known)."""
        from ivos_bench.png import fast_decode

        if kind == "fbms":  # region codes (grey or packed RGB) -> ids via source_value
            from ivos_bench.masks import read_region_values

            arr = read_region_values(self.root / file)
        else:
            try:
                if full is not None:
                    with open(full, "rb") as fh:
                        data = fh.read()
                else:
                    data = (self.root / file).read_bytes()
                fast = fast_decode(data)  # None: not 8-bit grey/palette
                if fast is not None:
                    arr = fast
                else:
                    from PIL import Image

                    with Image.open(io.BytesIO(data)) as im:
                        arr = np.asarray(im)
            except OSError as exc:
                raise InputUnreadable(f"cannot read the mask: {exc}",
                                      file=self.root / file) from exc
        if arr.shape[:2] != (h, w) or arr.ndim != 2:
            raise IvosError(f"mask is {arr.shape[1]}x{arr.shape[0]}, the frame {w}x{h}",
                            file=self.root / file)
        if kind == "binary":
            return (arr != 0).astype(np.uint8)
        if kind == "palette":
            return arr.astype(np.uint8)
        values = self._objects_of(seq).values
        if arr.dtype == np.uint8:  # one table look-up; later objects win, as in the loop
            lut = np.zeros(256, np.uint8)
            for v, oid in values:
                if 0 <= v < 256:
                    lut[v] = oid
            return lut[arr]
        out = np.zeros((h, w), np.uint8)
        for v, oid in values:
            out[arr == v] = oid
        return out

    def instance_mask(self, seq: str, frame: int | str, instance: str) -> np.ndarray:
        """bool (H, W): the pixels of ``instance``'s object(s) in the frame (all False when
        the instance is not in the sequence)."""
        ids = self._objects_of(seq).by_instance.get(instance, []) if instance is not None else []
        labels = self.mask(seq, frame)
        if not ids:
            return np.zeros(labels.shape, bool)
        if labels.dtype == np.uint8 and all(0 <= k < 256 for k in ids):
            lut = np.zeros(256, bool)
            lut[ids] = True
            return lut[labels]
        return np.isin(labels, ids)


@dataclass(frozen=True)
class _LocalFiles:
    """A sequence's files in a local dataset folder: frame index -> the image's absolute
    path; frame index -> (absolute path, dataset-relative path, kind, height, width) of
    the mask file of an annotated frame (FBMS region files left out)."""

    images: dict[int, str]
    masks: dict[int, tuple[str, str, str, int, int]]


@dataclass(frozen=True)
class _SequenceObjects:
    """A sequence's objects: instance -> object ids, (mask source value, object id) pairs,
    both in table order."""

    by_instance: dict[Any, list[int]]
    values: list[tuple[int, int]]


_FRAME_COLUMNS = ("sequence_id", "frame_index", "name", "file", "timestamp_s", "annotated",
                  "width", "height", "bytes")
_REGION_COLUMNS = ("shape_kind", "points_x", "points_y", "params", "object_id")
_KINDS: dict[str, Any] = {}


def _shape_kind(value: Any) -> Any:
    kind = _KINDS.get(value)
    if kind is None:
        from ivos_bench.annotations.model import ShapeKind

        kind = _KINDS[value] = ShapeKind(value)
    return kind


def _params(text: Any) -> dict[str, Any]:
    import json

    if text == "{}":
        return {}
    out: dict[str, Any] = json.loads(str(text))
    return out


def open_index(path: str | AnyPath) -> Index:
    """Open an index folder written by ``ivos-bench index``."""
    return Index(path)
