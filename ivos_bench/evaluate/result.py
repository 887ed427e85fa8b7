"""EvaluationResult: the per-frame scores of an evaluation, its aggregations and outputs."""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ivos_bench.evaluate.aggregate import (
    DAVIS_COLUMNS,
    SUMMARY_COLUMNS,
    fbms_prf,
    global_table,
    miou,
    per_object_table,
)
from ivos_bench.evaluate.davis_csv import DEFAULT_SET, official_csvs
from ivos_bench.evaluate.matching import SequenceMatch, matching_summary
from ivos_bench.evaluate.scoring import sort_scores
from ivos_bench.storage import AnyPath, as_path, output_dir, write_bytes

GLOBAL_CSV = "global_results.csv"
PER_SEQUENCE_CSV = "per-sequence_results.csv"
SCORES_PARQUET = "scores.parquet"
SUMMARY_JSON = "evaluation.json"


def _clean(v: Any) -> Any:
    if isinstance(v, float) and math.isnan(v):
        return None
    if hasattr(v, "item"):
        return _clean(v.item())
    if v is pd.NA:
        return None
    return v


def _records(df: pd.DataFrame) -> list[dict[str, Any]]:
    return [{str(k): _clean(v) for k, v in row.items()} for row in df.to_dict(orient="records")]


@dataclass(frozen=True)
class EvaluationResult:
    """Scores of one evaluation. ``scores``: one row per scored object-frame
    (``ivos_bench.evaluate.SCORE_COLUMNS``); everything else is derived from it.
    ``matching``: each sequence's assignment of predicted ids when ids were matched
    (``ivos_bench.evaluate.matching``), else None."""

    scores: pd.DataFrame
    protocol: str | None = None
    frame_rule: str = ""
    selection: str = "everything"
    results_dir: str | None = None
    index: str | None = None
    missing: tuple[str, ...] = field(default=())
    matching: tuple[SequenceMatch, ...] | None = None
    #: The aggregated tables, computed once per result (``scores`` is not to be mutated).
    _tables: dict[str, pd.DataFrame] = field(default_factory=dict, init=False, repr=False,
                                             compare=False)

    @classmethod
    def from_scores(cls, scores: pd.DataFrame, **kwargs: Any) -> EvaluationResult:
        """Wrap a scores table (e.g. a run's ``scores.parquet``) to aggregate it."""
        return cls(sort_scores(scores), **kwargs)

    def per_frame(self) -> pd.DataFrame:
        """The per-frame scores table (a copy)."""
        return self.scores.copy()

    def global_table(self) -> pd.DataFrame:
        """DAVIS global numbers, mIoU and FBMS P/R/F: row ``all`` then one row per split."""
        if "global" not in self._tables:
            self._tables["global"] = global_table(self.scores)
        return self._tables["global"].copy()

    def per_sequence(self) -> pd.DataFrame:
        """DAVIS per-sequence table: one row per (split, sequence, object)."""
        if "per_sequence" not in self._tables:
            self._tables["per_sequence"] = per_object_table(self.scores)
        return self._tables["per_sequence"].copy()

    def davis(self) -> dict[str, float]:
        """The DAVIS global numbers over everything scored (``J&F-Mean`` ... ``F-Decay``)."""
        row = self.global_table().iloc[0]
        return {c: float(row[c]) for c in DAVIS_COLUMNS}

    def miou(self, split: str | None = None) -> float:
        """The paper's mIoU of one split (or of everything scored)."""
        s = self.scores if split is None else self.scores[self.scores["split"] == split]
        return miou(s)

    def miou_per_split(self) -> dict[str, float]:
        """split -> mIoU, for each split scored."""
        return {str(s): miou(g) for s, g in self.scores.groupby("split", sort=True)}

    def fbms(self) -> tuple[float, float, float]:
        """FBMS-style (precision, recall, F) over everything scored."""
        return fbms_prf(self.scores)

    @property
    def extra_predicted_objects(self) -> int:
        """Predicted ids that matching left unassigned (ignored), over every sequence."""
        return sum(len(m.extra) for m in self.matching or ())

    def to_dict(self) -> dict[str, Any]:
        """Everything but the per-frame rows, JSON-ready (NaN -> None); ``matching`` only
        when ids were matched."""
        out: dict[str, Any] = {
            "protocol": self.protocol, "frame_rule": self.frame_rule,
            "selection": self.selection, "results": self.results_dir, "index": self.index,
            "missing": list(self.missing), "scored_object_frames": len(self.scores),
            "global": _records(self.global_table()),
            "per_sequence": _records(self.per_sequence())}
        if self.matching is not None:
            out["matching"] = matching_summary(self.matching)
        return out

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text (sorted keys, 2-space indent, trailing newline)."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=True, allow_nan=False) + "\n"

    def format_table(self) -> str:
        """The global table as aligned text, 3 decimals (what the CLI prints)."""
        table = self.global_table()
        return table[SUMMARY_COLUMNS].to_string(index=False, float_format=lambda v: f"{v:.3f}",
                                     na_rep="-")

    def output_files(self, davis_set: str = DEFAULT_SET) -> dict[str, bytes]:
        """File name -> bytes of what :meth:`write` writes (the same bytes wherever)."""
        files = {GLOBAL_CSV: _csv_bytes(self.global_table()),
                 PER_SEQUENCE_CSV: _csv_bytes(self.per_sequence())}
        buf = io.BytesIO()
        self.scores.to_parquet(buf, index=False)
        files[SCORES_PARQUET] = buf.getvalue()
        files[SUMMARY_JSON] = self.to_json().encode("utf-8")
        files.update(official_csvs(self.scores, davis_set))
        return files

    def write(self, out: str | AnyPath, *, force: bool = False,
              davis_set: str = DEFAULT_SET) -> AnyPath:
        """Write the CSVs, the scores Parquet and the JSON summary into a fresh folder ``out``.

        Besides ``global_results.csv`` and ``per-sequence_results.csv`` (every column, one
        row per split / object), the official davis2017-evaluation files
        ``global_results-<davis_set>.csv`` and ``per-sequence_results-<davis_set>.csv``
        (``ivos_bench.evaluate.davis_csv``).

        On a local disk the folder is built beside ``out`` and moved into place when
        complete; ``out`` may be a URI (``s3://...``), where each file is one object and
        a failed write removes what it wrote (``ivos_bench.storage.output_dir``). An
        existing non-empty ``out`` is refused unless ``force`` (then replaced as a whole).
        """
        files = self.output_files(davis_set)
        with output_dir(out, force=force) as dest:
            for name, data in files.items():
                if isinstance(dest, Path):
                    (dest / name).write_bytes(data)  # inside atomic_dir's staging folder
                else:
                    write_bytes(dest / name, data)
        return as_path(out)


def _csv_bytes(table: pd.DataFrame) -> bytes:
    buf = io.StringIO()
    table.to_csv(buf, index=False, lineterminator="\n")
    return buf.getvalue().encode("utf-8")
