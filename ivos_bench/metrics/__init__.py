"""DAVIS-exact metrics on arrays: J, boundary F, statistics, multi-object label maps.

Imports nothing of the project but :mod:`ivos_bench.errors`; docs/metrics.md gives the
definitions. All scores are fractions in [0, 1].
"""

from __future__ import annotations

from ivos_bench.metrics.boundary import (
    MaskScores,
    bound_radius,
    boundary_f,
    boundary_prf,
    disk_kernel,
    score_masks,
    seg2bmap,
)
from ivos_bench.metrics.labels import VOID_LABEL, prediction_labels, score_label_maps
from ivos_bench.metrics.region import jaccard, region_precision_recall
from ivos_bench.metrics.statistics import decay_bins, statistics

__all__ = [
    "VOID_LABEL",
    "MaskScores",
    "bound_radius",
    "boundary_f",
    "boundary_prf",
    "decay_bins",
    "disk_kernel",
    "jaccard",
    "prediction_labels",
    "region_precision_recall",
    "score_label_maps",
    "score_masks",
    "seg2bmap",
    "statistics",
]
