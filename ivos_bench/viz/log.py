"""Core rerun logging on plain arrays: no index, no run folders.

Everything is sent with ``rr.send_columns`` in batches, on two timelines: ``frame``
(sequence frame index, a rerun sequence timeline) and ``time`` (seconds, a rerun
duration timeline). Layers that exist only on some frames (ground truth, polygons,
predictions) get an ``rr.Clear`` on the first frame after each stretch of logged frames,
so the viewer never shows a stale mask on a frame that has none.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rerun as rr

from ivos_bench.errors import IvosError
from ivos_bench.viz.classes import ClassInfo

#: Most frames sent per ``send_columns`` call.
DEFAULT_BATCH = 64
#: A ``send_columns`` call is closed once its payload reaches this many bytes: rerun
#: handles chunks of a few MB much faster than one of tens of MB (benchmarks/bench_viz.py:
#: 480x640 uint16 maps log ~2-3x faster in batches of 3 than of 16), and memory stays bounded.
BATCH_BYTES = 2 * 2**20


def entity_path(*parts: str) -> str:
    """An entity path from ``/``-separated parts, each name escaped for rerun
    (``sequence_id`` ``teaching/bottle/bottle2/scale/indoor`` keeps its nesting)."""
    names = [p for part in parts for p in str(part).split("/") if p]
    return "/" + "/".join(rr.escape_entity_path_part(n) for n in names)


@dataclass(frozen=True)
class SequenceTimeline:
    """The frames of one sequence: sorted frame indices and their times in seconds."""

    frame_indices: np.ndarray
    times_s: np.ndarray

    def __post_init__(self) -> None:
        f = np.asarray(self.frame_indices, dtype=np.int64)
        t = np.asarray(self.times_s, dtype=np.float64)
        if f.ndim != 1 or f.shape != t.shape:
            raise IvosError("frame indices and times must be 1-D and of equal length")
        if f.size and np.any(np.diff(f) <= 0):
            raise IvosError("frame indices must be strictly increasing")
        if not np.all(np.isfinite(t)):
            raise IvosError("frame times must be finite")
        object.__setattr__(self, "frame_indices", f)
        object.__setattr__(self, "times_s", t)

    @classmethod
    def from_fps(cls, num_frames: int, fps: float, start_s: float = 0.0) -> SequenceTimeline:
        """Frames ``0..num_frames-1`` at ``start_s + i / fps`` seconds."""
        if not fps > 0:
            raise IvosError(f"fps must be positive, got {fps}")
        f = np.arange(num_frames, dtype=np.int64)
        return cls(f, start_s + f / float(fps))

    def times_of(self, frames: Sequence[int] | np.ndarray) -> np.ndarray:
        """Seconds of the given frame indices (each must be a frame of the timeline)."""
        frames = np.asarray(frames, dtype=np.int64)
        pos = np.searchsorted(self.frame_indices, frames)
        bad = (pos >= self.frame_indices.size) | (
            self.frame_indices[np.minimum(pos, max(self.frame_indices.size - 1, 0))] != frames
            if self.frame_indices.size else np.ones(frames.shape, dtype=bool))
        if np.any(bad):
            raise IvosError(f"frame {int(frames[bad][0])} is not a frame of the sequence")
        return self.times_s[pos]

    def nearest_frames(self, times_s: Sequence[float] | np.ndarray) -> np.ndarray:
        """Frame index whose time is closest to each of ``times_s`` (ties: earlier frame)."""
        t = np.asarray(times_s, dtype=np.float64)
        if self.frame_indices.size == 0:
            raise IvosError("the sequence has no frames")
        pos = np.clip(np.searchsorted(self.times_s, t), 1, max(self.times_s.size - 1, 1))
        left = self.times_s[pos - 1]
        right = self.times_s[np.minimum(pos, self.times_s.size - 1)]
        pick = np.where(np.abs(t - left) <= np.abs(right - t), pos - 1, pos)
        return self.frame_indices[np.minimum(pick, self.frame_indices.size - 1)]

    def gaps_after(self, frames: Sequence[int] | np.ndarray) -> np.ndarray:
        """Frames of the timeline that are not in ``frames`` but directly follow one that is."""
        logged = np.isin(self.frame_indices, np.asarray(frames, dtype=np.int64))
        follows = np.zeros_like(logged)
        follows[1:] = logged[:-1] & ~logged[1:]
        return self.frame_indices[follows]

    def columns(self, frames: Sequence[int] | np.ndarray) -> list[rr.TimeColumn]:
        """The ``frame`` and ``time`` index columns for ``send_columns``."""
        frames = np.asarray(frames, dtype=np.int64)
        return [rr.TimeColumn("frame", sequence=frames),
                rr.TimeColumn("time", duration=self.times_of(frames))]


def _nbytes(item: Any) -> int:
    return int(item.nbytes) if isinstance(item, np.ndarray) else len(item)


def _batches(items: Iterable[Any], size: int) -> Iterable[list[Any]]:
    """Lists of at most ``size`` items and about :data:`BATCH_BYTES` bytes each."""
    batch: list[Any] = []
    total = 0
    for item in items:
        batch.append(item)
        total += _nbytes(item)
        if len(batch) >= size or total >= BATCH_BYTES:
            yield batch
            batch, total = [], 0
    if batch:
        yield batch


def _send_batched(rec: rr.RecordingStream, entity: str, timeline: SequenceTimeline,
                  frames: Sequence[int] | np.ndarray, items: Iterable[Any],
                  make_columns: Callable[[list[Any]], Any], batch: int) -> int:
    """Send ``items`` (one per frame of ``frames``, consumed lazily) in batches."""
    frames = np.asarray(frames, dtype=np.int64)
    sent = 0
    for chunk in _batches(items, batch):
        rec.send_columns(entity, indexes=timeline.columns(frames[sent:sent + len(chunk)]),
                         columns=make_columns(chunk))
        sent += len(chunk)
    if sent != frames.size:
        raise IvosError(f"{entity}: {sent} items for {frames.size} frames")
    return sent


def log_gap_clears(rec: rr.RecordingStream, entity: str, timeline: SequenceTimeline,
                   frames: Sequence[int] | np.ndarray) -> None:
    """Clear ``entity`` on the first frame after each stretch of ``frames`` (so a layer
    logged on some frames only shows nothing on the others)."""
    _clear_gaps(rec, entity, timeline, np.asarray(frames, dtype=np.int64))


def _clear_gaps(rec: rr.RecordingStream, entity: str, timeline: SequenceTimeline,
                frames: np.ndarray) -> None:
    gaps = timeline.gaps_after(frames)
    if gaps.size:
        rec.send_columns(entity, indexes=timeline.columns(gaps),
                         columns=rr.Clear.columns(is_recursive=[False] * gaps.size))


def annotation_context(classes: Sequence[ClassInfo]) -> rr.AnnotationContext:
    """The class labels and colours as a rerun ``AnnotationContext``."""
    return rr.AnnotationContext([rr.AnnotationInfo(id=c.id, label=c.label, color=c.color)
                                 for c in classes])


def log_annotation_context(rec: rr.RecordingStream, entity: str,
                           classes: Sequence[ClassInfo]) -> None:
    """Log the class labels and colours (static) at ``entity``; it applies to all below it."""
    rec.log(entity, annotation_context(classes), static=True)


def log_images(rec: rr.RecordingStream, entity: str, timeline: SequenceTimeline,
               frames: Sequence[int] | np.ndarray, encoded: Iterable[bytes],
               *, media_type: str = "image/jpeg", batch: int = DEFAULT_BATCH,
               clear_gaps: bool = False) -> int:
    """Log encoded images (``rr.EncodedImage``, bytes kept as given: JPEG frames, or 8-bit
    grey PNG probabilities with ``media_type="image/png"``). Returns the count."""
    def make(chunk: list[bytes]) -> Any:
        return rr.EncodedImage.columns(blob=chunk, media_type=[media_type] * len(chunk))
    n = _send_batched(rec, entity, timeline, frames, encoded, make, batch)
    if clear_gaps:
        _clear_gaps(rec, entity, timeline, np.asarray(frames, dtype=np.int64))
    return n


def _seg_columns(chunk: list[np.ndarray]) -> Any:
    fmts, bufs = [], []
    for m in chunk:
        m = np.ascontiguousarray(m)
        if m.ndim != 2 or m.dtype not in (np.uint8, np.uint16):
            raise IvosError("a class map must be a 2-D uint8/uint16 array, "
                            f"got {m.dtype} {m.shape}")
        fmts.append(rr.components.ImageFormat(width=m.shape[1], height=m.shape[0],
                                              channel_datatype="U8" if m.dtype == np.uint8
                                              else "U16"))
        bufs.append(m.tobytes())
    return rr.SegmentationImage.columns(buffer=bufs, format=fmts)


def log_segmentations(rec: rr.RecordingStream, entity: str, timeline: SequenceTimeline,
                      frames: Sequence[int] | np.ndarray, class_maps: Iterable[np.ndarray],
                      *, batch: int = DEFAULT_BATCH, clear_gaps: bool = True) -> int:
    """Log (H, W) uint8/uint16 maps of class ids (:mod:`ivos_bench.viz.classes`) as
    ``rr.SegmentationImage``; frames not in ``frames`` show nothing."""
    n = _send_batched(rec, entity, timeline, frames, class_maps, _seg_columns, batch)
    if clear_gaps:
        _clear_gaps(rec, entity, timeline, np.asarray(frames, dtype=np.int64))
    return n


def probability_to_u8(prob: np.ndarray) -> np.ndarray:
    """A foreground probability as uint8 0..255: floats in [0, 1] are scaled and rounded,
    uint8 is kept, uint16 is scaled from 0..65535."""
    prob = np.asarray(prob)
    if prob.ndim != 2:
        raise IvosError(f"a probability map must be 2-D, got shape {prob.shape}")
    if prob.dtype == np.uint8:
        return prob
    if prob.dtype == np.uint16:
        return ((prob.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    if np.issubdtype(prob.dtype, np.floating):
        if not np.all(np.isfinite(prob)) or prob.min(initial=0.0) < 0 or prob.max(initial=0.0) > 1:
            raise IvosError("a probability map must hold finite values in [0, 1]")
        return np.rint(prob.astype(np.float64) * 255.0).astype(np.uint8)
    raise IvosError(f"a probability map must be float or uint8/uint16, got {prob.dtype}")


def log_probabilities(rec: rr.RecordingStream, entity: str, timeline: SequenceTimeline,
                      frames: Sequence[int] | np.ndarray, probs: Iterable[np.ndarray],
                      *, batch: int = DEFAULT_BATCH, clear_gaps: bool = True) -> int:
    """Log foreground probabilities as greyscale ``rr.Image`` (uint8, 255 = 1.0)."""
    def make(chunk: list[np.ndarray]) -> Any:
        maps = [np.ascontiguousarray(probability_to_u8(p)) for p in chunk]
        fmts = [rr.components.ImageFormat(width=m.shape[1], height=m.shape[0], color_model="L",
                                          channel_datatype="U8") for m in maps]
        return rr.Image.columns(buffer=[m.tobytes() for m in maps], format=fmts)
    n = _send_batched(rec, entity, timeline, frames, probs, make, batch)
    if clear_gaps:
        _clear_gaps(rec, entity, timeline, np.asarray(frames, dtype=np.int64))
    return n


@dataclass(frozen=True)
class Polygon:
    """One outline to draw: (N, 2) float x/y vertices, its label, its class id; ``closed``
    polygons get their first vertex repeated at the end."""

    points: np.ndarray
    label: str
    class_id: int
    closed: bool = True

    def strip(self) -> np.ndarray:
        """The vertices as a line strip (float32, closed when ``closed``)."""
        pts = np.asarray(self.points, dtype=np.float32).reshape(-1, 2)
        if self.closed and len(pts) > 2 and not np.array_equal(pts[0], pts[-1]):
            pts = np.vstack([pts, pts[:1]])
        return pts


def log_polygons(rec: rr.RecordingStream, entity: str, timeline: SequenceTimeline,
                 frames: Sequence[int] | np.ndarray, polygons: Sequence[Sequence[Polygon]],
                 *, clear_gaps: bool = True) -> int:
    """Log each frame's outlines as one ``rr.LineStrips2D`` row (labels and class ids per
    strip, colours from the annotation context)."""
    frames = np.asarray(frames, dtype=np.int64)
    if len(polygons) != frames.size:
        raise IvosError(f"{entity}: {len(polygons)} polygon lists for {frames.size} frames")
    strips: list[np.ndarray] = []
    labels: list[str] = []
    class_ids: list[int] = []
    lengths: list[int] = []
    for per_frame in polygons:
        lengths.append(len(per_frame))
        for p in per_frame:
            strips.append(p.strip())
            labels.append(p.label)
            class_ids.append(p.class_id)
    if frames.size:
        rec.send_columns(entity, indexes=timeline.columns(frames), columns=[
            *rr.LineStrips2D.columns(strips=strips, labels=labels,
                                     class_ids=class_ids).partition(lengths),
        ])
    if clear_gaps:
        _clear_gaps(rec, entity, timeline, frames)
    return int(frames.size)


def log_series_style(rec: rr.RecordingStream, entity: str, name: str,
                     color: tuple[int, int, int] | None = None, *, points: bool = False) -> None:
    """Static style of a time series: a named line, or markers (``points=True``)."""
    if points:
        rec.log(entity, rr.SeriesPoints(names=name, colors=color, markers="diamond",
                                        marker_sizes=4.0), static=True)
    else:
        rec.log(entity, rr.SeriesLines(names=name, colors=color), static=True)


def log_scalars(rec: rr.RecordingStream, entity: str, frames: Sequence[int] | np.ndarray | None,
                times_s: Sequence[float] | np.ndarray, values: Sequence[float] | np.ndarray) -> int:
    """Log one scalar per time as ``rr.Scalars`` on ``time`` and, when ``frames`` is given,
    also on ``frame``. NaN values are dropped (rerun would draw them as gaps anyway)."""
    t = np.asarray(times_s, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if t.shape != v.shape or t.ndim != 1:
        raise IvosError(f"{entity}: times and values must be 1-D and of equal length")
    keep = np.isfinite(v) & np.isfinite(t)
    indexes = [rr.TimeColumn("time", duration=t[keep])]
    if frames is not None:
        f = np.asarray(frames, dtype=np.int64)
        if f.shape != t.shape:
            raise IvosError(f"{entity}: frames and values must be of equal length")
        indexes.insert(0, rr.TimeColumn("frame", sequence=f[keep]))
    n = int(keep.sum())
    if n:
        rec.send_columns(entity, indexes=indexes, columns=rr.Scalars.columns(scalars=v[keep]))
    return n
