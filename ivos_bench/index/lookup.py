"""Per-sequence lookups over the index tables, built once per opened index (lazily).

:class:`Grouped` groups a table's rows by ``sequence_id`` once (one pandas ``groupby``)
and, on the first access to a sequence, sorts that sequence's rows by an integer key
(``frame_index``) so that a (sequence, key) look-up is a dict access plus a binary
search, not a boolean mask over the whole table. Positions are row positions in the
table (``iloc``); rows with equal keys keep their table order. Pure numpy/pandas, no I/O;
used by :mod:`ivos_bench.index.api`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

_EMPTY = np.zeros(0, np.int64)


class Grouped:
    """Rows of ``df`` per ``sequence_id``; ``key`` (an int column, or None) orders them
    within a sequence."""

    def __init__(self, df: pd.DataFrame, key: str | None = "frame_index") -> None:
        groups: dict[Any, Any] = (df.groupby("sequence_id", sort=False).indices
                                  if len(df) else {})
        self._groups: dict[str, NDArray[np.int64]] = {
            str(k): np.asarray(v, np.int64) for k, v in groups.items()}
        self._keys: NDArray[np.int64] | None = (
            None if key is None else df[key].to_numpy(np.int64, na_value=-1))
        self._sorted: dict[str, tuple[NDArray[np.int64], NDArray[np.int64]]] = {}

    def __contains__(self, seq: object) -> bool:
        return seq in self._groups

    def count(self, seq: str) -> int:
        """Rows of ``seq`` (0 when it has none)."""
        rows = self._groups.get(seq)
        return 0 if rows is None else len(rows)

    def rows(self, seq: str) -> NDArray[np.int64]:
        """Positions of ``seq``'s rows in table order (empty when it has none)."""
        return self._groups.get(seq, _EMPTY)

    def positions(self, seqs: list[str]) -> NDArray[np.int64]:
        """Positions of the rows of any of ``seqs``, in table order."""
        parts = [self._groups[s] for s in dict.fromkeys(seqs) if s in self._groups]
        if not parts:
            return _EMPTY
        return parts[0] if len(parts) == 1 else np.sort(np.concatenate(parts))

    def _by_key(self, seq: str) -> tuple[NDArray[np.int64], NDArray[np.int64]] | None:
        got = self._sorted.get(seq)
        if got is None:
            rows = self._groups.get(seq)
            if rows is None or self._keys is None:
                return None
            keys = self._keys[rows]
            if len(keys) > 1 and bool(np.any(keys[1:] < keys[:-1])):
                order = np.argsort(keys, kind="stable")
                rows, keys = rows[order], keys[order]
            got = (rows, keys)
            self._sorted[seq] = got  # one assignment: safe to race (same value)
        return got

    def last(self, seq: str, key: int) -> int | None:
        """Position of the last row of ``seq`` whose key is ``key``, or None."""
        got = self._by_key(seq)
        if got is None:
            return None
        rows, keys = got
        n = len(keys)
        if 0 <= key < n and keys[key] == key and (key + 1 == n or keys[key + 1] != key):
            return int(rows[key])  # the usual case: keys are 0..n-1
        i = int(np.searchsorted(keys, key, side="right")) - 1
        return int(rows[i]) if i >= 0 and keys[i] == key else None

    def all(self, seq: str, key: int) -> NDArray[np.int64]:
        """Positions of every row of ``seq`` whose key is ``key``, in table order."""
        got = self._by_key(seq)
        if got is None:
            return _EMPTY
        rows, keys = got
        lo = int(np.searchsorted(keys, key, side="left"))
        hi = int(np.searchsorted(keys, key, side="right"))
        return rows[lo:hi]


# -- the straightforward path -----------------------------------------------------------
# What Index.image/mask/instance_mask did before the lookups above: filter the whole
# tables on every call. Kept as the reference that tests/index/test_api_speed_equivalence.py
# compares the fast path with, frame by frame, and that benchmarks/bench_index_api.py
# times it against. Not used by the API.

