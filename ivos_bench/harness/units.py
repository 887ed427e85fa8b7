"""Run one teaching unit on a worker: teach, segment, validate, score, encode.

:func:`execute_unit` is what every executor runs (in-process, in a local process pool, or
as a Dask task). It opens the index itself, builds a fresh segmenter, and returns a
:class:`UnitResult` holding the encoded files (paths relative to ``RUN_DIR``), the score
rows and the timings; it never writes ``RUN_DIR`` and never raises for a segmenter's
failure (the failure is in the result).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import random
import resource
import shutil
import socket
import sys
import tempfile
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ivos_bench.errors import IvosError
from ivos_bench.harness.encode import encode_grey_png, encode_label_png
from ivos_bench.segmenter import ORACLE_KEY, Segmenter, TeachInfo

#: Quantised probability at and above which a pixel is foreground (p >= 0.5).
FOREGROUND_Q = 128

#: Frames scored per ``score_sequence`` call (bounds the label maps held in memory).
_SCORE_CHUNK = 64


@dataclass(frozen=True)
class _EvalChunk:
    """Some frames of an ``Evaluation`` (what ``score_sequence`` reads of it)."""

    sequence_id: str
    frame_indices: tuple[int, ...]
    object_ids: tuple[int, ...]
    split: str | None


def _score(idx: Any, ev: Any, chunk: dict[int, NDArray[np.uint8]]) -> Any:
    from ivos_bench.evaluate import score_sequence

    part = _EvalChunk(ev.sequence_id, tuple(sorted(chunk)),
                      tuple(sorted(int(o) for o in ev.object_ids)),
                      None if ev.split is None else str(ev.split))
    return score_sequence(idx, part, chunk)


@dataclass(frozen=True)
class UnitTask:
    """Everything a worker needs to run one unit (picklable)."""

    ordinal: int
    unit_id: str
    unit: Any  # ivos_bench.index.protocols.TeachUnit
    protocol: str
    index_path: str
    spec: str
    params: dict[str, Any]
    seed: int
    source_text: str | None = None
    merge_sequences: frozenset[str] = frozenset()
    save_probabilities: bool = False
    save_pseudo_labels: bool = False


@dataclass
class UnitResult:
    """What a worker sends back. ``files``: (path relative to RUN_DIR, bytes);
    ``scores``: score tables (``ivos_bench.evaluate.SCORE_COLUMNS``) of its own binary
    predictions, before any merge; ``error``: see docs/runs.md."""

    ordinal: int
    status: str
    files: list[tuple[str, bytes]] = field(default_factory=list)
    scores: list[Any] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    peak_rss_mib: float = 0.0
    worker: str = ""
    error: dict[str, Any] | None = None
    frames: int = 0


class OutputError(Exception):
    """A segmenter returned something the harness cannot use."""


def unit_seed(run_seed: int, unit_id: str) -> int:
    """The seed of one unit: a hash of the run's seed and the unit id, in [0, 2**31)."""
    digest = hashlib.sha256(f"{run_seed}\0{unit_id}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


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


# One open index per worker process (Dask worker threads share it).
_INDEXES: dict[str, Any] = {}
_INDEX_LOCK = threading.Lock()


def open_index_cached(path: str) -> Any:
    """``ivos_bench.open_index(path)``, opened once per process."""
    with _INDEX_LOCK:
        if path not in _INDEXES:
            from ivos_bench import open_index

            _INDEXES[path] = open_index(path)
        return _INDEXES[path]


def _peak_rss_mib() -> float:
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1024.0 * 1024.0) if sys.platform == "darwin" else rss / 1024.0


def _seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.manual_seed(seed)


def _warm(idx: Any) -> None:
    """Load the index's tables before helper threads share it (their caches fill lazily)."""
    table = getattr(idx, "table", None)
    if callable(table):
        for name in ("sequences", "frames", "objects", "masks", "regions"):
            try:
                table(name)
            except Exception:  # a table this index does not have
                continue


