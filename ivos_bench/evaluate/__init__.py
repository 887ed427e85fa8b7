"""Evaluation: the index's ground truth x predicted label maps -> per-frame scores and tables.

``score_sequence`` scores in-memory predictions of one ``Evaluation`` (the harness calls
it); ``evaluate_results`` scores a results folder under a protocol. Both use
:mod:`ivos_bench.metrics` only; docs/metrics.md gives every definition.
"""

from __future__ import annotations

from ivos_bench.evaluate.aggregate import (
    DAVIS_COLUMNS,
    GLOBAL_COLUMNS,
    PER_OBJECT_COLUMNS,
    davis_summary,
    fbms_prf,
    global_table,
    miou,
    per_object_table,
)
from ivos_bench.evaluate.result import EvaluationResult
from ivos_bench.evaluate.results import prediction_path, read_prediction
from ivos_bench.evaluate.run import evaluate_results
from ivos_bench.evaluate.scoring import SCORE_COLUMNS, empty_scores, score_sequence, sort_scores

__all__ = [
    "DAVIS_COLUMNS",
    "GLOBAL_COLUMNS",
    "PER_OBJECT_COLUMNS",
    "SCORE_COLUMNS",
    "EvaluationResult",
    "davis_summary",
    "empty_scores",
    "evaluate_results",
    "fbms_prf",
    "global_table",
    "miou",
    "per_object_table",
    "prediction_path",
    "read_prediction",
    "score_sequence",
    "sort_scores",
]
