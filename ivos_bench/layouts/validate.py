"""Find everything wrong with the VIA annotations of a folder or an IVOS raw dataset
(and with FBMS ground truth, through :mod:`ivos_bench.layouts.validate_fbms`).

:func:`validate_path` takes a VIA file, a loose frames folder with its VIA file
(:mod:`ivos_bench.layouts.frames_folder`), one session folder, or an IVOS raw dataset root
and returns every :class:`~ivos_bench.annotations.validate.Problem` found, each located by
file, frame and region. Sessions, their frames and annotation files are the ones the layout
gives (:mod:`ivos_bench.layouts.raw`, as ``ivos-bench index`` reads them); each VIA file is
checked by :func:`ivos_bench.annotations.validate.check_via_file`. Image sizes come from
image headers only (a JPEG's frame header, :mod:`ivos_bench.jpeg_header`; else Pillow's
lazy open).
"""

from __future__ import annotations

import json
from typing import Any

from PIL import Image

from ivos_bench.annotations.schema import merge_attribute_maps
from ivos_bench.annotations.validate import Problem, Report, SessionInfo, check_via_file
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.jpeg_header import HEAD_BYTES, jpeg_size
from ivos_bench.layouts import frames_folder
from ivos_bench.layouts.raw import (
    DATASET_FILE,
    SESSION_FILE,
    RawSession,
    SessionFolder,
    dataset_attribute_map,
    list_frames,
    misplaced_session_files,
    read_dataset_meta,
    read_session,
    read_session_folder,
    session_folders,
)
from ivos_bench.layouts.validate_fbms import fbms_sequences, validate_fbms
from ivos_bench.parallel import process_map
from ivos_bench.progress import progress_bar
from ivos_bench.storage import AnyPath, as_path, open_binary, read_head


def _image_sizes(rep: Report, folder: AnyPath, names: list[str]) -> dict[str, tuple[int, int]]:
    """(width, height) of each frame from its header: a JPEG's frame header read here,
    anything else (or anything unusual) by Pillow's lazy open, whose errors are reported."""
    sizes = {}
    for n in names:
        try:
            size = jpeg_size(read_head(folder / n, HEAD_BYTES))
            if size is None:
                with open_binary(folder / n) as fh, Image.open(fh) as im:  # the header only
                    size = (int(im.size[0]), int(im.size[1]))
            sizes[n] = size
        except (OSError, ValueError, SyntaxError) as exc:
            rep.add("error", "unreadable-image", f"cannot read the image header: {exc}",
                    folder / n, n)
    return sizes


def _validate_frames_folder(rep: Report, folder: AnyPath, checks: dict[str, Any]) -> None:
    via = frames_folder.find_via(folder)
    if via is None:
        raise InputUnreadable("no VIA file (annotations.json/.csv or a single .json/.csv) "
                              "in this folder", file=folder)
    frames_dir = frames_folder.frames_dir(folder)
    names = [p.name for p in list_frames(frames_dir)[0]]
    sizes = _image_sizes(rep, frames_dir, names)
    rep.problems.extend(check_via_file(via, frames=names, sizes=sizes, **checks))


def _int_field(rep: Report, path: AnyPath, meta: dict[str, Any], name: str) -> int | None:
    v = meta.get(name)
    if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
        rep.add("error", "session-field", f"session.json field {name!r} must be a positive "
                f"integer, got {json.dumps(v)}", path)
        return None
    return v


def _check_placement(rep: Report, s: RawSession) -> None:
    """``session.json`` against what the session's folder path says."""
    if s.meta.get("kind") != s.kind:
        rep.add("error", "session-field", f"session.json kind {s.meta.get('kind')!r} but the "
                f"folder is a {s.kind} session", s.meta_file)
    for name, value in s.path_fields.items():
        if name in s.meta and s.meta[name] != value:
            rep.add("error", "session-field", f"session.json {name} {s.meta[name]!r} does not "
                    f"match the folder {value!r}", s.meta_file)


def _validate_session(rep: Report, s: SessionFolder, dataset_fps: float | None,
                      checks: dict[str, Any]) -> None:
    """One session; a dataset's session (RawSession) is also checked against its path."""
    meta, sj = s.meta, s.meta_file
    width = _int_field(rep, sj, meta, "width")
    height = _int_field(rep, sj, meta, "height")
    fps = meta.get("fps", dataset_fps)
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not fps > 0:
        rep.add("error", "session-field", f"session.json field 'fps' must be a positive "
                f"number, got {json.dumps(fps)}", sj)
        fps = None
    if isinstance(s, RawSession):
        _check_placement(rep, s)
    frames = [p.name for p in s.frames]
    if not s.frames_dir.is_dir():
        rep.add("error", "no-frames", "session has no frames/ folder", s.path)
    n = meta.get("num_frames")
    if isinstance(n, int) and not isinstance(n, bool) and n != len(frames):
        rep.add("error", "frame-count", f"session.json says {n} frames, frames/ has "
                f"{len(frames)}", sj)
    sizes = _image_sizes(rep, s.frames_dir, frames) if frames else {}
    if width is not None and height is not None:
        for name, (w, h) in sizes.items():
            if (w, h) != (width, height):
                rep.add("error", "image-size", f"image is {w}x{h}, session.json says "
                        f"{width}x{height}", s.frames_dir / name, name)
    if s.annotation_path is None:
        rep.add("warning", "no-annotations",
                f"session has no annotation file {s.annotation_name!r}", s.path)
        return
    instance = meta.get("instance")
    info = SessionInfo(fps=float(fps) if fps else None,
                       size=(width, height) if width and height else None,
                       instance=instance if meta.get("kind") == "teaching"
                       and isinstance(instance, str) else None)
    rep.problems.extend(check_via_file(s.annotation_path, frames=frames, sizes=sizes,
                                       session=info, **checks))


