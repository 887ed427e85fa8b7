"""Where the project's shipped data folders are: ``splits/`` and ``leaderboard/``.

In a checkout (and an editable install) they sit beside the ``ivos_bench`` package; a
wheel installs them to ``<prefix>/share/ivos-bench/<name>`` (pyproject ``data-files``).
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

from ivos_bench.errors import IvosError

#: The data folders the project ships.
DATA_FOLDERS = ("splits", "leaderboard")
#: The checkout (or editable install) root: the folder holding the ``ivos_bench`` package.
CHECKOUT_ROOT = Path(__file__).resolve().parents[1]


def data_dir(name: str) -> Path:
    """The shipped data folder ``name`` (one of :data:`DATA_FOLDERS`)."""
    if name not in DATA_FOLDERS:
        raise ValueError(f"unknown data folder {name!r}")
    candidates = [CHECKOUT_ROOT / name]
    for prefix in dict.fromkeys([sysconfig.get_paths()["data"], sys.prefix]):
        candidates.append(Path(prefix) / "share" / "ivos-bench" / name)
    for path in candidates:
        if path.is_dir():
            return path
    raise IvosError(f"the shipped {name}/ folder is missing (looked in "
                    f"{', '.join(str(p) for p in candidates)}); reinstall ivos-bench")
