"""Loaders of the on-disk layouts (docs/data-layout.md) and their detection.

Each layout module owns its format: a ``is_<name>_root(root)`` test and a
``load_<name>(root) -> LoadedDataset``; :data:`LAYOUT_MODULES` lists them in the order
detection tries them. Adding a layout: its module, its name in ``ivos_bench.vocab.LAYOUTS``
and one entry here (tests/layouts/ checks that they agree).
"""

from __future__ import annotations

from collections.abc import Callable

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.layouts import davis, fbms, raw, release
from ivos_bench.layouts.base import LoadedDataset
from ivos_bench.storage import AnyPath, as_path
from ivos_bench.vocab import LAYOUTS

#: Layout name -> (detection, loader), in the order :func:`detect_layout` tries them.
LAYOUT_MODULES: dict[str, tuple[Callable[[AnyPath], bool],
                               Callable[[str | AnyPath], LoadedDataset]]] = {
    "raw": (raw.is_raw_root, raw.load_raw),
    "release": (release.is_release_root, release.load_release),
    "davis": (davis.is_davis_root, davis.load_davis),
    "fbms": (fbms.is_fbms_root, fbms.load_fbms),
}


def detect_layout(root: str | AnyPath) -> str:
    """The name of the layout of the dataset folder ``root`` (docs/data-layout.md).

    Raises InputUnreadable when ``root`` is missing or matches no layout.
    """
    root = as_path(root)
    if not root.is_dir():
        raise InputUnreadable("no such folder", file=root)
    for name, (detect, _) in LAYOUT_MODULES.items():
        if detect(root):
            return name
    raise InputUnreadable("unknown layout: expected dataset.json (IVOS raw), Translation/Images "
                          "or Tasks/ (IVOS release), JPEGImages/ + Annotations/ (DAVIS) or "
                          "Trainingset/ or Testset/ (FBMS); use --layout to say which", file=root)


def check_layout_name(layout: str) -> str:
    """Validate a ``--layout`` value."""
    if layout not in LAYOUTS:
        raise IvosError(f"unknown layout {layout!r}; known: {', '.join(LAYOUTS)}")
    return layout


def load_layout(root: str | AnyPath, layout: str | None = None) -> LoadedDataset:
    """Detect (or take) the layout of ``root`` and list its sequences."""
    name = detect_layout(root) if layout is None else check_layout_name(layout)
    return LAYOUT_MODULES[name][1](root)
