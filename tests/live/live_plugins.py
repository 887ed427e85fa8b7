"""Fake segmenters for the live tests, loaded as ``tests/live/live_plugins.py:Class``."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ivos_bench.segmenter import Segmenter, TeachInfo


def bright(frame: np.ndarray) -> np.ndarray:
    """The clip's object: red above 200 (the background stays below), JPEG specks removed."""
    import cv2

    raw = (frame[..., 0] > 200).astype(np.uint8) * 255
    return np.asarray(cv2.medianBlur(raw, 7) > 127)


@dataclass
class SlowConfig:
    """``delay``: seconds per segmented frame; ``teach_delay``: seconds teach takes."""

    delay: float = 0.0
    teach_delay: float = 0.0


class Bright(Segmenter):
    """Foreground where the red channel is high (the clip's object); records what teach got;
    pseudo-labels: 1 where bright, 0 elsewhere."""

    name = "bright"
    Config = SlowConfig

    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        self.taught = list(frames)
        self.info = info
        self.masks = masks
        time.sleep(self.config.teach_delay)

    def pseudo_labels(self) -> list[np.ndarray]:
        return [bright(f).astype(np.uint8) for f in self.taught]

    def segment(self, frame: np.ndarray) -> np.ndarray:
        time.sleep(self.config.delay)
        return bright(frame).astype(np.float32)


class NoLabels(Bright):
    """As Bright, without pseudo-labels."""

    def pseudo_labels(self) -> None:  # type: ignore[override]
        return None


class WrongShape(Bright):
    """Returns a transposed map: the harness check must refuse it."""

    def segment(self, frame: np.ndarray) -> np.ndarray:
        return np.zeros(frame.shape[1::-1], np.float32)


class TeachFails(Bright):
    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        raise RuntimeError("no object seen")


class LiveTuned(Bright):
    """As Bright, with a live default: teach takes 0.5 s in a live session unless the user
    sets ``teach_delay`` (``run`` keeps the Config's 0)."""

    live_params: ClassVar[Mapping[str, str]] = {"teach_delay": "0.5"}
