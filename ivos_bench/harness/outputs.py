"""What a segmenter returns per frame, checked and quantised (docs/plugins.md, docs/runs.md).

:func:`validate` turns an (H, W) output into an :class:`Output`: the foreground
(``p >= 0.5``; masks: non-zero) and, on demand, the quantised probability
``q = round(255 * p)`` with ``q >= FOREGROUND_Q`` exactly where the foreground is.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Quantised probability at and above which a pixel is foreground (p >= 0.5).
FOREGROUND_Q = 128


class OutputError(Exception):
    """A segmenter returned something the harness cannot use."""


class Output:
    """A validated segmenter output: ``fg`` the foreground (p >= 0.5), :meth:`q` the
    quantised probability ``round(255 * p)`` (masks: 0/255), consistent with ``fg``
    (``q >= 128`` exactly where ``fg``)."""

    __slots__ = ("arr", "fg", "kind")

    def __init__(self, arr: NDArray[Any], fg: NDArray[np.bool_], kind: str) -> None:
        self.arr, self.fg, self.kind = arr, fg, kind

    def q(self) -> NDArray[np.uint8]:
        if self.kind != "f":
            return self.fg.view(np.uint8) * np.uint8(255)
        scaled = self.arr.astype(np.float64) * 255.0
        np.clip(scaled, 0, 255, out=scaled)
        q = np.rint(scaled).astype(np.uint8)
        # float rounding may put p a hair below 0.5 at q = 128 (or the reverse): fg rules
        q[self.fg & (q < FOREGROUND_Q)] = FOREGROUND_Q
        q[~self.fg & (q >= FOREGROUND_Q)] = FOREGROUND_Q - 1
        return q


def validate(out: Any, shape: tuple[int, int]) -> Output:
    """Check a segmenter's (H, W) output; raises :class:`OutputError` on a wrong shape,
    dtype, NaN/inf or out-of-range value (docs/plugins.md)."""
    try:
        arr = np.asarray(out)
    except Exception as exc:  # e.g. a tensor that needs .detach()
        raise OutputError(f"output is not an array ({type(out).__name__}: {exc})") from None
    if arr.shape != shape:
        raise OutputError(f"output has shape {arr.shape}, expected {shape} (H, W)")
    kind = arr.dtype.kind
    if kind == "b":  # copied: the segmenter may reuse its buffer for the next frame
        return Output(arr, arr.copy(), "b")
    if kind in "iu":
        lo = int(arr.min()) if arr.size else 0
        hi = int(arr.max()) if arr.size else 0
        if lo >= 0 and (hi <= 1 or (arr.dtype == np.uint8 and
                                     not np.any((arr != 0) & (arr != 255)))):
            return Output(arr, arr != 0, "b")
        raise OutputError(f"integer output must be a mask of 0/1 or 0/255, got values in "
                          f"[{lo}, {hi}]")
    if kind == "f":
        lo_f = float(arr.min()) if arr.size else 0.0
        hi_f = float(arr.max()) if arr.size else 0.0
        if not (np.isfinite(lo_f) and np.isfinite(hi_f)):
            raise OutputError("output contains NaN or infinite values")
        if lo_f < -1e-6 or hi_f > 1 + 1e-6:
            raise OutputError(f"probability output outside [0, 1] (min {lo_f:g}, max {hi_f:g})")
        return Output(arr, arr >= 0.5, "f")
    raise OutputError(f"output has dtype {arr.dtype}; expected float probabilities or a "
                      "bool/integer mask")


def quantize(out: Any, shape: tuple[int, int]) -> NDArray[np.uint8]:
    """``validate(out, shape).q()``: the output as ``round(255 * p)``."""
    return validate(out, shape).q()