def _names(idx: Any, sequence_id: str) -> dict[int, str]:
    frames = idx.frames(sequence=sequence_id)
    return {int(i): str(n) for i, n in zip(frames["frame_index"], frames["name"], strict=True)}


def _sequence_row(idx: Any, sequence_id: str) -> dict[str, Any]:
    rows = idx.sequences(sequence=sequence_id)
    if len(rows) == 0:
        raise IvosError(f"sequence {sequence_id!r} is not in the index", file=idx.path)
    return {str(k): v for k, v in rows.iloc[0].to_dict().items()}


def _object_mask(idx: Any, sequence_id: str, frame_index: int, instance: str | None,
                 object_ids: Sequence[int] | None) -> NDArray[np.bool_]:
    """Ground truth of the unit's object in one frame (void counts as background)."""
    if instance is not None:
        return np.asarray(idx.instance_mask(sequence_id, frame_index, instance), dtype=bool)
    labels = np.asarray(idx.mask(sequence_id, frame_index))
    if object_ids:
        return np.isin(labels, list(object_ids))
    return (labels != 0) & (labels != 255)


class _Clock:
    """Accumulates segmenter time per frame."""

    def __init__(self) -> None:
        self.per_frame: list[float] = []


_PREFETCH = 2  # frames read ahead of the segmenter
_IN_FLIGHT = 8  # scored frames waiting for encoding/scoring at most


def _prefetched(idx: Any, sequence_id: str, feed: list[int], pool: ThreadPoolExecutor,
                load_time: list[float]) -> Iterator[np.ndarray]:
    """The images of ``feed`` in order, read ``_PREFETCH`` ahead on ``pool``; the time
    spent waiting for them is added to ``load_time[0]``."""
    ahead: deque[Future[np.ndarray]] = deque()
    nxt = 0
    while nxt < len(feed) and len(ahead) < _PREFETCH:
        ahead.append(pool.submit(idx.image, sequence_id, feed[nxt]))
        nxt += 1
    try:
        while ahead:
            t0 = time.perf_counter()
            image = ahead.popleft().result()
            load_time[0] += time.perf_counter() - t0
            if nxt < len(feed):
                ahead.append(pool.submit(idx.image, sequence_id, feed[nxt]))
                nxt += 1
            yield image
    finally:
        for f in ahead:
            f.cancel()


def _run_sequence(seg: Segmenter, idx: Any, sequence_id: str, feed: list[int],
                  clock: _Clock, pool: ThreadPoolExecutor
                  ) -> Iterator[tuple[int, tuple[int, int], Any]]:
    """Yield (frame_index, (H, W), output) for every frame of ``feed``, timing only the
    segmenter (frames are read ahead on ``pool``)."""
    seg.begin_sequence(sequence_id, list(feed))
    load_time = [0.0]
    if not seg.uses_video_context():
        for i, image in zip(feed, _prefetched(idx, sequence_id, feed, pool, load_time),
                            strict=True):
            t0 = time.perf_counter()
            out = seg.segment(image)
            clock.per_frame.append(time.perf_counter() - t0)
            yield i, image.shape[:2], out
        return
    shapes: list[tuple[int, int]] = []

    def frames() -> Iterator[np.ndarray]:
        for image in _prefetched(idx, sequence_id, feed, pool, load_time):
            shapes.append(image.shape[:2])
            yield image

    produced = 0
    gen = iter(seg.segment_video(frames()))
    while True:
        load_time[0] = 0.0
        t0 = time.perf_counter()
        try:
            out = next(gen)
        except StopIteration:
            break
        clock.per_frame.append(time.perf_counter() - t0 - load_time[0])
        if produced >= len(feed):
            raise OutputError(f"segment_video yielded more than the {len(feed)} frames it got")
        yield feed[produced], shapes[min(produced, len(shapes) - 1)], out
        produced += 1
    if produced < len(feed):
        raise OutputError(f"segment_video yielded {produced} results for {len(feed)} frames")


def staging_path(ordinal: int, label: int, sequence_id: str, name: str) -> str:
    """Where a unit's probability of object ``label`` waits for the merge (RUN_DIR-relative)."""
    return f"units/{ordinal}/staging/{label}/{sequence_id}/{name}.png"


