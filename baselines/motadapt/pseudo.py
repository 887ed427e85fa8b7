"""Pseudo-labels from the teacher's foreground probability (paper, Algorithm 1).

Labels are uint8 (H, W): 0 negative, 1 positive, 255 ignored. Distances in pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

IGNORE = 255


@dataclass(frozen=True)
class PseudoParams:
    """Discrete pseudo-label settings: positive threshold on the normalised probability,
    square erosion size of the positive mask, distance (px) beyond which pixels are negative."""

    pos_threshold: float = 0.8
    erosion: int = 3
    neg_distance: float = 20.0


#: The paper's settings per dataset family (IVOS is recorded indoors, close up).
IVOS = PseudoParams(0.8, 3, 20.0)
DAVIS = PseudoParams(0.8, 15, 220.0)


#: The long side (px) of the frames the paper's settings are for: IVOS 640x480, DAVIS 854x480.
IVOS_SIDE, DAVIS_SIDE = 640, 854


def params_for(dataset: str, long_side: int = 0) -> PseudoParams:
    """DAVIS settings when the dataset name contains ``davis`` or ``fbms``, else IVOS's.

    With ``long_side`` (px, the frames' long side), the pixel settings are scaled from the
    paper's frame size to it: the erosion's radius ((size - 1) / 2) and the negative
    distance, so that they cover the same fraction of the frame (IVOS at 320 px: no
    erosion, 10 px). 0 keeps the paper's pixel values."""
    name = dataset.lower()
    davis = "davis" in name or "fbms" in name
    params, side = (DAVIS, DAVIS_SIDE) if davis else (IVOS, IVOS_SIDE)
    if long_side <= 0 or long_side == side:
        return params
    s = long_side / side
    radius = round((params.erosion - 1) / 2 * s)
    return PseudoParams(params.pos_threshold, 1 + 2 * radius, params.neg_distance * s)


def remove_human(prob: np.ndarray, human: np.ndarray | None) -> np.ndarray:
    """``prob`` with the human pixels set to 0 (float32 copy)."""
    out = np.array(prob, dtype=np.float32, copy=True)
    if human is not None:
        out[np.asarray(human, bool)] = 0.0
    return out


def normalise(prob: np.ndarray) -> np.ndarray:
    """Min-max normalise to [0, 1] (float32); a constant map becomes all zeros."""
    p = np.asarray(prob, dtype=np.float32)
    lo, hi = float(p.min(initial=0.0)), float(p.max(initial=0.0))
    if p.size:
        lo, hi = float(p.min()), float(p.max())
    if hi - lo <= 1e-12:
        return np.zeros_like(p)
    return (p - lo) / (hi - lo)


def discrete_labels(prob: np.ndarray, params: PseudoParams = IVOS,
                    negative: np.ndarray | None = None) -> np.ndarray:
    """Discrete pseudo-labels of a teacher probability map (H, W).

    Positive: normalised probability > ``pos_threshold``, eroded by a square of side
    ``erosion``. Negative: Euclidean distance to the (un-eroded) confident mask greater
    than ``neg_distance``, and every pixel of ``negative`` (bool (H, W): known not to be
    the object, such as the human's), wherever it lies and however confident the teacher
    is there. Everything else ignored; with no confident pixel all but ``negative`` is
    ignored.
    """
    p = normalise(prob)
    confident = p > params.pos_threshold
    labels = np.full(p.shape, IGNORE, np.uint8)
    known = None if negative is None else np.asarray(negative, bool)
    if not confident.any():
        if known is not None:
            labels[known] = 0
        return labels
    dist = ndimage.distance_transform_edt(~confident)
    labels[dist > params.neg_distance] = 0
    positive = confident
    if params.erosion > 1:
        positive = ndimage.binary_erosion(confident, structure=np.ones((params.erosion,) * 2, bool),
                                          border_value=1)
    labels[positive] = 1
    if known is not None:
        labels[known] = 0
    return labels


def continuous_target(prob: np.ndarray) -> np.ndarray:
    """The continuous (soft) target: the normalised probability itself, float32 in [0, 1]."""
    return normalise(prob)


def soft_to_labels(target: np.ndarray) -> np.ndarray:
    """A uint8 0/1 view of a soft target (> 0.5 positive), for saving and viewing."""
    return (np.asarray(target) > 0.5).astype(np.uint8)
