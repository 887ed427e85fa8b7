"""Run one teaching unit on a worker: teach, segment, validate, score, encode.

:func:`execute_unit` is what every executor runs (in-process, in a local process pool, or
as a Dask task). It opens the index itself (once per process), builds a fresh segmenter,
and returns a :class:`UnitResult` holding the encoded files (paths relative to
``RUN_DIR``), the score rows and the timings; it never writes ``RUN_DIR`` and never raises
for a segmenter's failure (the failure is in the result).
"""

from __future__ import annotations

import dataclasses
import functools
import os
import random
import resource
import shutil
import socket
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ivos_bench import run_folder as rf
from ivos_bench.errors import IvosError
from ivos_bench.harness.feed import SegmentClock, read_images, run_sequence
from ivos_bench.harness.index_cache import open_index_cached
from ivos_bench.harness.outputs import OutputError, validate
from ivos_bench.harness.plan import taught_objects, unit_seed
from ivos_bench.harness.post import FramePost
from ivos_bench.png import encode_grey_png
from ivos_bench.segmenter import ORACLE_KEY, Segmenter, TeachInfo
from ivos_bench.storage import StorageSettings, apply_settings

#: A finished evaluated sequence of a unit: (the object it was taught, None for the whole
#: unit; the sequence id). ``UnitTask.done`` lists those a resumed unit skips.
PartKey = tuple[int | None, str]


@dataclass(frozen=True)
class UnitTask:
    """Everything a worker needs to run one unit (picklable). ``index_path``: a folder or
    a URI the worker can open; ``storage``: the client's storage options
    (:func:`ivos_bench.storage.settings`), applied in the worker before it opens the index
    (worker processes do not see the client's ``--storage-option``s; they may hold
    credentials and are never written anywhere); ``done``: evaluated sequences finished
    before an interruption, not segmented again (the unit is still taught,
    deterministically from its seed)."""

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
    done: frozenset[PartKey] = frozenset()
    storage: StorageSettings | None = None


@dataclass
class SequencePart:
    """One evaluated sequence of a unit, finished while the unit goes on: its files
    (RUN_DIR-relative) and score tables, sent so that an interrupted unit keeps it."""

    ordinal: int
    key: PartKey
    files: list[tuple[str, bytes]]
    scores: list[Any]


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


@dataclass
class _UnitState:
    """Where a unit is (for its error) and how long it has taught."""

    where: dict[str, Any]
    clock: SegmentClock = field(default_factory=SegmentClock)
    teach_s: float = 0.0

    def at(self, sequence_id: str, frame_index: int | None = None) -> None:
        self.where.update(sequence_id=sequence_id, frame_index=frame_index)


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


def _sequence_row(idx: Any, sequence_id: str) -> dict[str, Any]:
    rows = idx.sequences(sequence=sequence_id)
    if len(rows) == 0:
        raise IvosError(f"sequence {sequence_id!r} is not in the index", file=idx.path)
    return {str(k): v for k, v in rows.iloc[0].to_dict().items()}


def _object_mask(idx: Any, sequence_id: str, frame_index: int, instance: str | None,
                 object_ids: list[int] | None) -> NDArray[np.bool_]:
    """Ground truth of the unit's object in one frame (void counts as background)."""
    if instance is not None:
        return np.asarray(idx.instance_mask(sequence_id, frame_index, instance), dtype=bool)
    labels = np.asarray(idx.mask(sequence_id, frame_index))
    if object_ids:
        return np.isin(labels, list(object_ids))
    return (labels != 0) & (labels != 255)


