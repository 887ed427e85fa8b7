"""MediaPipe's bundled models as human segmenters, for ``bench_human_filter.py`` only
(not a project dependency: mediapipe 0.10.14 is the last release whose wheel carries the
selfie-segmentation and hand-landmark models; it wants jax, opencv-contrib-python and
protobuf < 5, which clash with the project's OpenCV). Measured in a side environment:

    python3 -m venv --system-site-packages /tmp/mpvenv
    /tmp/mpvenv/bin/pip install --no-deps 'mediapipe==0.10.14'
    /tmp/mpvenv/bin/pip install 'protobuf>=4.25.3,<5' absl-py flatbuffers attrs matplotlib
    PYTHONPATH=.:benchmarks:.venv/lib/python3.11/site-packages /tmp/mpvenv/bin/python \
        benchmarks/bench_human_filter.py --step 4 \
        --segmenter human_mediapipe:selfie_mask --segmenter human_mediapipe:hands_mask
"""
from __future__ import annotations

import functools
from typing import Any

import cv2
import numpy as np


@functools.lru_cache(maxsize=1)
def _selfie() -> Any:
    from mediapipe.python.solutions import selfie_segmentation

    return selfie_segmentation.SelfieSegmentation(model_selection=1)


@functools.lru_cache(maxsize=1)
def _hands() -> Any:
    from mediapipe.python.solutions import hands

    return hands.Hands(static_image_mode=True, max_num_hands=4, min_detection_confidence=0.3)


def selfie_mask(frame: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """The person mask of MediaPipe's selfie segmentation (landscape model), p >= 0.5."""
    result = _selfie().process(np.ascontiguousarray(frame, dtype=np.uint8))
    return np.asarray(result.segmentation_mask) >= threshold


def hands_mask(frame: np.ndarray, grow: float = 0.25) -> np.ndarray:
    """The convex hull of each hand's 21 landmarks (MediaPipe Hands), grown by a quarter of
    the hand's size."""
    h, w = frame.shape[:2]
    result = _hands().process(np.ascontiguousarray(frame, dtype=np.uint8))
    out = np.zeros((h, w), np.uint8)
    for hand in result.multi_hand_landmarks or []:
        pts = np.array([[p.x * w, p.y * h] for p in hand.landmark], np.float32)
        hull = cv2.convexHull(pts).astype(np.int32)
        cv2.fillConvexPoly(out, hull, 1)
        size = max(np.ptp(pts[:, 0]), np.ptp(pts[:, 1]))
        k = max(1, int(grow * size))
        out = cv2.dilate(out, np.ones((k, k), np.uint8))
    return out.astype(bool)


def either_mask(frame: np.ndarray) -> np.ndarray:
    """Person or hand."""
    return selfie_mask(frame) | hands_mask(frame)
