"""How well a human segmenter finds the human: pixel precision, recall and IoU against an
index's ``human`` regions (hands, arms, persons).

Ground truth per annotated frame: the pixels of the label map whose object has role
``human``; void pixels (255) are left out of every count. Frames without a human region
count too (every pixel a segmenter marks there is a false positive). Scores are pooled
over pixels (a frame's weight is its size), per group of sequences and over all.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from baselines.motadapt.human import HumanSegmenter

VOID = 255


@dataclass
class PixelCounts:
    """True positive, false positive and false negative pixels, and the frames counted."""

    tp: int = 0
    fp: int = 0
    fn: int = 0
    frames: int = 0
    frames_with_human: int = 0
    seconds: float = 0.0

    def add(self, predicted: np.ndarray, truth: np.ndarray, valid: np.ndarray) -> None:
        """Count one frame: ``predicted`` and ``truth`` bool (H, W); ``valid`` where it counts."""
        p, t = predicted & valid, truth & valid
        self.tp += int(np.count_nonzero(p & t))
        self.fp += int(np.count_nonzero(p & ~t))
        self.fn += int(np.count_nonzero(~p & t))
        self.frames += 1
        self.frames_with_human += int(bool(t.any()))

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else float("nan")

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else float("nan")

    @property
    def iou(self) -> float:
        union = self.tp + self.fp + self.fn
        return self.tp / union if union else float("nan")


@dataclass
class HumanFilterReport:
    """Counts per group (``setting/illumination`` or ``setting/actor``) and over all."""

    groups: dict[str, PixelCounts] = field(default_factory=dict)
    total: PixelCounts = field(default_factory=PixelCounts)

    def to_pandas(self) -> pd.DataFrame:
        """One row per group, then ``all``: frames, frames with a human, precision, recall,
        IoU, ms per frame of the segmenter."""
        rows = []
        for name, c in [*sorted(self.groups.items()), ("all", self.total)]:
            rows.append({"group": name, "frames": c.frames,
                         "frames_with_human": c.frames_with_human,
                         "precision": c.precision, "recall": c.recall, "iou": c.iou,
                         "ms_per_frame": 1000.0 * c.seconds / c.frames if c.frames else np.nan})
        return pd.DataFrame(rows)


def _group(seq: dict[str, Any]) -> str:
    setting = str(seq.get("setting") or "video")
    second = seq.get("illumination") if setting == "teaching" else seq.get("actor")
    return f"{setting}/{second}" if isinstance(second, str) and second else setting


def human_truth(labels: np.ndarray, human_ids: Iterable[int]) -> tuple[np.ndarray, np.ndarray]:
    """(human pixels, valid pixels) of a label map whose objects ``human_ids`` are humans."""
    ids = np.fromiter((int(i) for i in human_ids), dtype=np.int64)
    return np.isin(labels, ids), labels != VOID


def score_human_segmenter(idx: Any, segmenter: HumanSegmenter, *,
                          sequence_ids: Iterable[str] | None = None,
                          frame_step: int = 1,
                          read_rgb: Callable[[Any, str, int], np.ndarray] | None = None
                          ) -> HumanFilterReport:
    """Run ``segmenter`` on every ``frame_step``-th annotated frame of the index's
    sequences (or ``sequence_ids``) and count its pixels against the human regions."""
    from ivos_bench.errors import IvosError

    report = HumanFilterReport()
    seqs = idx.sequences()
    if sequence_ids is not None:
        wanted = set(sequence_ids)
        seqs = seqs[seqs["sequence_id"].isin(wanted)]
    reader = read_rgb or (lambda index, s, f: index.image(s, f))
    for seq in seqs.to_dict("records"):
        sid = str(seq["sequence_id"])
        objects = idx.objects(sequence=sid)
        humans = objects.loc[objects["role"] == "human", "object_id"].astype(int).tolist() \
            if "role" in objects.columns else []
        frames = idx.frames(sequence=sid)
        annotated = frames[frames["annotated"].astype(bool)]["frame_index"].astype(int)
        group = report.groups.setdefault(_group(seq), PixelCounts())
        for f in list(annotated)[::max(1, frame_step)]:
            rgb = reader(idx, sid, f)
            truth, valid = human_truth(idx.mask(sid, f), humans)
            t0 = time.perf_counter()
            predicted = np.asarray(segmenter(rgb), dtype=bool)
            dt = time.perf_counter() - t0
            if predicted.shape != truth.shape:
                raise IvosError(f"the human segmenter returned {predicted.shape} for a frame "
                                f"of {truth.shape}", file=f"{sid} frame {f}")
            for counts in (group, report.total):
                counts.add(predicted, truth, valid)
                counts.seconds += dt
    return report
