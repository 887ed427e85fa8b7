"""A loose frames folder: frames with the VIA file that annotates them, outside a dataset.

The frames are in the folder itself or in its ``frames/``; the VIA file is
``annotations.json``, else ``annotations.csv``, else the folder's only ``.json``/``.csv``
file (docs/annotations.md, ``ivos-bench validate``). Frames are the files
:func:`ivos_bench.layouts.raw.list_frames` takes.
"""

from __future__ import annotations

from ivos_bench.layouts.raw import DEFAULT_ANNOTATION, FRAMES_DIR, SESSION_FILE
from ivos_bench.storage import AnyPath

#: The VIA file names a loose frames folder is searched for, in this order.
ANNOTATION_NAMES = (DEFAULT_ANNOTATION, "annotations.csv")


def find_via(folder: AnyPath) -> AnyPath | None:
    """The VIA file of ``folder`` (see the module); None when there is none, or no
    ``annotations.*`` and several ``.json``/``.csv`` files."""
    for name in ANNOTATION_NAMES:
        if (folder / name).is_file():
            return folder / name
    cands = sorted(p for p in folder.iterdir() if p.is_file()
                   and p.suffix.lower() in (".json", ".csv") and p.name != SESSION_FILE)
    return cands[0] if len(cands) == 1 else None


def frames_dir(folder: AnyPath) -> AnyPath:
    """Where the frames of ``folder`` are: its ``frames/`` when there is one, else itself."""
    sub = folder / FRAMES_DIR
    return sub if sub.is_dir() else folder
