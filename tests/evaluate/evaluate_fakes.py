"""A tiny in-memory stand-in for ``ivos_bench.open_index`` (the contract of ARCHITECTURE.md)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class FakeEvaluation:
    sequence_id: str
    frame_indices: tuple[int, ...]
    object_ids: tuple[int, ...]
    split: str | None


class FakeIndex:
    """Label maps per sequence: ``{sequence_id: (masks (N, H, W), {object_id: instance})}``."""

    def __init__(self, data: dict[str, tuple[np.ndarray, dict[int, str | None]]],
                 path: Path | None = None) -> None:
        self.data = data
        self.path = path

    def frames(self, sequence: str) -> pd.DataFrame:
        n = len(self.data[sequence][0])
        return pd.DataFrame({"sequence_id": [sequence] * n, "frame_index": list(range(n)),
                             "name": [f"{i:05d}" for i in range(n)]})

    def objects(self, sequence: str) -> pd.DataFrame:
        objs = self.data[sequence][1]
        return pd.DataFrame({"sequence_id": [sequence] * len(objs), "object_id": list(objs),
                             "instance": list(objs.values())})

    def mask(self, sequence: str, frame: int) -> np.ndarray:
        return self.data[sequence][0][frame]


def moving_square_masks(n: int, h: int = 24, w: int = 32, size: int = 8, obj: int = 1,
                        start: int = 2) -> np.ndarray:
    masks = np.zeros((n, h, w), np.uint8)
    for i in range(n):
        x = start + i
        masks[i, 4:4 + size, x:x + size] = obj
    return masks