class _Post:
    """Encodes (one helper thread) and scores (another) the scored frames, each in
    submission order, so that the segmenter does not wait for them; at most
    ``_IN_FLIGHT`` frames are pending. Files and scores come out in frame order."""

    def __init__(self, idx: Any, task: UnitTask, result: UnitResult,
                 on_frame: Callable[[int], None] | None) -> None:
        self.idx, self.task, self.result, self.on_frame = idx, task, result, on_frame
        self.encoder = ThreadPoolExecutor(1, thread_name_prefix="ivos-encode")
        self.scorer = ThreadPoolExecutor(1, thread_name_prefix="ivos-score")
        self.pending: deque[Future[None]] = deque()
        self.chunk: dict[int, NDArray[Any]] = {}

    def _submit(self, pool: ThreadPoolExecutor, fn: Callable[..., None], *args: Any) -> None:
        while len(self.pending) >= 2 * _IN_FLIGHT:
            self.pending.popleft().result()
        self.pending.append(pool.submit(fn, *args))

    def frame(self, ev: Any, i: int, name: str, out: Output, label: int, merge: bool) -> None:
        # q now: out.arr may be the segmenter's buffer, reused for its next frame
        q = out.q() if merge or self.task.save_probabilities else None
        self._submit(self.encoder, self._encode, ev.sequence_id, name, out.fg, q, label, merge)
        self._submit(self.scorer, self._score, ev, i, out.fg, label)

    def end_evaluation(self, ev: Any) -> None:
        self._submit(self.scorer, self._flush, ev)

    def _encode(self, seq: str, name: str, fg: NDArray[np.bool_], q: NDArray[np.uint8] | None,
                label: int, merge: bool) -> None:
        task = self.task
        if merge:
            assert q is not None
            self.result.files.append((staging_path(task.ordinal, label, seq, name),
                                      encode_grey_png(q)))
        else:
            labels = fg.view(np.uint8) if label == 1 else fg.view(np.uint8) * np.uint8(label)
            self.result.files.append((f"predictions/{seq}/{name}.png", encode_label_png(labels)))
        if q is not None and task.save_probabilities:
            self.result.files.append((f"probabilities/{seq}/{label}/{name}.png",
                                      encode_grey_png(q)))

    def _score(self, ev: Any, i: int, fg: NDArray[np.bool_], label: int) -> None:
        # one scored object: the boolean map (no id check needed); else the label map
        self.chunk[i] = fg if len(ev.object_ids) == 1 else fg.view(np.uint8) * np.uint8(label)
        if len(self.chunk) >= _SCORE_CHUNK:
            self._flush(ev)
        self.result.frames += 1
        if self.on_frame is not None:
            self.on_frame(1)

    def _flush(self, ev: Any) -> None:
        if self.chunk:
            self.result.scores.append(_score(self.idx, ev, self.chunk))
            self.chunk = {}

    def finish(self) -> None:
        """Wait for everything; re-raises the first error of a helper thread."""
        try:
            while self.pending:
                self.pending.popleft().result()
        finally:
            self.close()

    def close(self) -> None:
        self.encoder.shutdown(wait=True, cancel_futures=True)
        self.scorer.shutdown(wait=True, cancel_futures=True)


def taught_objects(unit: Any) -> list[int | None]:
    """How a unit is taught: ``[None]`` once for the whole unit, or, for a mask-given unit
    of several objects (``semi-supervised`` on a multi-object video), once per object id
    with that object's own mask (a segmenter segments one object)."""
    ids = sorted({int(o) for e in unit.evaluations for o in e.object_ids})
    if unit.masks_given and unit.instance is None and len(ids) > 1:
        return list(ids)
    return [None]


def prediction_labels_of(unit: Any) -> list[tuple[str, int]]:
    """(sequence_id, label) of every prediction a unit makes, in order."""
    out = []
    for obj in taught_objects(unit):
        for ev in unit.evaluations:
            ids = sorted(int(o) for o in ev.object_ids)
            if obj is None:
                out.append((ev.sequence_id, ids[0] if ids else 1))
            elif obj in ids:
                out.append((ev.sequence_id, obj))
    return out


