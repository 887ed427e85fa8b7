"""Find everything wrong with FBMS ground truth (docs/data-layout.md §4).

:func:`fbms_sequences` says which FBMS sequences a path names (a dataset root with
``Trainingset/``/``Testset/``, one sequence folder with ``GroundTruth/``, or its
``*Def.dat``); :func:`validate_fbms` reports, per sequence, what the loader
(:mod:`ivos_bench.layouts.fbms`) finds (a Def.dat that does not parse, a labelled frame
whose ground-truth file is missing, frame numbers past the frames, counts that disagree)
and what the images hold (unreadable, a size that is not the frames', codes that are no
region of the Def.dat), each located by file and line.
"""

from __future__ import annotations

import numpy as np
from PIL import Image

from ivos_bench.annotations.validate import Report
from ivos_bench.errors import IvosError
from ivos_bench.layouts import fbms
from ivos_bench.masks import read_region_values
from ivos_bench.storage import AnyPath, open_binary


def fbms_sequences(path: AnyPath) -> list[tuple[AnyPath, str, str]] | None:
    """(sequence folder, group, split) of the FBMS sequences ``path`` names; None when it
    names none. A sequence given alone takes its set from its parent folder's name (none:
    group and split empty)."""
    if path.is_file() and path.name.endswith("Def.dat") and path.parent.name == fbms.GT_DIR:
        path = path.parent.parent
    elif not path.is_dir():
        return None
    if fbms.is_fbms_root(path):
        return fbms.sequence_folders(path)
    if (path / fbms.GT_DIR).is_dir():
        group, split = fbms.SETS.get(path.parent.name.lower(), ("", ""))
        return [(path, group, split)]
    return None


def _frame_size(rep: Report, frame: AnyPath) -> tuple[int, int] | None:
    try:
        with open_binary(frame) as fh, Image.open(fh) as im:  # lazy: the header only
            return int(im.size[0]), int(im.size[1])
    except (OSError, ValueError, SyntaxError) as exc:
        rep.add("error", "unreadable-image", f"cannot read the image header: {exc}", frame)
        return None


def _check_images(rep: Report, source: fbms.SequenceSource, regions: tuple[int, ...]) -> None:
    size = _frame_size(rep, source.frames[0]) if source.frames else None
    known = set(regions)
    for index, gt in sorted(source.mask_files.items()):
        frame = source.frames[index].name
        try:
            codes = read_region_values(gt)
        except IvosError as exc:
            rep.add("error", "unreadable-gt", exc.message, gt, frame)
            continue
        h, w = codes.shape
        if size is not None and (w, h) != size:
            rep.add("error", "gt-size", f"ground truth is {w}x{h}, its frame {size[0]}x"
                    f"{size[1]}", gt, frame)
        unknown = sorted({int(v) for v in np.unique(codes)} - known)
        if unknown:
            more = f" and {len(unknown) - 8} more" if len(unknown) > 8 else ""
            rep.add("warning", "gt-code", f"codes {unknown[:8]}{more} are no region of the "
                    f"Def.dat (regions {list(regions)}): read as background", gt, frame)


def validate_fbms(rep: Report, sequences: list[tuple[AnyPath, str, str]]) -> None:
    """Add every problem of the FBMS ``sequences`` to ``rep`` (never raises for them)."""
    seen: dict[str, AnyPath] = {}
    for seq_dir, group, split in sequences:
        if seq_dir.name in seen:
            rep.add("error", "duplicate-sequence", f"sequence {seq_dir.name!r} is also in "
                    f"{seen[seq_dir.name]}", seq_dir)
        seen.setdefault(seq_dir.name, seq_dir)
        try:
            source, d, issues = fbms.read_sequence(seq_dir, group, split)
        except IvosError as exc:
            where = exc.location.file if exc.location and exc.location.file else str(seq_dir)
            rep.add_error(exc, "def-file" if where.endswith("Def.dat") else "sequence", where)
            continue
        for i in issues:
            rep.add(i.severity, i.code, i.message, i.file, line=i.line)
        if d is not None:
            _check_images(rep, source, d.regions)
