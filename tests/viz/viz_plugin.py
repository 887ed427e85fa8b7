"""A tiny segmenter for the end-to-end viewer test: a soft centred blob as probability and
fixed pseudo-labels of the teaching frames (left half negative, centre positive)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ivos_bench.segmenter import Segmenter, TeachInfo


class Blob(Segmenter):
    name = "blob"
    description = "A soft blob in the middle of every frame."

    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        self._shapes = [f.shape[:2] for f in frames]

    def segment(self, frame: np.ndarray) -> np.ndarray:
        h, w = frame.shape[:2]
        yy, xx = np.mgrid[0:h, 0:w]
        d = np.hypot((yy - h / 2) / h, (xx - w / 2) / w)
        return np.clip(1.0 - 3.0 * d, 0.0, 1.0)

    def pseudo_labels(self) -> list[np.ndarray] | None:
        out = []
        for h, w in self._shapes:
            pl = np.full((h, w), 255, np.uint8)
            pl[:, : w // 4] = 0
            pl[h // 3: 2 * h // 3, w // 3: 2 * w // 3] = 1
            out.append(pl)
        return out
