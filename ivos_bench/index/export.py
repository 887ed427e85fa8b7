"""Exports of an index (or a selection) to other tools' layouts; written atomically.

- DAVIS: :mod:`ivos_bench.index.davis_export` (what the official DAVIS tools read).
- COCO and YouTube-VIS: :mod:`ivos_bench.index.export_coco`.

:data:`EXPORTERS` holds one entry per ``vocab.EXPORT_FORMATS`` name.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple

from ivos_bench.errors import IvosError
from ivos_bench.index.davis_export import davis_name as davis_name  # re-exported
from ivos_bench.index.davis_export import export_davis
from ivos_bench.index.export_coco import export_coco, export_youtube_vis
from ivos_bench.index.selection import Selection
from ivos_bench.storage import AnyPath
from ivos_bench.vocab import EXPORT_FORMATS

if TYPE_CHECKING:
    from ivos_bench.index.api import Index


class Exporter(NamedTuple):
    """One export format: its writer (returns a count) and what the count counts."""

    write: Callable[..., int]
    counts: str


#: Export format (one per ``vocab.EXPORT_FORMATS`` entry) -> its exporter.
EXPORTERS: dict[str, Exporter] = {
    "davis": Exporter(export_davis, "sequences"),
    "coco": Exporter(export_coco, "annotations"),
    "youtube-vis": Exporter(export_youtube_vis, "videos"),
}


def export(idx: Index, to: str, out: str | AnyPath, selection: Selection | None = None, *,
           symlink: bool = False, force: bool = False, davis_train: Sequence[str] | None = None,
           davis_val: Sequence[str] | None = None, davis_frames: str = "annotated") -> int:
    """The exporter of ``to`` (:data:`EXPORTERS`) on ``idx``; returns what it counts.
    ``davis_*``: ``export_davis``'s ``train``, ``val`` and ``frames`` (davis only).
    ``idx``'s dataset may be in a store (frames are downloaded one by one); ``out`` is a
    local folder or a URI (one object per file)."""
    if to not in EXPORTERS:
        raise IvosError(f"unknown export format {to!r}; known: {', '.join(EXPORT_FORMATS)}")
    if to == "davis":
        return export_davis(idx, out, selection, symlink=symlink, force=force,
                            train=davis_train, val=davis_val, frames=davis_frames)
    return EXPORTERS[to].write(idx, out, selection, symlink=symlink, force=force)