def execute_unit(task: UnitTask, idx: Any = None,
                 on_frame: Callable[[int], None] | None = None) -> UnitResult:
    """Run ``task``; ``idx`` (an open index) saves opening ``task.index_path``;
    ``on_frame(n)`` is called as frames are scored (progress)."""
    t_start = time.perf_counter()
    result = UnitResult(task.ordinal, "done", worker=f"{socket.gethostname()}:{os.getpid()}")
    where: dict[str, Any] = {"sequence_id": task.unit.teach_sequence_id, "frame_index": None}
    clock = _Clock()
    teach_s = [0.0]
    reader = ThreadPoolExecutor(1, thread_name_prefix="ivos-read")
    post: _Post | None = None
    try:
        if idx is None:
            idx = open_index_cached(task.index_path)
        _warm(idx)
        post = _Post(idx, task, result, on_frame)
        for obj in taught_objects(task.unit):
            _teach_and_segment(task, idx, obj, post, reader, clock, teach_s, result, where)
        post.finish()
    except Exception as exc:
        result.status = "failed"
        message = str(exc)
        if isinstance(exc, OutputError):
            message = f"sequence {where['sequence_id']}, frame {where['frame_index']}: {exc}"
        result.error = {"type": type(exc).__name__, "message": message,
                        "traceback": traceback.format_exc(), **where}
        result.files = []
        result.scores = []
    finally:
        reader.shutdown(wait=True, cancel_futures=True)
        if post is not None:
            post.close()
    wall = time.perf_counter() - t_start
    seg_s = float(sum(clock.per_frame))
    n = len(clock.per_frame)
    result.timings = {
        "teach_s": round(teach_s[0], 6), "segment_s": round(seg_s, 6), "frames": float(n),
        "segment_ms_mean": round(1e3 * seg_s / n, 4) if n else 0.0,
        "segment_ms_p50": round(1e3 * float(np.percentile(clock.per_frame, 50)), 4) if n else 0.0,
        "segment_ms_p95": round(1e3 * float(np.percentile(clock.per_frame, 95)), 4) if n else 0.0,
        "segment_ms_max": round(1e3 * max(clock.per_frame), 4) if n else 0.0,
        "harness_s": round(max(0.0, wall - teach_s[0] - seg_s), 6), "wall_s": round(wall, 6)}
    result.peak_rss_mib = round(_peak_rss_mib(), 2)
    return result


def _teach_and_segment(task: UnitTask, idx: Any, obj: int | None, post: _Post,
                       reader: ThreadPoolExecutor, clock: _Clock, teach_s: list[float],
                       result: UnitResult, where: dict[str, Any]) -> None:
    """One fresh segmenter: teach it the unit (or its object ``obj``), segment every
    evaluation (of ``obj``), hand the outputs to ``post``."""
    from ivos_bench.harness.discovery import resolve
    from ivos_bench.harness.params import build_config

    unit = task.unit
    cls = resolve(task.spec, source_text=task.source_text).cls
    config = build_config(cls.Config, task.params, cls.name or task.spec)
    seed = task.seed if obj is None else unit_seed(task.seed, f"object {obj}")
    _seed_everything(seed)
    seg = cls(config)
    teach_seq = unit.teach_sequence_id
    teach_frames = [int(i) for i in unit.teach_frames]
    evaluations = [e for e in unit.evaluations
                   if obj is None or obj in {int(o) for o in e.object_ids}]
    where.update(sequence_id=teach_seq, frame_index=None)
    row = _sequence_row(idx, teach_seq)
    images = [idx.image(teach_seq, i) for i in teach_frames]
    masks = None
    if unit.masks_given:
        own = [obj] if obj is not None else next(
            (list(e.object_ids) for e in unit.evaluations if e.sequence_id == teach_seq), None)
        masks = [_object_mask(idx, teach_seq, i, unit.instance, own) for i in teach_frames]
    extras: dict[str, Any] = {}
    if cls.is_oracle:
        eval_ids = {e.sequence_id: [obj] if obj is not None else list(e.object_ids)
                    for e in evaluations}

        def oracle(sequence_id: str, frame_index: int) -> NDArray[np.bool_]:
            return _object_mask(idx, sequence_id, int(frame_index), unit.instance,
                                eval_ids.get(sequence_id))

        extras[ORACLE_KEY] = oracle
    category = row.get("category")
    work_dir = tempfile.mkdtemp(prefix="ivos-unit-")
    try:
        info = TeachInfo(protocol=task.protocol, sequence_id=teach_seq,
                         frame_indices=tuple(teach_frames), instance=unit.instance,
                         category=None if category is None else str(category),
                         fps=float(row.get("fps") or 30.0), dataset=str(idx.info.name),
                         seed=seed, work_dir=work_dir, extras=extras)
        t0 = time.perf_counter()
        seg.teach(images, masks, info)
        teach_s[0] += time.perf_counter() - t0
        del images, masks
        if task.save_pseudo_labels:
            sub = task.unit_id if obj is None else f"{task.unit_id}/{obj}"
            result.files += _pseudo_label_files(seg, idx, sub, teach_seq, teach_frames)
        for ev in evaluations:
            if obj is not None:
                ev = dataclasses.replace(ev, object_ids=(obj,))
            _segment_evaluation(task, idx, seg, ev, teach_seq, teach_frames, post, reader,
                                clock, where)
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)


