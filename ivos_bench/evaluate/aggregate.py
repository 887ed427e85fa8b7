"""Aggregations of a per-frame scores table: DAVIS, the paper's IVOS mIoU, FBMS P/R/F.

All take the scores table of :mod:`ivos_bench.evaluate.scoring` (one row per scored
object-frame) and return fractions in [0, 1]; docs/metrics.md gives the definitions.

Each metric family is a small :class:`SplitMetric` that declares its score keys
(``ivos_bench.vocab.SCORES``) and how it combines a split's rows; :data:`METRICS` lists
them in the global table's column order, and the tables, the CLI summary and the
leaderboard's keys are derived from it. Adding a score: its :class:`~ivos_bench.vocab.ScoreKey`
in ``vocab.SCORES`` plus its computation in the family's ``combine`` (or a new family).
"""

from __future__ import annotations

import math
import warnings
from typing import ClassVar

import numpy as np
import pandas as pd

from ivos_bench.metrics import statistics
from ivos_bench.vocab import DAVIS, FBMS, IVOS, ScoreKey, scores_of


class SplitMetric:
    """One metric family: its score keys and how a split's scores combine into them."""

    family: ClassVar[str]

    @property
    def fields(self) -> tuple[ScoreKey, ...]:
        """The family's score keys, in column order."""
        return scores_of(self.family)

    @property
    def columns(self) -> list[str]:
        """The family's columns of the global table."""
        return [f.column for f in self.fields]

    def combine(self, scores: pd.DataFrame, per_object: pd.DataFrame) -> dict[str, float]:
        """Column -> value of one split: ``scores`` its object-frames, ``per_object`` its
        rows of :func:`per_object_table`."""
        raise NotImplementedError


class DavisStatistics(SplitMetric):
    """DAVIS: per-object J/F mean, recall and decay, averaged over objects; J&F."""

    family = DAVIS

    def combine(self, scores: pd.DataFrame, per_object: pd.DataFrame) -> dict[str, float]:
        return davis_summary(per_object)


class IvosMeanIoU(SplitMetric):
    """The paper's IVOS mIoU (:func:`miou`)."""

    family = IVOS

    def combine(self, scores: pd.DataFrame, per_object: pd.DataFrame) -> dict[str, float]:
        return dict(zip(self.columns, [miou(scores)], strict=True))


class FbmsPRF(SplitMetric):
    """FBMS-style pixel precision, recall and their F (:func:`fbms_prf`)."""

    family = FBMS

    def combine(self, scores: pd.DataFrame, per_object: pd.DataFrame) -> dict[str, float]:
        return dict(zip(self.columns, fbms_prf(scores), strict=True))


#: The metric families of the global table, in column order.
METRICS: tuple[SplitMetric, ...] = (DavisStatistics(), IvosMeanIoU(), FbmsPRF())
#: The DAVIS global columns, in the order davis2017-evaluation writes them.
DAVIS_COLUMNS = DavisStatistics().columns
#: Counting columns that start every global-table row.
COUNT_COLUMNS = ["Split", "Sequences", "Objects", "Frames"]
#: Columns of :func:`global_table`.
GLOBAL_COLUMNS = [*COUNT_COLUMNS, *(c for m in METRICS for c in m.columns)]
#: Columns of the summary the CLI prints (:attr:`ivos_bench.vocab.ScoreKey.shown`).
SUMMARY_COLUMNS = [*COUNT_COLUMNS, *(f.column for m in METRICS for f in m.fields if f.shown)]
#: Columns of :func:`per_object_table`.
PER_OBJECT_COLUMNS = ["Sequence", "Object", "Instance", "Split", "Frames", *DAVIS_COLUMNS]
ALL = "all"


def _split_key(scores: pd.DataFrame) -> pd.Series:
    return scores["split"].astype("string").fillna("")


def per_object_table(scores: pd.DataFrame) -> pd.DataFrame:
    """One row per (split, sequence, object): J/F mean, recall, decay over its frames in order."""
    return _per_object(scores, _split_key(scores))


