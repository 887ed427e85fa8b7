"""Region similarity J (Jaccard index) and pixel precision/recall of binary masks."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ivos_bench.metrics._arrays import as_masks


def jaccard(gt: NDArray[np.generic], pred: NDArray[np.generic],
            void: NDArray[np.generic] | None = None) -> float:
    """J = |S ∩ G| / |S ∪ G| over the non-void pixels; 1.0 when the union is empty.

    ``gt``, ``pred`` and ``void`` are (H, W) arrays, non-zero = inside (as the DAVIS
    ``db_eval_iou``: void pixels count in neither intersection nor union).
    """
    g, p, v = as_masks(gt, pred, void)
    if v is not None:
        keep = ~v
        g = g & keep
        p = p & keep
    union = np.count_nonzero(g | p)
    if union == 0:
        return 1.0
    return np.count_nonzero(g & p) / union


def region_precision_recall(gt: NDArray[np.generic], pred: NDArray[np.generic],
                            void: NDArray[np.generic] | None = None) -> tuple[float, float]:
    """Pixel precision |S ∩ G| / |S| and recall |S ∩ G| / |G| over the non-void pixels.

    An empty prediction has precision 1, an empty ground truth has recall 1 (the same
    convention as the DAVIS boundary measure). Used for the FBMS-style P/R/F.
    """
    g, p, v = as_masks(gt, pred, void)
    if v is not None:
        keep = ~v
        g = g & keep
        p = p & keep
    n_p = np.count_nonzero(p)
    n_g = np.count_nonzero(g)
    inter = np.count_nonzero(g & p)
    precision = 1.0 if n_p == 0 else inter / n_p
    recall = 1.0 if n_g == 0 else inter / n_g
    return precision, recall
