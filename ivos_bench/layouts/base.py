"""What every layout loader returns: the dataset's sequences and where their files are.

Loaders only list folders and read small metadata files (session.json, ImageSets); the
index build reads annotations, mask files and trajectories.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ivos_bench.annotations.schema import category_of as category_of
from ivos_bench.errors import IvosError
from ivos_bench.naming import natural_key as natural_key  # part of this module's API
from ivos_bench.storage import AnyPath


@dataclass
class SequenceSource:
    """One sequence as found on disk.

    ``frames`` are absolute paths sorted by name (frame index = position) with their byte
    sizes; ``width``/``height`` the size metadata states (None: read from the first frame);
    ``annotation_path`` a VIA file (raw layout) and ``mask_files`` frame index -> mask file
    (release, DAVIS, FBMS) whose pixel values are ``mask_kind``: ``binary`` (0 / 255 = the
    one object), ``semantic`` (release task instance ids), ``palette`` (DAVIS object ids)
    or ``fbms`` (region codes; ``extra["fbms_regions"]`` lists them, region 0 the background).
    ``meta_files`` are small files whose bytes enter the fingerprint (session.json).
    """

    sequence_id: str
    setting: str
    folder: AnyPath
    frames: list[AnyPath]
    frame_bytes: list[int]
    fps: float
    start_time_s: float = 0.0
    category: str | None = None
    instance: str | None = None
    transformation: str | None = None
    illumination: str | None = None
    task: str | None = None
    actor: str | None = None
    session: str | None = None
    group: str | None = None
    width: int | None = None
    height: int | None = None
    annotation_path: AnyPath | None = None
    mask_files: dict[int, AnyPath] = field(default_factory=dict)
    mask_kind: str | None = None
    waypoints_path: AnyPath | None = None
    trajectory_path: AnyPath | None = None
    joint_limits: list[list[float]] | None = None
    imagesets: list[str] = field(default_factory=list)
    meta_files: list[AnyPath] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    #: str(path) -> bytes of files the loader read already (the fingerprint hashes them)
    file_bytes: dict[str, bytes] = field(default_factory=dict)


@dataclass
class LoadedDataset:
    """A dataset folder read by a loader: ``layout`` raw|release|davis|fbms, sequences sorted by id,
    ``warnings`` (text, located) found while listing, ``meta_files`` dataset-level files
    for the fingerprint, ``semantic_ids`` (release) pixel value -> (category, instance)."""

    layout: str
    name: str
    root: AnyPath
    sequences: list[SequenceSource]
    warnings: list[str] = field(default_factory=list)
    meta_files: list[AnyPath] = field(default_factory=list)
    semantic_ids: dict[int, tuple[str, str | None]] = field(default_factory=dict)
    #: str(path) -> bytes of files the loader read already (the fingerprint hashes them)
    file_bytes: dict[str, bytes] = field(default_factory=dict)
    #: IVOS field -> the VIA region attribute it is read from (raw: dataset.json's
    #: ``attribute_map``; empty: the IVOS names)
    attribute_map: dict[str, str] = field(default_factory=dict)


def subdirs(folder: AnyPath) -> list[AnyPath]:
    """Visible sub-folders of ``folder`` sorted by name (none when it is missing)."""
    if not folder.is_dir():
        return []
    return sorted((p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")),
                  key=lambda p: p.name)


def match_masks(frames: list[AnyPath], mask_dir: AnyPath) -> dict[int, AnyPath]:
    """Frame index -> mask file (``.png`` in ``mask_dir`` named like the frame); a mask
    whose frame is missing is an IvosError."""
    by_stem = {p.stem: i for i, p in enumerate(frames)}
    out: dict[int, AnyPath] = {}
    if not mask_dir.is_dir():
        return out
    found: list[AnyPath] = list(mask_dir.iterdir())
    for m in sorted(found, key=lambda p: p.name):
        if m.name.startswith(".") or m.suffix.lower() != ".png":
            continue
        i = by_stem.get(m.stem)
        if i is None:
            raise IvosError(f"mask without a frame: no image {m.stem}.* beside it", file=m)
        out[i] = m
    return out
