"""One open index per worker process, keyed by its path (or URI) and dataset fingerprint.

Workers (local processes, Dask worker threads) open the index a task names once and share
it; an index rebuilt at the same path with other data has another fingerprint and is
opened afresh, never served stale. An index in a store is also keyed by the storage
options it was opened with (a digest of them), so other credentials open it afresh.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from ivos_bench.storage import StorePath, as_path, settings_token

_OPEN: dict[tuple[str, str, str], Any] = {}
_LOCK = threading.Lock()


def _key(path: str | Path | StorePath, fingerprint: str) -> tuple[str, str, str]:
    where = as_path(path)
    if isinstance(where, StorePath):
        return str(where), fingerprint, settings_token()
    return str(where.resolve()), fingerprint, ""


def open_index_cached(path: str | Path | StorePath) -> Any:
    """``ivos_bench.open_index(path)``, opened once per process for each fingerprint the
    index at ``path`` has had (read from its ``meta/info.json`` on every call)."""
    from ivos_bench import open_index
    from ivos_bench.index.schema import IndexInfo

    key = _key(path, IndexInfo.read(path).fingerprint)
    with _LOCK:
        if key not in _OPEN:
            _OPEN[key] = open_index(path)
        return _OPEN[key]


def share_index(idx: Any) -> None:
    """Make the already open ``idx`` the one :func:`open_index_cached` returns for its path
    and fingerprint (the in-process executor uses the caller's index)."""
    with _LOCK:
        _OPEN.setdefault(_key(idx.path, idx.info.fingerprint), idx)


def clear_index_cache() -> None:
    """Forget every open index (tests; a long-lived process that rebuilt many indexes)."""
    with _LOCK:
        _OPEN.clear()
