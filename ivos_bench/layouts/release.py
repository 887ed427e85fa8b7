"""The IVOS release layout (docs/data-layout.md §2).

``<Transformation>/Images/<instance>/<frame>`` with ``.../Masks/<instance>/<stem>.png``
(0/255, 255 = the instance): sequence ``<Transformation>/<instance>``, setting teaching.
``Tasks/<group>/Images/<task>/*`` with ``Tasks/<group>/Masks_Semantic/<task>/<stem>.png``
(instance ids): sequence ``Tasks/<group>/<task>``, setting task, task = the folder name,
actor = the group when it is ``Human``/``Robot`` (any case). The release states no frame
rate: :data:`DEFAULT_FPS` is used.
"""

from __future__ import annotations

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.layouts.base import (
    LoadedDataset,
    SequenceSource,
    category_of,
    match_masks,
    natural_key,
    subdirs,
)
from ivos_bench.layouts.raw import list_frames
from ivos_bench.storage import AnyPath, as_path

DEFAULT_FPS = 30.0
#: Release folder -> transformation value.
TRANSFORMATIONS = {"Translation": "translation", "Scale": "scale", "Rotation": "rotation"}
#: Semantic id ranges of the task masks: category -> (first id, last id), inclusive.
SEMANTIC_RANGES = {"bottle": (3, 6), "bowl": (7, 11), "mug": (12, 18)}
#: Task group folder names that name the actor (``Tasks/Human/...``, ``Tasks/Robot/...``).
ACTORS = ("human", "robot")


def semantic_id_map(instances: list[str]) -> dict[int, tuple[str, str | None]]:
    """Semantic id -> (category, instance): the k-th instance of a category (natural sort)
    gets the k-th id of its range; ids of a range with no known instance get None."""
    out: dict[int, tuple[str, str | None]] = {}
    for cat, (lo, hi) in SEMANTIC_RANGES.items():
        known = sorted({i for i in instances if category_of(i) == cat}, key=natural_key)
        for k, sid in enumerate(range(lo, hi + 1)):
            out[sid] = (cat, known[k] if k < len(known) else None)
    return out


def is_release_root(root: AnyPath) -> bool:
    """True when ``root`` has the IVOS release's ``Translation/Images``, ``Tasks/`` or a
    ``Scale``/``Rotation`` ``Images`` folder."""
    return (root / "Translation" / "Images").is_dir() or (root / "Tasks").is_dir() or any(
        (root / f / "Images").is_dir() for f in ("Scale", "Rotation"))


def load_release(root: str | AnyPath) -> LoadedDataset:
    """Read a release dataset's structure (lists folders only)."""
    root = as_path(root)
    if not root.is_dir():
        raise InputUnreadable("no such folder", file=root)
    seqs: list[SequenceSource] = []
    warnings: list[str] = []
    instances: list[str] = []
    for folder, transformation in TRANSFORMATIONS.items():
        for img_dir in subdirs(root / folder / "Images"):
            frames, sizes = list_frames(img_dir)
            inst = img_dir.name
            instances.append(inst)
            mask_dir = root / folder / "Masks" / inst
            if not frames:
                warnings.append(f"{img_dir}: no frames")
            seqs.append(SequenceSource(
                sequence_id=f"{folder}/{inst}", setting="teaching", folder=img_dir,
                frames=frames, frame_bytes=sizes, fps=DEFAULT_FPS, category=category_of(inst),
                instance=inst, transformation=transformation,
                mask_files=match_masks(frames, mask_dir), mask_kind="binary"))
        masks_root = root / folder / "Masks"
        for m in subdirs(masks_root):
            if not (root / folder / "Images" / m.name).is_dir():
                raise IvosError(f"masks without frames: no folder {folder}/Images/{m.name}", file=m)
    for group in subdirs(root / "Tasks"):
        for img_dir in subdirs(group / "Images"):
            frames, sizes = list_frames(img_dir)
            mask_dir = group / "Masks_Semantic" / img_dir.name
            seqs.append(SequenceSource(
                sequence_id=f"Tasks/{group.name}/{img_dir.name}", setting="task",
                folder=img_dir, frames=frames, frame_bytes=sizes, fps=DEFAULT_FPS,
                task=img_dir.name, group=group.name,
                actor=group.name.lower() if group.name.lower() in ACTORS else None,
                mask_files=match_masks(frames, mask_dir), mask_kind="semantic"))
        for m in subdirs(group / "Masks_Semantic"):
            if not (group / "Images" / m.name).is_dir():
                raise IvosError(f"masks without frames: no folder Images/{m.name}", file=m)
    seqs.sort(key=lambda s: s.sequence_id)
    if not seqs:
        raise InputUnreadable("no sequences: expected Translation/Images/<instance>/ or "
                              "Tasks/<group>/Images/<task>/", file=root)
    return LoadedDataset(layout="release", name=root.name, root=root, sequences=seqs,
                         warnings=warnings, semantic_ids=semantic_id_map(instances))
