"""The IVOS raw (curator) layout: one folder per recording session (docs/data-layout.md §1).

This module is the one place that says what a raw dataset is: its ``dataset.json``, which
folders are sessions (:func:`session_folders`), which files are frames (:func:`list_frames`)
and which file is a session's annotation file (:func:`read_session_folder`).
``find_sessions(root)`` lists the sessions with their ``session.json`` and files; it only
reads ``dataset.json``/``session.json`` and lists folders, never an image or annotation.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.jsonfile import read_json_object_bytes
from ivos_bench.storage import AnyPath, StorePath, as_path, relative

if TYPE_CHECKING:
    from ivos_bench.layouts.base import LoadedDataset

#: Frame file extensions read from ``frames/`` (compared lower-case).
FRAME_EXTENSIONS = (".jpg", ".jpeg", ".png")
DEFAULT_ANNOTATION = "annotations.json"
DATASET_FILE = "dataset.json"
SESSION_FILE = "session.json"
FRAMES_DIR = "frames"
#: Where session folders lie below the root, by kind.
_SESSION_GLOBS = (("teaching", "teaching/*/*/*/*"), ("task", "tasks/*/*/*"))


@dataclass(kw_only=True)
class SessionFolder:
    """One session folder as the layout reads it, wherever it lies.

    ``meta`` is the parsed ``session.json``; ``frames`` the frame files of ``frames/`` sorted
    by name (frame index = position), ``frame_bytes`` their sizes in bytes;
    ``annotation_name`` the annotation file ``session.json`` names (default
    ``annotations.json``); the paths are None when the file is absent.
    """

    path: AnyPath
    meta: dict[str, Any]
    frames: list[AnyPath]
    frame_bytes: list[int]
    annotation_name: str
    annotation_path: AnyPath | None
    waypoints_path: AnyPath | None
    trajectory_path: AnyPath | None
    #: the bytes of session.json as read (the fingerprint hashes them: no second read)
    meta_bytes: bytes | None = None

    @property
    def meta_file(self) -> AnyPath:
        """The session's ``session.json``."""
        return self.path / SESSION_FILE

    @property
    def frames_dir(self) -> AnyPath:
        """The session's ``frames/`` folder (it may be missing)."""
        return self.path / FRAMES_DIR


@dataclass(kw_only=True)
class RawSession(SessionFolder):
    """A session of a raw dataset.

    ``sequence_id`` is the folder relative to the root (``teaching/<cat>/<inst>/<transf>/<illum>``
    or ``tasks/<task>/<actor>/<session>``); ``kind`` ``teaching`` or ``task`` (from the path).
    """

    sequence_id: str
    kind: str

    @property
    def path_fields(self) -> dict[str, str]:
        """The fields the folder path states (category/instance/... or task/actor/session)."""
        parts = self.sequence_id.split("/")
        if self.kind == "teaching":
            return dict(zip(("category", "instance", "transformation", "illumination"), parts[1:],
                            strict=True))
        return dict(zip(("task", "actor", "session"), parts[1:], strict=True))


def is_raw_root(root: AnyPath) -> bool:
    """True when ``root/dataset.json`` says ``"layout": "ivos-raw"``."""
    path = root / DATASET_FILE
    if not path.is_file():
        return False
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and data.get("layout") == "ivos-raw"


def read_dataset_meta(root: str | AnyPath) -> dict[str, Any]:
    """The parsed ``ROOT/dataset.json`` of a raw dataset."""
    return _dataset_meta(as_path(root))[0]


def _dataset_meta(root: AnyPath) -> tuple[dict[str, Any], bytes]:
    data, raw = read_json_object_bytes(root / DATASET_FILE)
    if data.get("layout") != "ivos-raw":
        raise IvosError(f'"layout" must be "ivos-raw", not {data.get("layout")!r}',
                        file=root / DATASET_FILE)
    return data, raw


def dataset_attribute_map(root: AnyPath, meta: dict[str, Any]) -> dict[str, str]:
    """The ``"attribute_map"`` of a raw dataset's ``dataset.json`` (``meta``): IVOS field ->
    the VIA region attribute it is read from; ``{}`` when absent. A bad one raises
    IvosError naming ``dataset.json`` and the entry."""
    from ivos_bench.annotations.schema import parse_attribute_map

    return parse_attribute_map(meta.get("attribute_map"), what='"attribute_map"',
                               file=root / DATASET_FILE)


