"""Loaders of the three on-disk layouts (docs/data-layout.md) and their detection."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.vocab import LAYOUTS

if TYPE_CHECKING:
    from ivos_bench.layouts.base import LoadedDataset


def detect_layout(root: str | Path) -> str:
    """``raw``, ``release`` or ``davis`` for the dataset folder ``root`` (docs/data-layout.md).

    Raises InputUnreadable when ``root`` is missing or matches no layout.
    """
    from ivos_bench.layouts.raw import is_raw_root

    root = Path(root)
    if not root.is_dir():
        raise InputUnreadable("no such folder", file=root)
    if is_raw_root(root):
        return "raw"
    if (root / "Translation" / "Images").is_dir() or (root / "Tasks").is_dir() or any(
            (root / f / "Images").is_dir() for f in ("Scale", "Rotation")):
        return "release"
    if (root / "JPEGImages").is_dir() and (root / "Annotations").is_dir():
        return "davis"
    raise InputUnreadable("unknown layout: expected dataset.json (IVOS raw), Translation/Images "
                          "or Tasks/ (IVOS release) or JPEGImages/ + Annotations/ (DAVIS); "
                          "use --layout to say which", file=root)


def check_layout_name(layout: str) -> str:
    """Validate a ``--layout`` value."""
    if layout not in LAYOUTS:
        raise IvosError(f"unknown layout {layout!r}; known: {', '.join(LAYOUTS)}")
    return layout


def load_layout(root: str | Path, layout: str | None = None) -> LoadedDataset:
    """Detect (or take) the layout of ``root`` and list its sequences."""
    from ivos_bench.layouts.davis import load_davis
    from ivos_bench.layouts.raw import load_raw
    from ivos_bench.layouts.release import load_release

    name = detect_layout(root) if layout is None else check_layout_name(layout)
    loader = {"raw": load_raw, "release": load_release, "davis": load_davis}[name]
    return loader(root)
