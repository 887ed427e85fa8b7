"""Per-object statistics of a per-frame score: mean, recall and decay (DAVIS ``db_statistics``)."""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

N_BINS = 4


def decay_bins(n: int) -> list[tuple[int, int]]:
    """The 4 decay bins of an n-frame series as inclusive (first, last) frame positions.

    Edges are ``round(linspace(1, n, 5)) - 1`` (halves rounded up), kept as full integers:
    the official code casts them to uint8, which wraps from n = 256 on.
    """
    if n <= 0:
        return []
    edges = (np.round(np.linspace(1, n, N_BINS + 1) + 1e-10) - 1).astype(np.int64)
    return [(int(edges[i]), int(edges[i + 1])) for i in range(N_BINS)]


def statistics(values: Sequence[float] | NDArray[np.floating]) -> tuple[float, float, float]:
    """(mean, recall, decay) of one object's per-frame scores in frame order.

    mean ignores NaN; recall = fraction of frames with a value > 0.5; decay = mean of the
    first bin minus mean of the last bin of :func:`decay_bins` (neighbouring bins share
    their end frames). An empty series gives (nan, nan, nan).
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    if v.size == 0:
        return float("nan"), float("nan"), float("nan")
    bins = decay_bins(v.size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=RuntimeWarning)
        mean = float(np.nanmean(v))
        recall = float(np.mean(v > 0.5))
        first, last = bins[0], bins[-1]
        decay = float(np.nanmean(v[first[0]:first[1] + 1]) - np.nanmean(v[last[0]:last[1] + 1]))
    return mean, recall, decay
