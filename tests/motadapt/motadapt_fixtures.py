"""Tiny synthetic clips, an in-memory index and weight files for the MotAdapt tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from baselines.motadapt.nets import NetConfig, build
from baselines.motadapt.weights import save_weights

TINY = NetConfig(name="tiny", stride=2, width=8, student_blocks=2, stream_blocks=1,
                 fused_blocks=1, dilations=(1, 2))


def clip(n: int = 3, h: int = 48, w: int = 64, seed: int = 0) -> tuple[list[np.ndarray],
                                                                       list[np.ndarray]]:
    """A textured background, a static blue distractor and a red square moving right by
    3 px per frame; returns frames (uint8 RGB) and the red square's masks (bool)."""
    rng = np.random.default_rng(seed)
    bg = rng.integers(90, 160, (h, w, 3)).astype(np.uint8)
    frames, masks = [], []
    for t in range(n):
        f = bg.copy()
        f[30:42, 46:58] = (30, 40, 200)
        m = np.zeros((h, w), bool)
        m[12:26, 8 + 3 * t:22 + 3 * t] = True
        f[m] = (210, 30, 30)
        frames.append(f)
        masks.append(m)
    return frames, masks


class FakeIndex:
    """The index methods training reads, over in-memory clips (DAVIS-like ids)."""

    def __init__(self, n_seq: int = 2, n_frames: int = 3) -> None:
        self.data = {f"seq{i}": clip(n_frames, seed=i) for i in range(n_seq)}

    def sequences(self, **sel: Any) -> pd.DataFrame:
        return pd.DataFrame({"sequence_id": list(self.data), "split": ["train"] * len(self.data)})

    def frames(self, **sel: Any) -> pd.DataFrame:
        n = len(self.data[sel["sequence"]][0])
        return pd.DataFrame({"frame_index": list(range(n)), "annotated": [True] * n})

    def image(self, seq: str, frame: int) -> np.ndarray:
        return self.data[seq][0][frame]

    def mask(self, seq: str, frame: int) -> np.ndarray:
        m = self.data[seq][1][frame].astype(np.uint8)
        m[0, :] = 255  # a void row
        return m


def tiny_weights(tmp_path: Path) -> dict[str, str]:
    """Randomly initialised tiny student and teacher weight files (seed 0)."""
    out = {}
    for kind in ("student", "teacher"):
        torch.manual_seed(0)
        path = tmp_path / f"{kind}.pt"
        save_weights(path, build(kind, TINY).eval(), kind, TINY)
        out[kind] = str(path)
    return out


def everything_human(frame: np.ndarray) -> np.ndarray:
    """A human segmenter that calls every pixel human (for pluggability tests)."""
    return np.ones(frame.shape[:2], bool)
