"""Exports of an index (or a selection) to other tools' layouts; written atomically.

- DAVIS: ``JPEGImages/480p/<seq>/<name>.jpg`` (JPEG frames copied, or symlinked; other
  formats re-encoded), ``Annotations/480p/<seq>/<name>.png`` (palette PNG of the label map,
  annotated frames only) and ``ImageSets/<index name>/<split>.txt``. DAVIS names are flat:
  ``<seq>`` is the sequence id with ``/`` replaced by ``__``; ``sequences.json`` maps back.
- COCO: ``annotations.json`` (instances format, one image per annotated frame, one
  annotation per object present, compressed RLE segmentation, void pixels excluded) and
  ``images/<sequence_id>/<frame file>``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ivos_bench.atomic import atomic_dir
from ivos_bench.errors import IvosError
from ivos_bench.index.selection import Selection
from ivos_bench.progress import progress_bar
from ivos_bench.vocab import EXPORT_FORMATS

if TYPE_CHECKING:
    from ivos_bench.index.api import Index



def davis_name(sequence_id: str) -> str:
    """The flat DAVIS sequence name of a sequence id."""
    return sequence_id.replace("/", "__")


def _place(src: Path, dst: Path, symlink: bool) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    if symlink:
        os.symlink(src.resolve(), dst)
    else:
        shutil.copyfile(src, dst)


def export_davis(idx: Index, out: str | Path, selection: Selection | None = None, *,
                 symlink: bool = False, force: bool = False) -> int:
    """Write the selected sequences as a DAVIS folder; returns the number of sequences."""
    import cv2

    from ivos_bench.masks import encode_palette_png

    seqs = idx.sequences(selection)
    if not len(seqs):
        raise IvosError(f"the selection ({(selection or Selection()).describe()}) is empty")
    frames = idx.frames(selection)
    sets: dict[str, list[str]] = {}
    names: dict[str, str] = {}
    with atomic_dir(out, force=force) as tmp:
        for sid, split in progress_bar(list(zip(seqs["sequence_id"], seqs["split"],
                                                strict=True)), desc="export", unit="seq"):
            name = davis_name(str(sid))
            names[name] = str(sid)
            sets.setdefault(str(split or "all"), []).append(name)
            part = frames[frames["sequence_id"] == sid]
            for fi, fname, file, ann in zip(part["frame_index"], part["name"], part["file"],
                                            part["annotated"], strict=True):
                src = idx.root / str(file)
                dst = tmp / "JPEGImages/480p" / name / f"{fname}.jpg"
                if src.suffix.lower() in (".jpg", ".jpeg"):
                    _place(src, dst, symlink)
                else:
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    cv2.imwrite(str(dst), cv2.cvtColor(idx.image(str(sid), int(fi)),
                                                       cv2.COLOR_RGB2BGR))
                if ann:
                    png = tmp / "Annotations/480p" / name / f"{fname}.png"
                    png.parent.mkdir(parents=True, exist_ok=True)
                    png.write_bytes(encode_palette_png(idx.mask(str(sid), int(fi))))
        for split, items in sets.items():
            p = tmp / "ImageSets" / idx.info.name / f"{split}.txt"
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text("".join(f"{n}\n" for n in sorted(items)), encoding="utf-8")
        (tmp / "sequences.json").write_text(json.dumps(names, indent=1, sort_keys=True) + "\n",
                                            encoding="utf-8")
    return len(seqs)


def export_coco(idx: Index, out: str | Path, selection: Selection | None = None, *,
                symlink: bool = False, force: bool = False) -> int:
    """Write the annotated frames of the selection as COCO instances; returns the number
    of annotations."""
    from pycocotools import mask as cocomask

    from ivos_bench.masks import rle_encode

    seqs = idx.sequences(selection)
    if not len(seqs):
        raise IvosError(f"the selection ({(selection or Selection()).describe()}) is empty")
    frames = idx.frames(selection)
    frames = frames[frames["annotated"]]
    objects = idx.objects(selection)
    cats = sorted({str(c) if c is not None else "object" for c in objects["category"]})
    cat_id = {c: i + 1 for i, c in enumerate(cats)}
    by_seq: dict[str, list[dict[str, Any]]] = {}
    for o in objects.to_dict("records"):
        by_seq.setdefault(str(o["sequence_id"]), []).append({str(k): v for k, v in o.items()})
    images: list[dict[str, Any]] = []
    anns: list[dict[str, Any]] = []
    with atomic_dir(out, force=force) as tmp:
        for row in progress_bar(frames.to_dict("records"), desc="export", unit="seq"):
            sid, fi = str(row["sequence_id"]), int(row["frame_index"])
            src = idx.root / str(row["file"])
            file_name = f"{sid}/{src.name}"
            _place(src, tmp / "images" / file_name, symlink)
            image_id = len(images) + 1
            images.append({"id": image_id, "file_name": file_name, "width": int(row["width"]),
                           "height": int(row["height"]), "sequence_id": sid,
                           "frame_index": fi, "name": str(row["name"])})
            labels = idx.mask(sid, fi)
            for obj in by_seq.get(sid, []):
                m = labels == int(obj["object_id"])
                if not m.any():
                    continue
                rle = rle_encode(m)
                enc = {"size": rle["size"], "counts": rle["counts"].encode("ascii")}
                x, y, w, h = (float(v) for v in cocomask.toBbox(enc))
                cat = str(obj["category"]) if obj["category"] is not None else "object"
                anns.append({"id": len(anns) + 1, "image_id": image_id,
                             "category_id": cat_id[cat], "segmentation": rle,
                             "area": int(np.count_nonzero(m)), "bbox": [x, y, w, h],
                             "iscrowd": 0, "object_id": int(obj["object_id"]),
                             "instance": obj["instance"], "role": obj["role"]})
        doc = {"info": {"description": f"{idx.info.name} exported by ivos-bench",
                        "fingerprint": idx.info.fingerprint},
               "images": images, "annotations": anns,
               "categories": [{"id": i, "name": c} for c, i in cat_id.items()]}
        (tmp / "annotations.json").write_text(json.dumps(doc, sort_keys=True) + "\n",
                                              encoding="utf-8")
    return len(anns)


def export(idx: Index, to: str, out: str | Path, selection: Selection | None = None, *,
           symlink: bool = False, force: bool = False) -> int:
    """``export_davis`` or ``export_coco`` by name."""
    if to not in EXPORT_FORMATS:
        raise IvosError(f"unknown export format {to!r}; known: {', '.join(EXPORT_FORMATS)}")
    fn = export_davis if to == "davis" else export_coco
    return fn(idx, out, selection, symlink=symlink, force=force)
