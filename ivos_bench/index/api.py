"""The Python API over an index folder: ``open_index(path) -> Index`` (docs/index-schema.md).

Tables are read once and kept in memory. Table getters take the selection keywords of
:mod:`ivos_bench.index.selection` (``split, setting, transformation, illumination,
category, instance, task, actor, sequence``; a str or a list each) and return pandas
DataFrames whose missing values are ``None``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.index.schema import TABLES, IndexInfo
from ivos_bench.index.selection import Selection, sequence_mask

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

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.info = IndexInfo.read(self.path)
        self.root = Path(self.info.root)
        self._tables: dict[str, pd.DataFrame] = {}
        self._region_groups: dict[tuple[str, int], np.ndarray] | None = None
        self._extra_splits: dict[tuple[str, ...], pd.DataFrame] = {}
        self._lookup: dict[str, dict[tuple[str, Any], int]] = {}
        for name in TABLES:
            if not (self.path / f"{name}.parquet").is_file():
                raise IvosError(f"index is incomplete: {name}.parquet is missing (rebuild "
                                "it with `ivos-bench index --force`)", file=self.path)

    # -- tables -------------------------------------------------------------------------
    def table(self, name: str) -> pd.DataFrame:
        """A whole table (cached after the first read)."""
        if name not in TABLES:
            raise IvosError(f"no table {name!r}; tables: {', '.join(TABLES)}")
        if name not in self._tables:
            import pyarrow.parquet as pq

            path = self.path / f"{name}.parquet"
            try:
                t = pq.read_table(path)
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
        return seqs[sequence_mask(seqs, s, self.splits(s))].reset_index(drop=True)

    def _rows_of(self, name: str, selection: Selection | None, sel: dict[str, Any]) -> pd.DataFrame:
        s = self.selection(selection, **sel)
        df = self.table(name)
        if s.is_empty():
            return df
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
    def _positions(self, name: str, key: str) -> dict[tuple[str, Any], int]:
        """(sequence_id, value of ``key``) -> row position in table ``name`` (cached)."""
        cache_key = f"{name}.{key}"
        if cache_key not in self._lookup:
            df = self.table(name)
            self._lookup[cache_key] = {
                (str(a), b if key == "name" else int(b)): i
                for i, (a, b) in enumerate(zip(df["sequence_id"], df[key], strict=True))}
        return self._lookup[cache_key]

    def _frame(self, seq: str, frame: int | str) -> dict[str, Any]:
        if isinstance(frame, str) and not frame.isdigit():
            pos = self._positions("frames", "name").get((seq, frame))
        else:
            pos = self._positions("frames", "frame_index").get((seq, int(frame)))
        if pos is None:
            n = int((self.table("frames")["sequence_id"] == seq).sum())
            if not n:
                raise IvosError(f"sequence {seq!r} is not in the index", file=self.path)
            raise IvosError(f"sequence {seq!r} has no frame {frame!r} ({n} frames)",
                            file=self.path)
        row = self.table("frames").iloc[pos]
        return {str(k): v for k, v in row.to_dict().items()}

    def image(self, seq: str, frame: int | str) -> np.ndarray:
        """The frame as uint8 (H, W, 3) RGB. ``frame`` is an index or a frame name."""
        import cv2

        row = self._frame(seq, frame)
        path = self.root / row["file"]
        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if img is None:
            raise InputUnreadable("cannot read the frame image", file=path)
        return np.ascontiguousarray(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))

    def _regions_of(self, seq: str, frame_index: int) -> pd.DataFrame:
        regions = self.table("regions")
        if self._region_groups is None:
            groups: dict[Any, Any] = regions.groupby(["sequence_id", "frame_index"],
                                                     sort=False).indices
            self._region_groups = {(str(k[0]), int(k[1])): np.asarray(v)
                                   for k, v in groups.items()}
        rows = self._region_groups.get((seq, frame_index))
        return regions.iloc[rows] if rows is not None else regions.iloc[:0]

    def mask(self, seq: str, frame: int | str) -> np.ndarray:
        """uint8 (H, W) label map of an annotated frame: 0 background, ``object_id`` per
        object, 255 void. From VIA regions, each area shape is painted in region order (a
        later region overwrites an earlier one); from mask files, values are mapped to
        object ids. IvosError for an unannotated frame."""
        row = self._frame(seq, frame)
        if not row["annotated"]:
            raise IvosError(f"frame {row['name']} of {seq!r} is not annotated", file=self.path)
        fi, h, w = int(row["frame_index"]), int(row["height"]), int(row["width"])
        pos = self._positions("masks", "frame_index").get((seq, fi))
        if pos is not None:
            return self._mask_file(seq, self.table("masks").iloc[pos], h, w)
        return self._rasterize(seq, fi, h, w)

    def _rasterize(self, seq: str, fi: int, h: int, w: int) -> np.ndarray:
        import json

        from ivos_bench.annotations.model import Shape, ShapeKind
        from ivos_bench.annotations.raster import shape_mask

        out = np.zeros((h, w), np.uint8)
        rows = self._regions_of(seq, fi)
        for kind_s, xs, ys, params, oid in zip(rows["shape_kind"], rows["points_x"],
                                               rows["points_y"], rows["params"],
                                               rows["object_id"], strict=True):
            kind = ShapeKind(kind_s)
            if not kind.has_area:
                continue
            pts = np.stack([np.asarray(xs, np.float64), np.asarray(ys, np.float64)],
                           axis=1).reshape(-1, 2)
            shape = Shape(kind, pts, json.loads(str(params)))
            out[shape_mask(shape, h, w)] = int(oid)
        return out

    def _mask_file(self, seq: str, m: Any, h: int, w: int) -> np.ndarray:
        from PIL import Image

        path = self.root / m["file"]
        try:
            with Image.open(path) as im:
                arr = np.asarray(im)
        except OSError as exc:
            raise InputUnreadable(f"cannot read the mask: {exc}", file=path) from exc
        if arr.shape[:2] != (h, w) or arr.ndim != 2:
            raise IvosError(f"mask is {arr.shape[1]}x{arr.shape[0]}, the frame {w}x{h}",
                            file=path)
        if m["kind"] == "binary":
            return (arr != 0).astype(np.uint8)
        if m["kind"] == "palette":
            return arr.astype(np.uint8)
        objs = self.table("objects")
        objs = objs[objs["sequence_id"] == seq]
        out = np.zeros((h, w), np.uint8)
        for v, oid in zip(objs["source_value"], objs["object_id"], strict=True):
            if v is not None and not pd.isna(v):
                out[arr == int(v)] = int(oid)
        return out

    def instance_mask(self, seq: str, frame: int | str, instance: str) -> np.ndarray:
        """bool (H, W): the pixels of ``instance``'s object(s) in the frame (all False when
        the instance is not in the sequence)."""
        objs = self.table("objects")
        ids = objs.loc[(objs["sequence_id"] == seq) & (objs["instance"] == instance),
                       "object_id"].astype(int).tolist()
        labels = self.mask(seq, frame)
        return np.isin(labels, ids) if ids else np.zeros(labels.shape, bool)


def open_index(path: str | Path) -> Index:
    """Open an index folder written by ``ivos-bench index``."""
    return Index(path)