def reference_frame(idx: Any, seq: str, frame: int | str) -> dict[str, Any]:
    """The frames row of ``frame`` (an index or a name) of ``seq``, by boolean filters."""
    from ivos_bench.errors import IvosError

    frames = idx.table("frames")
    sub = frames[frames["sequence_id"] == seq]
    if isinstance(frame, str) and not frame.isdigit():
        hit = sub[sub["name"] == frame]
    else:
        hit = sub[sub["frame_index"] == int(frame)]
    if not len(hit):
        if not len(sub):
            raise IvosError(f"sequence {seq!r} is not in the index", file=idx.path)
        raise IvosError(f"sequence {seq!r} has no frame {frame!r} ({len(sub)} frames)",
                        file=idx.path)
    return {str(k): v for k, v in hit.iloc[-1].to_dict().items()}


def reference_image(idx: Any, seq: str, frame: int | str) -> NDArray[np.uint8]:
    """``Index.image`` by boolean filters."""
    import cv2

    path = idx.root / reference_frame(idx, seq, frame)["file"]
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        from ivos_bench.errors import InputUnreadable

        raise InputUnreadable("cannot read the frame image", file=path)
    return np.ascontiguousarray(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))


def reference_mask(idx: Any, seq: str, frame: int | str) -> NDArray[np.uint8]:
    """``Index.mask`` by boolean filters over the frames, masks, regions, objects tables."""
    import json

    from PIL import Image

    from ivos_bench.annotations.model import Shape, ShapeKind
    from ivos_bench.annotations.raster import shape_mask
    from ivos_bench.errors import IvosError

    row = reference_frame(idx, seq, frame)
    if not row["annotated"]:
        raise IvosError(f"frame {row['name']} of {seq!r} is not annotated", file=idx.path)
    fi, h, w = int(row["frame_index"]), int(row["height"]), int(row["width"])
    masks = idx.table("masks")
    m = masks[(masks["sequence_id"] == seq) & (masks["frame_index"] == fi)]
    if len(m):
        mrow = m.iloc[-1]
        with Image.open(idx.root / mrow["file"]) as im:
            arr = np.asarray(im)
        if mrow["kind"] == "binary":
            return (arr != 0).astype(np.uint8)
        if mrow["kind"] == "palette":
            return arr.astype(np.uint8)
        objs = idx.table("objects")
        objs = objs[objs["sequence_id"] == seq]
        out = np.zeros((h, w), np.uint8)
        for v, oid in zip(objs["source_value"], objs["object_id"], strict=True):
            if v is not None and not pd.isna(v):
                out[arr == int(v)] = int(oid)
        return out
    regions = idx.table("regions")
    rows = regions[(regions["sequence_id"] == seq) & (regions["frame_index"] == fi)]
    out = np.zeros((h, w), np.uint8)
    for kind_s, xs, ys, params, oid in zip(rows["shape_kind"], rows["points_x"],
                                           rows["points_y"], rows["params"], rows["object_id"],
                                           strict=True):
        kind = ShapeKind(kind_s)
        if kind.has_area:
            pts = np.stack([np.asarray(xs, np.float64), np.asarray(ys, np.float64)],
                           axis=1).reshape(-1, 2)
            out[shape_mask(Shape(kind, pts, json.loads(str(params))), h, w)] = int(oid)
    return out


def reference_instance_mask(idx: Any, seq: str, frame: int | str,
                            instance: str) -> NDArray[np.bool_]:
    """``Index.instance_mask`` by boolean filters."""
    objs = idx.table("objects")
    ids = objs.loc[(objs["sequence_id"] == seq) & (objs["instance"] == instance),
                   "object_id"].astype(int).tolist()
    labels = reference_mask(idx, seq, frame)
    return np.isin(labels, ids) if ids else np.zeros(labels.shape, bool)


def reference_rows(idx: Any, name: str, seq: str) -> pd.DataFrame:
    """Rows of table ``name`` of one sequence by a boolean filter (what ``idx.frames(
    sequence=seq)`` and the other getters return)."""
    df = idx.table(name)
    known = set(idx.table("sequences")["sequence_id"])
    return df[df["sequence_id"].isin({seq} & known)].reset_index(drop=True)
