"""Per-frame scores of one evaluated sequence: index ground truth x predicted label maps."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ivos_bench.errors import IvosError
from ivos_bench.metrics import MaskScores, prediction_labels, score_label_maps
from ivos_bench.metrics.matching import score_proposals

#: Columns of the per-frame scores table (docs/ARCHITECTURE.md, docs/runs.md), in order.
#: ``region_precision``/``region_recall`` (pixel precision/recall) feed the FBMS P/R/F.
SCORE_COLUMNS = ("sequence_id", "split", "frame_index", "name", "object_id", "instance",
                 "J", "F", "F_precision", "F_recall", "region_precision", "region_recall")
SORT_KEYS = ["sequence_id", "object_id", "frame_index"]
#: Columns of a proposal-pairs table: a scores row per (object, predicted id) pair.
PAIR_COLUMNS = (*SCORE_COLUMNS, "predicted_id")
PAIR_SORT_KEYS = ["sequence_id", "object_id", "predicted_id", "frame_index"]
_FLOATS = ("J", "F", "F_precision", "F_recall", "region_precision", "region_recall")
_STRINGS = ("sequence_id", "split", "name", "instance")


def empty_scores() -> pd.DataFrame:
    """A scores table with no rows and the right columns and dtypes."""
    return _typed(pd.DataFrame({c: [] for c in SCORE_COLUMNS}), SORT_KEYS)


def _dtype_of(column: str) -> Any:
    """The dtype of ``column`` in a canonical scores or pairs table (:func:`_typed`)."""
    if column in _STRINGS:
        return pd.StringDtype()
    return np.dtype(np.float64) if column in _FLOATS else np.dtype(np.int64)


def _in_key_order(df: pd.DataFrame, keys: list[str]) -> bool:
    """Whether the rows of ``df`` are sorted by ``keys`` (a string column first, the rest
    integers), none of them missing: what a stable sort would leave as it is."""
    if len(df) < 2:
        return True
    if df[keys[0]].isna().any():
        return False
    text = df[keys[0]].to_numpy(dtype=object)
    ints = [df[k].to_numpy(dtype=np.int64) for k in keys[1:]]
    # row i <= row i+1, compared key by key from the last: (a0, a1..) <= (b0, b1..)
    ordered = np.ones(len(df) - 1, dtype=bool)
    for a in reversed(ints):
        ordered = (a[:-1] < a[1:]) | ((a[:-1] == a[1:]) & ordered)
    ordered = (text[:-1] < text[1:]) | ((text[:-1] == text[1:]) & ordered)
    return bool(ordered.all())


def _typed(df: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    columns = PAIR_COLUMNS if "predicted_id" in keys else SCORE_COLUMNS
    if (tuple(df.columns) == columns and all(df[c].dtype == _dtype_of(c) for c in columns)
            and _in_key_order(df, keys)):
        return df.reset_index(drop=True)  # typed and sorted already: as the path below gives
    out = pd.DataFrame({c: df[c].astype(_dtype_of(c)) for c in columns})
    return out.sort_values(keys, kind="stable").reset_index(drop=True)


def typed_rows(rows: Mapping[str, list[Any]], keys: list[str]) -> pd.DataFrame:
    """``_typed(pd.DataFrame(rows), keys)`` (``keys``: :data:`SORT_KEYS` or
    :data:`PAIR_SORT_KEYS`) built column by column from the lists, without pandas' per-column
    conversions (a few times faster for one sequence's rows: a table per sequence)."""
    columns = PAIR_COLUMNS if "predicted_id" in keys else SCORE_COLUMNS
    n = len(rows["frame_index"])
    if not n or any(v is None for k in keys for v in rows[k]):
        return _typed(pd.DataFrame({c: rows[c] for c in columns}), keys)
    order: list[int] | None = None
    key_rows = list(zip(*(rows[k] for k in keys), strict=True))
    if any(key_rows[i] > key_rows[i + 1] for i in range(n - 1)):
        order = sorted(range(n), key=key_rows.__getitem__)  # stable, as sort_values'
    out: dict[str, Any] = {}
    for c in columns:
        values = rows[c] if order is None else [rows[c][i] for i in order]
        out[c] = (pd.array(values, dtype="string") if c in _STRINGS else
                  np.array(values, dtype=np.float64 if c in _FLOATS else np.int64))
    return pd.DataFrame(out)


def sort_scores(df: pd.DataFrame) -> pd.DataFrame:
    """A scores table in canonical dtypes and order (sequence_id, object_id, frame_index)."""
    return _typed(df, SORT_KEYS) if len(df) else empty_scores()


def sort_pairs(df: pd.DataFrame) -> pd.DataFrame:
    """A proposal-pairs table (:data:`PAIR_COLUMNS`) in canonical dtypes and order
    (sequence_id, object_id, predicted_id, frame_index)."""
    return _typed(df if len(df) else pd.DataFrame({c: [] for c in PAIR_COLUMNS}),
                  PAIR_SORT_KEYS)


def sequence_objects(idx: Any, sequence_id: str) -> dict[int, str | None]:
    """object_id -> instance name (or None) of every object the index knows in a sequence."""
    objs = idx.objects(sequence=sequence_id)
    return {int(k): (None if pd.isna(v) else str(v))
            for k, v in zip(objs["object_id"], objs["instance"], strict=True)}


def frame_names(idx: Any, sequence_id: str) -> dict[int, str]:
    """frame_index -> frame name (file stem; results use ``<name>.png``) of a sequence."""
    frames = idx.frames(sequence=sequence_id)
    return {int(i): str(n) for i, n in zip(frames["frame_index"], frames["name"], strict=True)}


class SequenceScorer:
    """Scores one ``Evaluation`` frame by frame (what :func:`score_sequence` does in one
    call), so that a caller can score each frame as its prediction arrives and build the
    table once. :meth:`frame` scores one frame, :meth:`take` returns the rows so far as a
    table (sorted like :func:`score_sequence`'s) and starts a new one. IvosError at
    construction when the index has no such object ids in the sequence."""

    def __init__(self, idx: Any, evaluation: Any, *, bound_th: float = 0.008,
                 proposals: bool = False) -> None:
        self.idx, self.bound_th, self.proposals = idx, bound_th, proposals
        self.seq = str(evaluation.sequence_id)
        self.split = None if evaluation.split is None else str(evaluation.split)
        self.object_ids = [int(k) for k in evaluation.object_ids]
        self.known = sequence_objects(idx, self.seq)
        unknown = [k for k in self.object_ids if k not in self.known]
        if unknown:
            raise IvosError(f"the index has no object id(s) {unknown} in sequence {self.seq!r}")
        self.names = frame_names(idx, self.seq)
        self.allowed = set(self.known)
        self.rows = self._empty()

    def _empty(self) -> dict[str, list[Any]]:
        return {c: [] for c in (PAIR_COLUMNS if self.proposals else SCORE_COLUMNS)}

    def frame(self, fi: int, pred: NDArray[np.generic] | None,
              source: str | Path | None = None) -> None:
        """Score frame ``fi`` (a frame of the sequence) against ``pred`` (None: an empty
        prediction); ``source`` names the prediction's file in errors."""
        seq, object_ids, bound_th = self.seq, self.object_ids, self.bound_th
        gt = np.asarray(self.idx.mask(seq, fi))
        where = None if source is not None else f"{seq}:{self.names[fi]}"  # in memory
        pairs: list[tuple[int, int, MaskScores]]
        if self.proposals:
            scored = score_proposals(gt, np.zeros(gt.shape, np.uint8) if pred is None else pred,
                                     object_ids, bound_th, source=source, frame=where)
            pairs = [(k, q, s) for (k, q), s in scored.items()]
        else:
            labels = (np.zeros(gt.shape, np.uint8) if pred is None else
                      prediction_labels(pred, object_ids, self.allowed, source=source,
                                        frame=where))
            scores = score_label_maps(gt, labels, object_ids, bound_th, source=source,
                                      frame=where)
            pairs = [(k, k, s) for k, s in zip(object_ids, scores, strict=True)]
        rows = self.rows
        for k, q, s in pairs:
            rows["sequence_id"].append(seq)
            rows["split"].append(self.split)
            rows["frame_index"].append(fi)
            rows["name"].append(self.names[fi])
            rows["object_id"].append(k)
            rows["instance"].append(self.known[k])
            for c in _FLOATS:
                rows[c].append(getattr(s, c))
            if self.proposals:
                rows["predicted_id"].append(q)

    def take_rows(self) -> dict[str, list[Any]]:
        """The rows scored since the last call as column -> values, in frame order,
        unsorted and untyped (what a worker sends back); starts a new set."""
        rows, self.rows = self.rows, self._empty()
        return rows

    def take(self) -> pd.DataFrame:
        """The rows scored since the last call, as a sorted table (:data:`SCORE_COLUMNS`,
        or :data:`PAIR_COLUMNS` with ``proposals``)."""
        return typed_rows(self.take_rows(), PAIR_SORT_KEYS if self.proposals else SORT_KEYS)


def score_sequence(idx: Any, evaluation: Any,
                   predictions: Mapping[int, NDArray[np.generic] | None], *,
                   allow_missing: bool = False,
                   sources: Mapping[int, str | Path] | None = None,
                   bound_th: float = 0.008, proposals: bool = False) -> pd.DataFrame:
    """Per-frame, per-object scores of one ``Evaluation`` (docs/metrics.md).

    ``evaluation``: an ``ivos_bench.index.protocols.Evaluation`` (``sequence_id,
    frame_indices, object_ids, split``); ``predictions``: frame_index -> (H, W) label map
    (object ids, or bool / 0-255 for a single scored object). A frame missing from
    ``predictions`` (or None) is an IvosError listing them, or scores as an empty
    prediction with ``allow_missing``. ``sources`` names the file of each frame in errors.
    Returns rows with :data:`SCORE_COLUMNS`, sorted by sequence, object, frame.
    ``proposals``: the predicted ids are free (not the ground truth's); every object is
    scored against every predicted id of each frame and an empty prediction, in rows
    with :data:`PAIR_COLUMNS` (``predicted_id`` 0: empty) for
    :func:`ivos_bench.evaluate.matching.match_proposals`.
    """
    rows = score_rows(idx, evaluation, predictions, allow_missing=allow_missing,
                      sources=sources, bound_th=bound_th, proposals=proposals)
    return sort_pairs(pd.DataFrame(rows)) if proposals else sort_scores(pd.DataFrame(rows))


def score_rows(idx: Any, evaluation: Any,
               predictions: Mapping[int, NDArray[np.generic] | None], *,
               allow_missing: bool = False,
               sources: Mapping[int, str | Path] | None = None,
               bound_th: float = 0.008, proposals: bool = False) -> dict[str, list[Any]]:
    """The rows of :func:`score_sequence` (same arguments, same errors) as column -> values,
    in frame order, unsorted and untyped: what a worker sends back, so that the caller
    builds one table at the end instead of one per chunk."""
    scorer = SequenceScorer(idx, evaluation, bound_th=bound_th, proposals=proposals)
    seq, names = scorer.seq, scorer.names
    frames = [int(i) for i in evaluation.frame_indices]
    missing = [i for i in frames if predictions.get(i) is None]
    if missing and not allow_missing:
        shown = ", ".join(names.get(i, str(i)) for i in missing[:10])
        more = f" and {len(missing) - 10} more" if len(missing) > 10 else ""
        raise IvosError(f"no prediction for {len(missing)} scored frame(s) of sequence {seq!r}: "
                        f"{shown}{more}")
    not_frames = [i for i in frames if i not in names]
    if not_frames:
        raise IvosError(f"sequence {seq!r} has no frame index {not_frames[:5]} in the index")
    for fi in frames:
        scorer.frame(fi, predictions.get(fi), None if sources is None else sources.get(fi))
    return scorer.take_rows()