def list_frames(folder: AnyPath) -> tuple[list[AnyPath], list[int]]:
    """Frame files of ``folder`` sorted by name, and their byte sizes. Missing folder: empty."""
    entries: list[tuple[str, int]] = []
    if isinstance(folder, StorePath):  # answered from the dataset's listing when it has one
        if not folder.is_dir():
            return [], []
        for p in folder.iterdir():
            if (not p.name.startswith(".") and p.suffix.lower() in FRAME_EXTENSIONS
                    and p.is_file()):
                entries.append((p.name, p.stat().st_size))
    else:
        try:
            with os.scandir(folder) as it:
                for entry in it:
                    if entry.name.startswith("."):
                        continue
                    if (os.path.splitext(entry.name)[1].lower() in FRAME_EXTENSIONS
                            and entry.is_file()):
                        entries.append((entry.name, entry.stat().st_size))
        except FileNotFoundError:
            return [], []
    entries.sort()
    return [folder / n for n, _ in entries], [s for _, s in entries]


def read_session_folder(folder: AnyPath) -> SessionFolder:
    """The session in ``folder``, not placed in a dataset.

    Raises InputUnreadable (file, line, column) for an unreadable ``session.json``, IvosError
    naming it when it is not an object or its ``annotation`` is not a plain file name.
    """
    meta, meta_bytes = read_json_object_bytes(folder / SESSION_FILE)
    frames, sizes = list_frames(folder / FRAMES_DIR)
    ann_name = meta.get("annotation", DEFAULT_ANNOTATION)
    if not isinstance(ann_name, str) or not ann_name or "/" in ann_name or "\\" in ann_name:
        raise IvosError(f'"annotation" must be a file name, not {ann_name!r}',
                        file=folder / SESSION_FILE)
    ann = folder / ann_name
    wp = folder / "waypoints.csv"
    tr = folder / "trajectory.csv"
    return SessionFolder(path=folder, meta=meta, frames=frames, frame_bytes=sizes,
                         annotation_name=ann_name,
                         annotation_path=ann if ann.is_file() else None,
                         waypoints_path=wp if wp.is_file() else None,
                         trajectory_path=tr if tr.is_file() else None,
                         meta_bytes=meta_bytes)


def read_session(root: AnyPath, folder: AnyPath, kind: str) -> RawSession:
    """The session in ``folder`` of the dataset ``root``, of ``kind`` (as
    :func:`session_folders` gives them); raises as :func:`read_session_folder`."""
    found = read_session_folder(folder)
    return RawSession(**vars(found), sequence_id=relative(folder, root), kind=kind)


def session_folders(root: AnyPath) -> list[tuple[AnyPath, str]]:
    """``(folder, kind)`` of every session below ``root``, sorted by sequence id (nothing is
    read). A session is a folder ``teaching/*/*/*/*`` (kind ``teaching``) or ``tasks/*/*/*``
    (kind ``task``) holding ``session.json``, none of whose names starts with ``.``
    (hidden folders, such as the staging folder of a recording, are no sessions)."""
    found = [(meta_path.parent, kind) for kind, pattern in _SESSION_GLOBS
             for meta_path in root.glob(f"{pattern}/{SESSION_FILE}")
             if not any(p.startswith(".") for p in relative(meta_path.parent, root).split("/"))]
    return sorted(found, key=lambda fk: relative(fk[0], root))


def misplaced_session_files(root: AnyPath) -> list[AnyPath]:
    """The ``session.json`` files below ``root`` that are in no session folder (at another
    depth, or outside ``teaching/`` and ``tasks/``): :func:`find_sessions` ignores them."""
    placed = {folder for folder, _ in session_folders(root)}
    return sorted(p for p in root.glob(f"*/**/{SESSION_FILE}") if p.parent not in placed)


def find_sessions(root: str | AnyPath, *, checked: bool = False) -> list[RawSession]:
    """Every session of a raw dataset (:func:`session_folders`), sorted by sequence id.

    Raises InputUnreadable when ``root`` is not a raw dataset, IvosError (naming the file)
    for an unreadable ``session.json``. ``checked``: the caller has read ``dataset.json``
    with :func:`read_dataset_meta` already (it is not read again).
    """
    root = as_path(root)
    if not root.is_dir():
        raise InputUnreadable("no such folder", file=root)
    if not (root / DATASET_FILE).is_file():
        raise InputUnreadable(f"not an IVOS raw dataset: no {DATASET_FILE}", file=root)
    if not checked:
        read_dataset_meta(root)
    return [read_session(root, folder, kind) for folder, kind in session_folders(root)]