def _session_error(rep: Report, folder: AnyPath, exc: IvosError) -> None:
    code = "unreadable" if isinstance(exc, InputUnreadable) else "session-field"
    rep.add_error(exc, code, folder / SESSION_FILE)


def _validate_dataset(rep: Report, root: AnyPath, progress: bool, checks: dict[str, Any],
                      workers: int) -> None:
    try:
        info = read_dataset_meta(root)
    except IvosError as exc:
        rep.add_error(exc, "unreadable", root / DATASET_FILE)
        return
    try:  # dataset.json's attribute map, the command line's entries winning
        amap = merge_attribute_maps(dataset_attribute_map(root, info),
                                    checks["attribute_map"] or {})
    except IvosError as exc:
        rep.add_error(exc, "attribute-map", root / DATASET_FILE)
        return
    checks = {**checks, "attribute_map": amap}
    fps = info.get("fps")
    dataset_fps = fps if isinstance(fps, (int, float)) else None
    folders = session_folders(root)
    if not folders:
        rep.add("warning", "no-sessions", "dataset has no sessions (teaching/*/*/*/* or "
                "tasks/*/*/* folders with a session.json)", root)
    for sj in misplaced_session_files(root):
        rep.add("warning", "session-path", "session.json is in no session folder "
                "(teaching/<category>/<instance>/<transformation>/<illumination> or "
                "tasks/<task>/<actor>/<session>): it is ignored", sj)
    jobs = [(root, folder, kind, dataset_fps, checks) for folder, kind in folders]
    with process_map(validate_session_job, jobs, workers, _PRELOAD) as found:
        for problems in progress_bar(found, total=len(jobs), desc="validate", unit="session",
                                     show=progress):
            rep.problems.extend(problems)


#: Imported once by the forkserver of ``validate --workers``.
_PRELOAD = ["ivos_bench.layouts.validate"]


def validate_session_job(job: tuple[AnyPath, AnyPath, str, float | None, dict[str, Any]]
                         ) -> list[Problem]:
    """The problems of one session of a raw dataset: ``(root, folder, kind, dataset fps,
    checks)`` (a module-level function, for worker processes)."""
    root, folder, kind, dataset_fps, checks = job
    rep = Report()
    try:
        session = read_session(root, folder, kind)
    except IvosError as exc:
        _session_error(rep, folder, exc)
    else:
        _validate_session(rep, session, dataset_fps, checks)
    return rep.problems


def validate_path(path: str | AnyPath, *, progress: bool = False, schema: str = "auto",
                  attribute_map: dict[str, str] | None = None,
                  workers: int = 1) -> list[Problem]:
    """Every problem in a VIA file, a frames folder with a VIA file, one session folder
    (``session.json``), an IVOS raw dataset root (``dataset.json``), or FBMS ground truth
    (a dataset root, a sequence folder or its ``Def.dat``:
    :mod:`ivos_bench.layouts.validate_fbms`). Raises
    InputUnreadable when ``path`` does not exist or is a folder holding none of these;
    problems in files below it are reported, never raised. ``progress`` shows a tqdm bar
    over a dataset's sessions (stderr). ``schema`` and ``attribute_map``: as for
    :func:`~ivos_bench.annotations.validate.check_via_file`; a dataset's
    ``dataset.json`` ``attribute_map`` applies too, ``attribute_map`` winning field by
    field (a bad one in dataset.json: an ``attribute-map`` error). ``workers`` processes
    check a dataset's sessions (the problems and their order do not depend on it)."""
    path = as_path(path)
    rep = Report()
    checks: dict[str, Any] = {"schema": schema, "attribute_map": attribute_map}
    raw = path.is_dir() and ((path / DATASET_FILE).is_file() or (path / SESSION_FILE).is_file())
    fbms = None if raw else fbms_sequences(path)  # IVOS raw folders first
    if fbms is not None:
        validate_fbms(rep, fbms)
    elif path.is_file():
        rep.problems.extend(check_via_file(path, **checks))
    elif path.is_dir():
        if (path / DATASET_FILE).is_file():
            _validate_dataset(rep, path, progress, checks, workers)
        elif (path / SESSION_FILE).is_file():
            try:
                session = read_session_folder(path)
            except IvosError as exc:
                _session_error(rep, path, exc)
            else:
                _validate_session(rep, session, None, checks)
        else:
            _validate_frames_folder(rep, path, checks)
    else:
        raise InputUnreadable("no such file or folder", file=path)
    return rep.problems
