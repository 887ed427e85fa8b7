"""Per-sequence lookups over the index tables, built once per opened index (lazily).

:class:`Grouped` groups a table's rows by ``sequence_id`` once (one pandas ``groupby``)
and, on the first access to a sequence, sorts that sequence's rows by an integer key
(``frame_index``) so that a (sequence, key) look-up is a dict access plus a binary
search, not a boolean mask over the whole table. Positions are row positions in the
table (``iloc``); rows with equal keys keep their table order. Pure numpy/pandas, no I/O;
used by :mod:`ivos_bench.index.api`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

_EMPTY = np.zeros(0, np.int64)


class Grouped:
    """Rows of ``df`` per ``sequence_id``; ``key`` (an int column, or None) orders them
    within a sequence."""

    def __init__(self, df: pd.DataFrame, key: str | None = "frame_index") -> None:
        groups: dict[Any, Any] = (df.groupby("sequence_id", sort=False).indices
                                  if len(df) else {})
        self._groups: dict[str, NDArray[np.int64]] = {
            str(k): np.asarray(v, np.int64) for k, v in groups.items()}
        self._keys: NDArray[np.int64] | None = (
            None if key is None else df[key].to_numpy(np.int64, na_value=-1))
        self._sorted: dict[str, tuple[NDArray[np.int64], NDArray[np.int64]]] = {}

    def __contains__(self, seq: object) -> bool:
        return seq in self._groups

    def count(self, seq: str) -> int:
        """Rows of ``seq`` (0 when it has none)."""
        rows = self._groups.get(seq)
        return 0 if rows is None else len(rows)

    def rows(self, seq: str) -> NDArray[np.int64]:
        """Positions of ``seq``'s rows in table order (empty when it has none)."""
        return self._groups.get(seq, _EMPTY)

    def positions(self, seqs: list[str]) -> NDArray[np.int64]:
        """Positions of the rows of any of ``seqs``, in table order."""
        parts = [self._groups[s] for s in dict.fromkeys(seqs) if s in self._groups]
        if not parts:
            return _EMPTY
        return parts[0] if len(parts) == 1 else np.sort(np.concatenate(parts))

    def _by_key(self, seq: str) -> tuple[NDArray[np.int64], NDArray[np.int64]] | None:
        got = self._sorted.get(seq)
        if got is None:
            rows = self._groups.get(seq)
            if rows is None or self._keys is None:
                return None
            keys = self._keys[rows]
            if len(keys) > 1 and bool(np.any(keys[1:] < keys[:-1])):
                order = np.argsort(keys, kind="stable")
                rows, keys = rows[order], keys[order]
            got = (rows, keys)
            self._sorted[seq] = got  # one assignment: safe to race (same value)
        return got

    def last(self, seq: str, key: int) -> int | None:
        """Position of the last row of ``seq`` whose key is ``key``, or None."""
        got = self._by_key(seq)
        if got is None:
            return None
        rows, keys = got
        n = len(keys)
        if 0 <= key < n and keys[key] == key and (key + 1 == n or keys[key + 1] != key):
            return int(rows[key])  # the usual case: keys are 0..n-1
        i = int(np.searchsorted(keys, key, side="right")) - 1
        return int(rows[i]) if i >= 0 and keys[i] == key else None

    def all(self, seq: str, key: int) -> NDArray[np.int64]:
        """Positions of every row of ``seq`` whose key is ``key``, in table order."""
        got = self._by_key(seq)
        if got is None:
            return _EMPTY
        rows, keys = got
        lo = int(np.searchsorted(keys, key, side="left"))
        hi = int(np.searchsorted(keys, key, side="right"))
        return rows[lo:hi]

