"""An index (or a selection) as COCO instances or YouTube-VIS video instances; written
atomically (or to a URI: one object per file, ``annotations.json`` last).

Both take their categories, RLEs, areas and boxes from
:mod:`ivos_bench.annotations.coco_format` (the one table of docs/interop.md) and the masks
from ``Index.mask`` (void pixels belong to no object). Only annotated frames are written:

- COCO: ``annotations.json``, one image per annotated frame (``file_name``
  ``<sequence_id>/<frame file>`` under ``images/``), one annotation per object present.
- YouTube-VIS (the 2019/2021 format): ``annotations.json``, one video per sequence with an
  annotated frame, its ``file_names`` the annotated frames (``<video>/<frame file>`` under
  ``JPEGImages/``, ``<video>`` the flat DAVIS name), one annotation per object present in
  any of them with one RLE per frame, null where the object has no pixel.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ivos_bench.annotations.coco_format import (
    categories_json,
    category_ids,
    category_name,
    coco_text,
    mask_annotation,
    track_fields,
)
from ivos_bench.errors import IvosError
from ivos_bench.index.export_files import place_frame, put_file
from ivos_bench.index.selection import Selection
from ivos_bench.progress import progress_bar
from ivos_bench.storage import AnyPath, output_dir

if TYPE_CHECKING:
    from ivos_bench.index.api import Index


class _Selected:
    """The selection's annotated frames, objects per sequence and category ids."""

    def __init__(self, idx: Index, selection: Selection | None) -> None:
        if not len(idx.sequences(selection)):
            raise IvosError(f"the selection ({(selection or Selection()).describe()}) is empty")
        frames = idx.frames(selection)
        self.frames: pd.DataFrame = frames[frames["annotated"]]
        self.objects: dict[str, list[dict[str, Any]]] = {}
        for row in idx.objects(selection).to_dict("records"):
            o = {str(k): v for k, v in row.items()}
            o["coco_category"] = category_name(o["category"], o["instance"], o["role"])
            self.objects.setdefault(str(o["sequence_id"]), []).append(o)
        self.category_id = category_ids(o["coco_category"] for objs in self.objects.values()
                                        for o in objs)

    def masks(self, idx: Index, sid: str, fi: int) -> Iterator[tuple[dict[str, Any],
                                                                     np.ndarray]]:
        """(object row, bool mask) of each object of ``sid`` with pixels on frame ``fi``."""
        labels = idx.mask(sid, fi)
        for obj in self.objects.get(sid, []):
            m = labels == int(obj["object_id"])
            if m.any():
                yield obj, m

    def extras(self, obj: dict[str, Any]) -> dict[str, Any]:
        """The category id and the ivos-bench fields every annotation carries."""
        return {"category_id": self.category_id[obj["coco_category"]],
                "object_id": int(obj["object_id"]), "instance": obj["instance"],
                "role": obj["role"]}


def _info(idx: Index) -> dict[str, Any]:
    return {"description": f"{idx.info.name} exported by ivos-bench",
            "fingerprint": idx.info.fingerprint}


def export_coco(idx: Index, out: str | AnyPath, selection: Selection | None = None, *,
                symlink: bool = False, force: bool = False) -> int:
    """Write the annotated frames of the selection as COCO instances under ``out``
    (``annotations.json`` + ``images/``); returns the number of annotations. IvosError
    when the selection is empty."""
    sel = _Selected(idx, selection)
    images: list[dict[str, Any]] = []
    anns: list[dict[str, Any]] = []
    with output_dir(out, force=force, commit="annotations.json") as tmp:
        for row in progress_bar(sel.frames.to_dict("records"), desc="export", unit="frame"):
            sid, fi = str(row["sequence_id"]), int(row["frame_index"])
            src = idx.root / str(row["file"])
            file_name = f"{sid}/{src.name}"
            place_frame(src, tmp / "images" / file_name, symlink)
            image_id = len(images) + 1
            images.append({"id": image_id, "file_name": file_name, "width": int(row["width"]),
                           "height": int(row["height"]), "sequence_id": sid,
                           "frame_index": fi, "name": str(row["name"])})
            for obj, m in sel.masks(idx, sid, fi):
                anns.append({"id": len(anns) + 1, "image_id": image_id, **mask_annotation(m),
                             **sel.extras(obj)})
        doc = {"info": _info(idx), "images": images, "annotations": anns,
               "categories": categories_json(sel.category_id)}
        put_file(tmp / "annotations.json", coco_text(doc).encode("utf-8"))
    return len(anns)


def export_youtube_vis(idx: Index, out: str | AnyPath, selection: Selection | None = None, *,
                       symlink: bool = False, force: bool = False) -> int:
    """Write the selection as YouTube-VIS video instances under ``out``
    (``annotations.json`` + ``JPEGImages/<video>/<frame file>``); returns the number of
    videos. A video's frames are its sequence's annotated frames (``frame_indices`` maps
    them back); an object's ``segmentations``/``areas``/``bboxes`` hold null on the frames
    where it has no pixel. IvosError when the selection is empty."""
    from ivos_bench.index.export import davis_name

    sel = _Selected(idx, selection)
    videos: list[dict[str, Any]] = []
    anns: list[dict[str, Any]] = []
    with output_dir(out, force=force, commit="annotations.json") as tmp:
        groups = list(sel.frames.groupby("sequence_id", sort=True))
        for sid, part in progress_bar(groups, desc="export", unit="seq"):
            sid = str(sid)
            name = davis_name(sid)
            rows = part.sort_values("frame_index").to_dict("records")
            file_names = []
            for row in rows:
                src = idx.root / str(row["file"])
                file_names.append(f"{name}/{src.name}")
                place_frame(src, tmp / "JPEGImages" / file_names[-1], symlink)
            width, height = int(rows[0]["width"]), int(rows[0]["height"])
            video_id = len(videos) + 1
            videos.append({"id": video_id, "file_names": file_names, "width": width,
                           "height": height, "length": len(rows), "sequence_id": sid,
                           "frame_indices": [int(r["frame_index"]) for r in rows]})
            per_frame = [dict((int(o["object_id"]), m)
                              for o, m in sel.masks(idx, sid, int(r["frame_index"])))
                         for r in rows]
            for obj in sel.objects.get(sid, []):
                track = [f.get(int(obj["object_id"])) for f in per_frame]
                if all(m is None for m in track):
                    continue
                anns.append({"id": len(anns) + 1, "video_id": video_id, **track_fields(track),
                             "width": width, "height": height, **sel.extras(obj)})
        doc = {"info": _info(idx), "videos": videos, "annotations": anns,
               "categories": categories_json(sel.category_id)}
        put_file(tmp / "annotations.json", coco_text(doc).encode("utf-8"))
    return len(videos)
