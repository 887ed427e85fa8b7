"""The DAVIS layout (docs/data-layout.md §3).

``JPEGImages/<res>/<seq>/*.jpg`` with ``Annotations/<res>/<seq>/<stem>.png`` (palette PNG,
pixel value = object id) and ``ImageSets/<year>/<set>.txt`` (sequence names; DAVIS-2016's
``ImageSets/480p/<set>.txt`` lists ``/JPEGImages/480p/<seq>/<frame>.jpg /Annotations/...``
pairs instead). The resolution folder is ``480p`` when present, else the only one there.
Sequence id = ``<seq>``, setting ``video``; ``split`` = the set (train/val/...) of the
latest year that lists the sequence; every ``<year>/<set>`` listing it is kept in
``imagesets``. DAVIS videos are 24 frames/s.
"""

from __future__ import annotations

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.layouts.base import LoadedDataset, SequenceSource, match_masks, subdirs
from ivos_bench.layouts.raw import list_frames
from ivos_bench.storage import AnyPath, as_path

DAVIS_FPS = 24.0


def _resolution(root: AnyPath) -> str:
    res = [p.name for p in subdirs(root / "JPEGImages")]
    if "480p" in res:
        return "480p"
    if len(res) == 1:
        return res[0]
    raise InputUnreadable(f"expected JPEGImages/480p/ (found {', '.join(res) or 'nothing'})",
                          file=root / "JPEGImages")


def read_imagesets(root: AnyPath) -> dict[str, list[str]]:
    """Sequence -> sorted ``<year>/<set>`` names of every ImageSets list naming it (a
    sequence list, or a DAVIS-2016 frame-pair list)."""
    out: dict[str, list[str]] = {}
    for year in subdirs(root / "ImageSets"):
        lists: list[AnyPath] = list(year.glob("*.txt"))
        for f in sorted(lists, key=lambda p: p.name):
            for lineno, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1):
                name = line.strip()
                if not name or name.startswith("#"):
                    continue
                if name.startswith("/JPEGImages/"):  # DAVIS-2016 "<frame> <mask>" list
                    name = name.split()[0].split("/")[3]
                elif "/" in name or " " in name:
                    raise IvosError(f"not a sequence name: {name!r}", file=f, line=lineno)
                out.setdefault(name, []).append(f"{year.name}/{f.stem}")
    return {k: sorted(set(v)) for k, v in out.items()}


def is_davis_root(root: AnyPath) -> bool:
    """True when ``root`` has DAVIS's ``JPEGImages/`` and ``Annotations/``."""
    return (root / "JPEGImages").is_dir() and (root / "Annotations").is_dir()


def load_davis(root: str | AnyPath) -> LoadedDataset:
    """Read a DAVIS dataset's structure (lists folders and ImageSets only)."""
    root = as_path(root)
    if not (root / "JPEGImages").is_dir():
        raise InputUnreadable("not a DAVIS folder: no JPEGImages/", file=root)
    res = _resolution(root)
    sets = read_imagesets(root)
    warnings: list[str] = []
    seqs: list[SequenceSource] = []
    img_root, ann_root = root / "JPEGImages" / res, root / "Annotations" / res
    for img_dir in subdirs(img_root):
        frames, sizes = list_frames(img_dir)
        imagesets = sets.get(img_dir.name, [])
        split = imagesets[-1].split("/", 1)[1] if imagesets else None
        seqs.append(SequenceSource(
            sequence_id=img_dir.name, setting="video", folder=img_dir, frames=frames,
            frame_bytes=sizes, fps=DAVIS_FPS,
            mask_files=match_masks(frames, ann_root / img_dir.name), mask_kind="palette",
            imagesets=imagesets, extra={"split": split}))
    for m in subdirs(ann_root):
        if not (img_root / m.name).is_dir():
            raise IvosError(f"masks without frames: no folder JPEGImages/{res}/{m.name}", file=m)
    known = {s.sequence_id for s in seqs}
    for name in sorted(set(sets) - known):
        warnings.append(f"{root / 'ImageSets'}: lists {name!r} but JPEGImages/{res}/{name} "
                        "does not exist")
    if not seqs:
        raise InputUnreadable(f"no sequences in JPEGImages/{res}/", file=root)
    meta: list[AnyPath] = sorted((root / "ImageSets").glob("*/*.txt"), key=str)
    return LoadedDataset(layout="davis", name=root.name, root=root, sequences=seqs,
                         warnings=warnings, meta_files=meta)