def _per_object(scores: pd.DataFrame, split_key: pd.Series) -> pd.DataFrame:
    """:func:`per_object_table` with the table's :func:`_split_key` given."""
    if len(scores) == 0:
        return pd.DataFrame([], columns=PER_OBJECT_COLUMNS)
    split_codes, splits = pd.factorize(split_key, sort=True)
    seq_codes, seqs = pd.factorize(scores["sequence_id"], sort=True)
    objects = scores["object_id"].to_numpy()
    # the rows ordered by (split, sequence, object, frame), ties kept in table order
    order = np.lexsort((scores["frame_index"].to_numpy(), objects, seq_codes, split_codes))
    keys = np.stack([split_codes[order], seq_codes[order], objects[order].astype(np.int64)])
    starts = np.flatnonzero(np.r_[True, (keys[:, 1:] != keys[:, :-1]).any(axis=0)])
    stops = np.r_[starts[1:], len(order)]
    j, f = scores["J"].to_numpy()[order], scores["F"].to_numpy()[order]
    instances = scores["instance"].to_numpy()[order]
    stats = [(*statistics(j[a:b]), *statistics(f[a:b]))
             for a, b in zip(starts.tolist(), stops.tolist(), strict=True)]
    jm, jr, jd, fm, fr, fd = (np.array(c, dtype=np.float64) for c in zip(*stats, strict=True))
    firsts = keys[:, starts]
    columns = {
        "Sequence": [seqs[k] for k in firsts[1].tolist()],
        "Object": firsts[2].tolist(),
        "Instance": [None if pd.isna(v) else str(v) for v in instances[starts].tolist()],
        "Split": [splits[k] or None for k in firsts[0].tolist()],
        "Frames": (stops - starts).tolist(),
        "J&F-Mean": (jm + fm) / 2, "J-Mean": jm, "J-Recall": jr, "J-Decay": jd,
        "F-Mean": fm, "F-Recall": fr, "F-Decay": fd}
    return pd.DataFrame(columns, columns=PER_OBJECT_COLUMNS)


def _nanmean(values: pd.Series) -> float:
    """The mean of the non-NaN ``values`` (NaN when none) by ``np.nanmean``: the official
    code's ``np.mean`` where none is NaN, and pandas' ``mean`` to the bit without
    bottleneck (whose sum differs), whether or not it is installed."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=RuntimeWarning)
        return float(np.nanmean(values.to_numpy(dtype=np.float64)))


def davis_summary(per_object: pd.DataFrame) -> dict[str, float]:
    """DAVIS global numbers: each statistic averaged over objects; J&F = (J-Mean + F-Mean) / 2."""
    if len(per_object) == 0:
        return {c: math.nan for c in DAVIS_COLUMNS}
    out = {c: _nanmean(per_object[c]) for c in DAVIS_COLUMNS[1:]}
    out["J&F-Mean"] = (out["J-Mean"] + out["F-Mean"]) / 2
    return {c: out[c] for c in DAVIS_COLUMNS}


def miou(scores: pd.DataFrame) -> float:
    """The paper's IVOS mIoU: per-frame IoU averaged per sequence, then over sequences."""
    if len(scores) == 0:
        return math.nan
    per_seq = scores.groupby("sequence_id", sort=True)["J"].mean()
    return float(per_seq.mean())


def fbms_prf(scores: pd.DataFrame) -> tuple[float, float, float]:
    """FBMS-style (precision, recall, F): pixel P and R averaged over object-frames, F from them."""
    if len(scores) == 0 or "region_precision" not in scores:
        return math.nan, math.nan, math.nan
    p = _nanmean(scores["region_precision"])
    r = _nanmean(scores["region_recall"])
    return p, r, (0.0 if p + r == 0 else 2 * p * r / (p + r))


def _summary_row(name: str, scores: pd.DataFrame, per_object: pd.DataFrame) -> dict[str, object]:
    seq_codes, seqs = pd.factorize(scores["sequence_id"])  # missing ids: code -1, not in seqs
    frame_index = scores["frame_index"].to_numpy(dtype=np.int64)
    frames = 0
    if len(frame_index):  # distinct (sequence code, frame) pairs, as one int64 key each
        low = int(frame_index.min())
        span = int(frame_index.max()) - low + 1
        if span * (len(seqs) + 1) < 2**62:
            frames = int(np.unique((seq_codes.astype(np.int64) + 1) * span
                                   + (frame_index - low)).size)
        else:  # frame numbers too far apart for one key
            frames = np.unique(np.stack([seq_codes, frame_index]), axis=1).shape[1]
    row: dict[str, object] = {"Split": name, "Sequences": len(seqs),
                              "Objects": len(per_object), "Frames": frames}
    for metric in METRICS:
        row.update(metric.combine(scores, per_object))
    return row


def global_table(scores: pd.DataFrame) -> pd.DataFrame:
    """Row ``all`` (every scored object-frame), then one row per split in sorted order."""
    keys = _split_key(scores)
    per_object = _per_object(scores, keys)
    rows = [_summary_row(ALL, scores, per_object)]
    obj_split = per_object["Split"].fillna("")
    key_values = keys.to_numpy(dtype=object)
    for split in sorted(set(key_values.tolist()) - {""}):
        inside = key_values == split
        if inside.all():  # every row is in it: the numbers of row "all"
            rows.append({**rows[0], "Split": split})
            continue
        rows.append(_summary_row(split, scores[inside],
                                 per_object[(obj_split == split).to_numpy()]))
    counts = len(COUNT_COLUMNS)
    return pd.DataFrame({c: [r[c] for r in rows] if i < counts else
                         np.array([r[c] for r in rows], dtype=np.float64)
                         for i, c in enumerate(GLOBAL_COLUMNS)}, columns=GLOBAL_COLUMNS)
