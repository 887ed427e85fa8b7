"""Simple reference segmenters: ``all-foreground``, ``motion`` and ``oracle``.

They use only the public interface (:mod:`ivos_bench.segmenter`) and register through the
``ivos_bench.segmenters`` entry-point group.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ivos_bench.segmenter import ORACLE_KEY, Segmenter, TeachInfo


class AllForeground(Segmenter):
    """Foreground probability 1 everywhere: the floor every method must beat."""

    name = "all-foreground"
    description = "Foreground probability 1 everywhere (a lower bound)."

    def segment(self, frame: np.ndarray) -> np.ndarray:
        return np.ones(frame.shape[:2], dtype=np.float32)


_DIS_PRESETS = {"ultrafast": 0, "fast": 1, "medium": 2}


@dataclass
class MotionConfig:
    """Parameters of :class:`Motion`."""

    preset: Literal["ultrafast", "fast", "medium"] = field(
        default="fast", metadata={"help": "OpenCV DIS optical-flow preset"})
    threshold: float = field(
        default=0.3, metadata={"help": "foreground where normalised flow magnitude >= this"})
    min_motion: float = field(
        default=1.0, metadata={"help": "px; magnitudes are normalised by max(peak, this)"})

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"threshold must be in [0, 1], got {self.threshold}")
        if self.min_motion <= 0:
            raise ValueError(f"min_motion must be > 0, got {self.min_motion}")


class Motion(Segmenter):
    """Moving pixels: DIS optical-flow magnitude between consecutive frames, divided by
    ``max(peak magnitude, min_motion)`` and thresholded. The first frame of a video uses
    the flow to the second one."""

    name = "motion"
    description = "Optical-flow magnitude (OpenCV DIS) between consecutive frames, thresholded."
    Config = MotionConfig

    def _mask(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        import cv2

        dis = cv2.DISOpticalFlow.create(_DIS_PRESETS[self.config.preset])
        flow = np.zeros((*a.shape[:2], 2), np.float32)
        flow = np.asarray(dis.calc(a, b, flow))
        mag = np.hypot(flow[..., 0], flow[..., 1])
        scale = max(float(mag.max()), self.config.min_motion)
        return (mag / scale) >= self.config.threshold

    def segment_video(self, frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
        import cv2

        prev: np.ndarray | None = None
        first = True
        for frame in frames:
            grey = cv2.cvtColor(np.ascontiguousarray(frame), cv2.COLOR_RGB2GRAY)
            if prev is not None:
                mask = self._mask(prev, grey)
                if first:  # the first frame has no predecessor: reuse its flow to frame 2
                    yield mask
                    first = False
                yield mask
            prev = grey
        if prev is not None and first:  # a one-frame video: no motion to see
            yield np.zeros(prev.shape, dtype=bool)

    def segment(self, frame: np.ndarray) -> np.ndarray:
        raise NotImplementedError("motion needs consecutive frames: use segment_video")


class Oracle(Segmenter):
    """Returns the ground truth, through the harness's oracle hook
    (``info.extras[ORACLE_KEY]``, given only to ``is_oracle`` segmenters). An upper bound
    for checking the pipeline; the leaderboard refuses oracle runs."""

    name = "oracle"
    description = "Returns the ground-truth mask (pipeline check; refused by the leaderboard)."
    is_oracle = True

    def __init__(self, config: Any = None) -> None:
        super().__init__(config)
        self._oracle: Any = None
        self._queue: list[tuple[str, int]] = []

    def teach(self, frames: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None,
              info: TeachInfo | None = None) -> None:
        if info is None or ORACLE_KEY not in info.extras:
            raise RuntimeError("the harness gave no oracle access (info.extras['oracle'])")
        self._oracle = info.extras[ORACLE_KEY]

    def begin_sequence(self, sequence_id: str, frame_indices: Sequence[int]) -> None:
        self._queue = [(sequence_id, int(i)) for i in reversed(frame_indices)]

    def segment(self, frame: np.ndarray) -> np.ndarray:
        if self._oracle is None or not self._queue:
            raise RuntimeError("oracle: segment called without teach/begin_sequence")
        sequence_id, index = self._queue.pop()
        return np.asarray(self._oracle(sequence_id, index), dtype=bool)