def execute_unit(task: UnitTask, idx: Any = None,
                 on_frame: Callable[[int], None] | None = None,
                 on_part: Callable[[SequencePart], None] | None = None) -> UnitResult:
    """Run ``task``; ``idx`` (an open index) saves opening ``task.index_path``;
    ``on_frame(n)`` is called as frames are scored (progress). With ``on_part``, each
    evaluated sequence but the unit's last is handed over as a :class:`SequencePart` as
    soon as it is done (and is then not in the result; the last one is in the result, sent
    right after it); without it everything is in the result."""
    t_start = time.perf_counter()
    result = UnitResult(task.ordinal, "done", worker=f"{socket.gethostname()}:{os.getpid()}")
    state = _UnitState({"sequence_id": task.unit.teach_sequence_id, "frame_index": None})
    reader = ThreadPoolExecutor(1, thread_name_prefix="ivos-read")
    post: FramePost | None = None
    try:
        if idx is None:
            apply_settings(task.storage)
            idx = open_index_cached(task.index_path)
        _warm(idx)
        post = FramePost(idx, task.ordinal, task.save_probabilities, result.files,
                         result.scores, on_frame)
        objects = taught_objects(task.unit)
        todo = [(obj, ev.sequence_id) for obj in objects for ev in task.unit.evaluations
                if (obj is None or obj in {int(o) for o in ev.object_ids})
                and (obj, ev.sequence_id) not in task.done]
        for obj in objects:
            _teach_and_segment(task, idx, obj, post, reader, state, result, on_part,
                               todo[-1] if todo else None)
        post.finish()
    except Exception as exc:
        result.status = "failed"
        message = str(exc)
        if isinstance(exc, OutputError):
            message = (f"sequence {state.where['sequence_id']}, frame "
                       f"{state.where['frame_index']}: {exc}")
        result.error = {"type": type(exc).__name__, "message": message,
                        "traceback": traceback.format_exc(), **state.where}
        result.files = []
        result.scores = []
    finally:
        reader.shutdown(wait=True, cancel_futures=True)
        if post is not None:
            post.close()
            result.frames = post.frames
    result.timings = _timings(state, time.perf_counter() - t_start)
    result.peak_rss_mib = round(_peak_rss_mib(), 2)
    return result


def _timings(state: _UnitState, wall: float) -> dict[str, float]:
    per_frame = state.clock.per_frame
    seg_s = float(sum(per_frame))
    n = len(per_frame)
    return {
        "teach_s": round(state.teach_s, 6), "segment_s": round(seg_s, 6), "frames": float(n),
        "segment_ms_mean": round(1e3 * seg_s / n, 4) if n else 0.0,
        "segment_ms_p50": round(1e3 * float(np.percentile(per_frame, 50)), 4) if n else 0.0,
        "segment_ms_p95": round(1e3 * float(np.percentile(per_frame, 95)), 4) if n else 0.0,
        "segment_ms_max": round(1e3 * max(per_frame), 4) if n else 0.0,
        "harness_s": round(max(0.0, wall - state.teach_s - seg_s), 6), "wall_s": round(wall, 6)}


@functools.lru_cache(maxsize=16)
def _registered(name: str) -> type[Segmenter]:
    """The class of the segmenter registered as ``name``, looked up once per process (the
    entry-point scan costs tens of ms, once per unit before; the class is the same object
    each time, as the module stays imported)."""
    from ivos_bench.harness.discovery import resolve

    return resolve(name).cls


