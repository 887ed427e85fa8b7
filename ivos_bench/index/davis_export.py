"""``export --to davis``: an index (or a selection) as a DAVIS folder the official tools read.

Written atomically to a local folder, or to a URI (``s3://...``: one object per file,
``sequences.json`` last) (docs/interop.md gives the layout field by field):

- ``JPEGImages/480p/<seq>/<name>.jpg``: the annotated frames (JPEG copied or symlinked; other
  formats re-encoded as JPEG); with ``frames="all"`` every frame, which the official
  evaluators cannot read for a sequence with unannotated frames (they expect a mask per
  frame);
- ``Annotations/480p/<seq>/<name>.png``: palette PNG of the label map, annotated frames
  only; ``Annotations_unsupervised/480p/`` the same files (the unsupervised task of
  davis2017-evaluation reads that folder; our label maps already hold every annotated object);
- ``ImageSets/2017/{train,val}.txt``: the sequences of the index's splits chosen for DAVIS
  train and val (:func:`davis_sets`); ``ImageSets/2016/{train,val}.txt`` the one-object
  sequences among them; ``ImageSets/480p/{train,val}.txt`` the DAVIS-2016 frame lists
  (``/JPEGImages/480p/<seq>/<name>.jpg /Annotations/480p/<seq>/<name>.png``, annotated
  frames of the one-object sequences); ``ImageSets/<index name>/<split>.txt`` every split;
- ``sequences.json``: flat DAVIS name -> sequence id.

DAVIS names are flat: ``<seq>`` is the sequence id with ``/`` replaced by ``__``
(:func:`davis_name`). The DAVIS loaders list a sequence's files sorted by name and take that
as the frame order, so the frame names of each sequence must sort in frame order.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ivos_bench.errors import IvosError
from ivos_bench.index.export_files import place_frame, put_file
from ivos_bench.index.selection import Selection
from ivos_bench.progress import progress_bar
from ivos_bench.storage import AnyPath, output_dir
from ivos_bench.vocab import DAVIS_FRAMES

if TYPE_CHECKING:
    from ivos_bench.index.api import Index

#: The mapping file of an export: flat DAVIS name -> sequence id (JSON object, sorted keys).
SEQUENCES_JSON = "sequences.json"
#: The resolution folder every DAVIS loader reads.
RESOLUTION = "480p"
#: The DAVIS sets written under ``ImageSets/2017`` and ``ImageSets/2016``.
DAVIS_SETS = ("train", "val")
#: Index splits that go to DAVIS train by default: a DAVIS index's own ``train``, an FBMS
#: index's ``training``, and the IVOS teaching split (``translation``, the videos the
#: ``hri`` protocol teaches on).
DEFAULT_TRAIN_SPLITS = ("train", "training", "translation")
NO_SPLIT = "all"


def davis_name(sequence_id: str) -> str:
    """The flat DAVIS sequence name of a sequence id (``/`` -> ``__``)."""
    return sequence_id.replace("/", "__")


def davis_sets(splits: Iterable[str], train: Sequence[str] | None = None,
               val: Sequence[str] | None = None) -> dict[str, str]:
    """Index split -> DAVIS set (``train`` or ``val``) for the ``splits`` present.

    ``train``: the splits for ``ImageSets/2017/train.txt`` (default: those of
    :data:`DEFAULT_TRAIN_SPLITS` present); ``val``: those for ``val.txt`` (default: every
    other split, ``all`` standing for sequences without a split). A split in neither is
    exported but listed in neither file. Unknown names or a split in both raise IvosError.
    """
    present = sorted(set(splits))
    for opt, given in (("--davis-train", train), ("--davis-val", val)):
        unknown = sorted(set(given or ()) - set(present))
        if unknown:
            raise IvosError(f"{opt}: no split {', '.join(map(repr, unknown))} in the selection "
                            f"(splits: {', '.join(present)})")
    tr = set(train) if train else {s for s in present if s in DEFAULT_TRAIN_SPLITS}
    va = set(val) if val else set(present) - tr
    both = sorted(tr & va)
    if both:
        raise IvosError(f"split(s) {', '.join(both)} given for both DAVIS train and val")
    return {s: ("train" if s in tr else "val") for s in present if s in tr | va}


def _check_order(sequence_id: str, names: list[str]) -> None:
    files = [f"{n}.jpg" for n in names]  # what the loaders sort (the .png names sort alike)
    if files != sorted(files):
        raise IvosError(f"sequence {sequence_id!r}: its frame names do not sort in frame order "
                        f"({', '.join(names[:3])}, ...); the DAVIS tools order frames by "
                        "file name and would read them out of order")


def _lines(tmp: AnyPath, rel: str, lines: Iterable[str]) -> None:
    put_file(tmp / rel, "".join(f"{line}\n" for line in lines).encode("utf-8"))


def export_davis(idx: Index, out: str | AnyPath, selection: Selection | None = None, *,
                 symlink: bool = False, force: bool = False, train: Sequence[str] | None = None,
                 val: Sequence[str] | None = None, frames: str = "annotated") -> int:
    """Write the selected sequences as a DAVIS folder; returns the number of sequences.

    ``train`` / ``val``: the index splits of ``ImageSets/2017/{train,val}.txt``
    (:func:`davis_sets`); ``frames``: ``annotated`` or ``all`` (module docstring). Frame
    names that do not sort in frame order raise IvosError.
    """
    import cv2

    from ivos_bench.masks import encode_palette_png

    seqs = idx.sequences(selection)
    if not len(seqs):
        raise IvosError(f"the selection ({(selection or Selection()).describe()}) is empty")
    splits = [NO_SPLIT if s is None else str(s) for s in seqs["split"]]
    to_set = davis_sets(splits, train, val)
    if frames not in DAVIS_FRAMES:
        raise IvosError(f"frames must be one of {', '.join(DAVIS_FRAMES)}, not {frames!r}")
    rows = idx.frames(selection)
    if frames == "annotated":
        rows = rows[rows["annotated"]]
    n_objects = idx.objects(selection).groupby("sequence_id")["object_id"].nunique()
    by_split: dict[str, list[str]] = {}
    by_set: dict[str, list[str]] = {s: [] for s in DAVIS_SETS}
    pairs: dict[str, list[str]] = {s: [] for s in DAVIS_SETS}
    names: dict[str, str] = {}
    with output_dir(out, force=force, commit=SEQUENCES_JSON) as tmp:
        for sid, split in progress_bar(list(zip(seqs["sequence_id"], splits, strict=True)),
                                       desc="export", unit="seq"):
            sid = str(sid)
            name = davis_name(sid)
            names[name] = sid
            by_split.setdefault(split, []).append(name)
            dset = to_set.get(split)
            single = dset is not None and int(n_objects.get(sid, 0)) == 1
            if dset is not None:
                by_set[dset].append(name)
            part = rows[rows["sequence_id"] == sid].sort_values("frame_index")
            _check_order(sid, [str(n) for n in part["name"]])
            for fi, fname, file, ann in zip(part["frame_index"], part["name"], part["file"],
                                            part["annotated"], strict=True):
                src = idx.root / str(file)
                jpg = f"JPEGImages/{RESOLUTION}/{name}/{fname}.jpg"
                if src.suffix.lower() in (".jpg", ".jpeg"):
                    place_frame(src, tmp / jpg, symlink)
                elif isinstance(tmp, Path):
                    (tmp / jpg).parent.mkdir(parents=True, exist_ok=True)
                    cv2.imwrite(str(tmp / jpg), cv2.cvtColor(idx.image(sid, int(fi)),
                                                             cv2.COLOR_RGB2BGR))
                else:  # the bytes cv2.imwrite writes, as one object
                    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(idx.image(sid, int(fi)),
                                                                cv2.COLOR_RGB2BGR))
                    if not ok:
                        raise IvosError("cannot encode the frame as JPEG", file=src)
                    put_file(tmp / jpg, bytes(buf.tobytes()))
                if not ann:
                    continue
                data = encode_palette_png(idx.mask(sid, int(fi)))
                for folder in ("Annotations", "Annotations_unsupervised"):
                    put_file(tmp / folder / RESOLUTION / name / f"{fname}.png", data)
                if single and dset is not None:
                    pairs[dset].append(f"/{jpg} /Annotations/{RESOLUTION}/{name}/{fname}.png")
        for split, items in by_split.items():
            _lines(tmp, f"ImageSets/{idx.info.name}/{split}.txt", sorted(items))
        single_names = {n for n, sid in names.items() if int(n_objects.get(sid, 0)) == 1}
        for dset in DAVIS_SETS:
            _lines(tmp, f"ImageSets/2017/{dset}.txt", sorted(by_set[dset]))
            _lines(tmp, f"ImageSets/2016/{dset}.txt",
                   sorted(n for n in by_set[dset] if n in single_names))
            _lines(tmp, f"ImageSets/{RESOLUTION}/{dset}.txt", sorted(pairs[dset]))
        put_file(tmp / SEQUENCES_JSON,
                 (json.dumps(names, indent=1, sort_keys=True) + "\n").encode("utf-8"))
    return len(seqs)
