"""The straightforward path of the index API, the oracle its fast path is tested against.

What ``Index.image/mask/instance_mask`` and the per-sequence getters did before the
per-sequence lookups of :mod:`ivos_bench.index.lookup`: filter the whole tables on every
call. tests/index/test_api_speed_equivalence.py compares the API with it frame by frame,
and benchmarks/bench_index_api.py times the API against it. Not used by the package.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray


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