def session_problems(session: RawSession) -> list[str]:
    """Inconsistencies between a session's folder, ``session.json`` and files (warnings)."""
    problems: list[str] = []
    meta = session.meta
    want_kind = session.kind
    if meta.get("kind") not in (None, want_kind):
        problems.append(f'"kind" is {meta.get("kind")!r} but the folder is a {want_kind} session')
    for key, value in session.path_fields.items():
        if key in meta and meta[key] != value:
            problems.append(f'"{key}" is {meta[key]!r} but the folder says {value!r}')
    n = meta.get("num_frames")
    if isinstance(n, int) and n != len(session.frames):
        problems.append(f'"num_frames" is {n} but frames/ holds {len(session.frames)} frames')
    if not session.frames:
        problems.append("frames/ holds no frames")
    if session.annotation_path is None:
        problems.append(f"no annotation file {session.annotation_name}")
    return problems


def _fps(value: Any, default: Any, file: AnyPath) -> float:
    fps = value if value is not None else default
    if fps is None:
        raise IvosError('no "fps": session.json or dataset.json must state the frame rate',
                        file=file)
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not fps > 0:
        raise IvosError(f'"fps" must be a positive number, not {fps!r}', file=file)
    return float(fps)


def _size(meta: dict[str, Any], key: str, file: AnyPath) -> int | None:
    v = meta.get(key)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
        raise IvosError(f'"{key}" must be a positive integer, not {v!r}', file=file)
    return v


def load_raw(root: str | AnyPath) -> LoadedDataset:
    """Read a raw dataset's structure into :class:`LoadedDataset` (no annotation parsing)."""
    from ivos_bench.layouts.base import LoadedDataset, SequenceSource

    root = as_path(root)
    if not root.is_dir():
        raise InputUnreadable("no such folder", file=root)
    if not (root / DATASET_FILE).is_file():
        raise InputUnreadable(f"not an IVOS raw dataset: no {DATASET_FILE}", file=root)
    dmeta, dmeta_bytes = _dataset_meta(root)
    sessions = find_sessions(root, checked=True)
    warnings: list[str] = []
    seqs: list[SequenceSource] = []
    for s in sessions:
        meta_file = s.meta_file
        stated = s.meta.get("num_frames")
        if isinstance(stated, int) and stated > len(s.frames):
            raise IvosError(f"frames missing on disk: num_frames is {stated} but "
                            f"{s.path / 'frames'} holds {len(s.frames)}", file=meta_file)
        warnings.extend(f"{meta_file}: {p}" for p in session_problems(s))
        pf = s.path_fields
        robot = s.meta.get("robot") if isinstance(s.meta.get("robot"), dict) else None
        limits = robot.get("joint_limits_rad") if robot else None
        start = s.meta.get("start_time_s", 0.0)
        if isinstance(start, bool) or not isinstance(start, int | float):
            raise IvosError(f'"start_time_s" must be a number, not {start!r}', file=meta_file)
        seqs.append(SequenceSource(
            sequence_id=s.sequence_id, setting=s.kind, folder=s.path, frames=s.frames,
            frame_bytes=s.frame_bytes, fps=_fps(s.meta.get("fps"), dmeta.get("fps"), meta_file),
            start_time_s=float(start), width=_size(s.meta, "width", meta_file),
            height=_size(s.meta, "height", meta_file), annotation_path=s.annotation_path,
            waypoints_path=s.waypoints_path, trajectory_path=s.trajectory_path,
            joint_limits=limits, meta_files=[meta_file],
            file_bytes={} if s.meta_bytes is None else {str(meta_file): s.meta_bytes},
            extra={"objects": s.meta.get("objects"), "manipulated": s.meta.get("manipulated")},
            category=pf.get("category"), instance=pf.get("instance"),
            transformation=pf.get("transformation"), illumination=pf.get("illumination"),
            task=pf.get("task"), actor=pf.get("actor"), session=pf.get("session")))
    if not seqs:
        warnings.append(f"{root}: no sessions found under teaching/ or tasks/")
    name = dmeta.get("name") if isinstance(dmeta.get("name"), str) else root.name
    return LoadedDataset(layout="raw", name=str(name), root=root, sequences=seqs,
                         warnings=warnings, meta_files=[root / DATASET_FILE],
                         file_bytes={str(root / DATASET_FILE): dmeta_bytes},
                         attribute_map=dataset_attribute_map(root, dmeta))