def _segment_evaluation(task: UnitTask, idx: Any, seg: Segmenter, ev: Any, teach_seq: str,
                        teach_frames: list[int], post: _Post, reader: ThreadPoolExecutor,
                        clock: _Clock, where: dict[str, Any]) -> None:
    seq = ev.sequence_id
    where.update(sequence_id=seq, frame_index=None)
    names = _names(idx, seq)
    scored = sorted(int(i) for i in ev.frame_indices)
    if not scored:
        return
    object_ids = sorted(int(o) for o in ev.object_ids)
    label = object_ids[0] if object_ids else 1
    wanted = set(scored)
    if seg.uses_video_context():
        # teaching frames are not fed again unless the protocol scores them
        skip = (set(teach_frames) - wanted) if seq == teach_seq else set()
        feed = [i for i in sorted(names) if i <= scored[-1] and i not in skip]
        missing = wanted - set(feed)
        if missing:
            raise IvosError(f"scored frames {sorted(missing)[:5]} are not frames of "
                            f"sequence {seq}")
    else:
        feed = scored
    merge = seq in task.merge_sequences
    for i, shape, out in _run_sequence(seg, idx, seq, feed, clock, reader):
        if i not in wanted:
            continue
        where["frame_index"] = i
        post.frame(ev, i, names[i], validate(out, shape), label, merge)
    post.end_evaluation(ev)


def _pseudo_label_files(seg: Segmenter, idx: Any, folder: str, teach_seq: str,
                        teach_frames: list[int]) -> list[tuple[str, bytes]]:
    labels = seg.pseudo_labels()
    if labels is None:
        return []
    labels = list(labels)
    if len(labels) != len(teach_frames):
        raise OutputError(f"pseudo_labels() returned {len(labels)} maps for "
                          f"{len(teach_frames)} teaching frames")
    names = _names(idx, teach_seq)
    files = []
    for i, pl in zip(teach_frames, labels, strict=True):
        arr = np.asarray(pl)
        height, width = (int(v) for v in idx.image(teach_seq, i).shape[:2])
        if arr.shape != (height, width) or arr.dtype != np.uint8:
            raise OutputError(f"pseudo-label of teaching frame {i} is {arr.dtype} {arr.shape}, "
                              f"expected uint8 {(height, width)}")
        if np.any((arr != 0) & (arr != 1) & (arr != 255)):
            raise OutputError(f"pseudo-label of teaching frame {i} has values other than "
                              "0, 1 and 255")
        files.append((f"pseudo_labels/{folder}/{names[i]}.png", encode_grey_png(arr)))
    return files
