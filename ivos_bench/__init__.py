"""ivos-bench: dataset toolkit and benchmark harness for IVOS.

Heavy submodules (numpy, torch, rerun) are never imported here, so that ``import
ivos_bench`` and the CLI start fast. Subpackages are imported where they are named:
``from ivos_bench import annotations`` (or ``harness``, ``viz``, ...) imports and gives
the subpackage, in any order. This module has no ``from __future__ import annotations``:
that statement binds the name ``annotations`` here, which would shadow the subpackage.
"""

from typing import Any

__all__ = ["IvosError", "__version__", "open_index"]

from ivos_bench.errors import IvosError
from ivos_bench.version import __version__


def open_index(path: Any) -> Any:
    """Open a unified index folder written by ``ivos-bench index`` (see docs/index-schema.md)."""
    from ivos_bench.index.api import open_index as _open_index

    return _open_index(path)