def _teach_and_segment(task: UnitTask, idx: Any, obj: int | None, post: FramePost,
                       reader: ThreadPoolExecutor, state: _UnitState, result: UnitResult,
                       on_part: Callable[[SequencePart], None] | None,
                       last: PartKey | None) -> None:
    """One fresh segmenter: teach it the unit (or its object ``obj``), segment every
    evaluation (of ``obj``) not done yet, hand the outputs to ``post`` (and each finished
    sequence but the unit's ``last`` to ``on_part``)."""
    from ivos_bench.harness.discovery import resolve
    from ivos_bench.harness.params import build_config

    unit = task.unit
    cls = (_registered(task.spec) if ":" not in task.spec else
           resolve(task.spec, source_text=task.source_text).cls)
    config = build_config(cls.Config, task.params, cls.name or task.spec)
    seed = task.seed if obj is None else unit_seed(task.seed, f"object {obj}")
    _seed_everything(seed)
    seg = cls(config)
    teach_seq = unit.teach_sequence_id
    teach_frames = [int(i) for i in unit.teach_frames]
    evaluations = [e for e in unit.evaluations
                   if obj is None or obj in {int(o) for o in e.object_ids}]
    state.at(teach_seq)
    row = _sequence_row(idx, teach_seq)
    images = read_images(idx, teach_seq, teach_frames, reader)
    # the teaching frames this segmenter is also fed, kept as read (teach may alter its own)
    fed = {i for e in evaluations if e.sequence_id == teach_seq for i in e.frame_indices}
    kept = {i: img.copy() for i, img in zip(teach_frames, images, strict=True) if i in fed}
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
        state.teach_s += time.perf_counter() - t0
        del images, masks
        if task.save_pseudo_labels:
            folder = task.unit_id if obj is None else f"{task.unit_id}/{obj}"
            result.files += _pseudo_label_files(seg, idx, folder, teach_seq, teach_frames)
        for ev in evaluations:
            if (obj, ev.sequence_id) in task.done:
                continue
            if obj is not None:
                ev = dataclasses.replace(ev, object_ids=(obj,))
            _segment_evaluation(task, idx, seg, ev, teach_seq, teach_frames, post, reader,
                                state, kept if ev.sequence_id == teach_seq else None)
            if on_part is not None and (obj, ev.sequence_id) != last:
                files, scores = post.drain()
                on_part(SequencePart(task.ordinal, (obj, ev.sequence_id), files, scores))
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)


def _segment_evaluation(task: UnitTask, idx: Any, seg: Segmenter, ev: Any, teach_seq: str,
                        teach_frames: list[int], post: FramePost, reader: ThreadPoolExecutor,
                        state: _UnitState, ready: dict[int, NDArray[np.uint8]] | None) -> None:
    """Segment, validate and hand over every scored frame of ``ev``; ``ready``: frame ->
    image already read (the teaching frames of this sequence), used up."""
    from ivos_bench.evaluate.scoring import frame_names

    seq = ev.sequence_id
    state.at(seq)
    names = frame_names(idx, seq)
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
    for i, shape, out in run_sequence(seg, idx, seq, feed, state.clock, reader, ready):
        if i not in wanted:
            continue
        state.at(seq, i)
        post.frame(ev, i, names[i], validate(out, shape), label, merge)
    post.end_evaluation(ev)


def _pseudo_label_files(seg: Segmenter, idx: Any, folder: str, teach_seq: str,
                        teach_frames: list[int]) -> list[tuple[str, bytes]]:
    from ivos_bench.evaluate.scoring import frame_names

    labels = seg.pseudo_labels()
    if labels is None:
        return []
    labels = list(labels)
    if len(labels) != len(teach_frames):
        raise OutputError(f"pseudo_labels() returned {len(labels)} maps for "
                          f"{len(teach_frames)} teaching frames")
    names = frame_names(idx, teach_seq)
    allowed = (rf.PSEUDO_NEGATIVE_VALUE, rf.PSEUDO_POSITIVE_VALUE, rf.PSEUDO_IGNORED_VALUE)
    files = []
    row = idx.sequences(sequence=teach_seq).iloc[0]  # the frame size, without decoding one
    height, width = int(row["height"]), int(row["width"])
    for i, pl in zip(teach_frames, labels, strict=True):
        arr = np.asarray(pl)
        if arr.shape != (height, width) or arr.dtype != np.uint8:
            raise OutputError(f"pseudo-label of teaching frame {i} is {arr.dtype} {arr.shape}, "
                              f"expected uint8 {(height, width)}")
        if not np.isin(arr, allowed).all():
            raise OutputError(f"pseudo-label of teaching frame {i} has values other than "
                              f"{allowed[0]}, {allowed[1]} and {allowed[2]}")
        files.append((rf.pseudo_label_file(folder, names[i]), encode_grey_png(arr)))
    return files
