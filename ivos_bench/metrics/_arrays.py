"""Input checks shared by the metrics: shapes and boolean views of masks."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ivos_bench.errors import IvosError


def as_mask(a: NDArray[np.generic], what: str) -> NDArray[np.bool_]:
    """``a`` as a 2-D boolean mask (non-zero = inside), without copying bool input."""
    arr = np.asarray(a)
    if arr.ndim != 2:
        raise IvosError(f"{what} must be a 2-D (H, W) array, got shape {arr.shape}")
    return arr if arr.dtype == np.bool_ else arr != 0


def as_masks(gt: NDArray[np.generic], pred: NDArray[np.generic], void: NDArray[np.generic] | None
             ) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_] | None]:
    """Check that the masks share one (H, W) shape and return boolean views."""
    g = as_mask(gt, "ground truth")
    p = as_mask(pred, "prediction")
    if g.shape != p.shape:
        raise IvosError(f"prediction is {p.shape[1]}x{p.shape[0]} (WxH) but the ground truth "
                        f"is {g.shape[1]}x{g.shape[0]}")
    v = None
    if void is not None:
        v = as_mask(void, "void mask")
        if v.shape != g.shape:
            raise IvosError(f"void mask shape {v.shape} differs from the ground truth {g.shape}")
    return g, p, v
