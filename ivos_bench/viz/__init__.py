"""Browse IVOS in rerun: frames, ground truth, polygons, runs' predictions, probabilities,
pseudo-labels, per-frame scores and robot trajectories (docs/viewer.md).

Two layers: core functions on plain arrays/DataFrames (:mod:`~ivos_bench.viz.log`,
:mod:`~ivos_bench.viz.series`) and a thin layer that reads an index and RUN_DIRs
(:func:`log_sequence`, :func:`write_recording`). Importing this package imports rerun.
"""

from __future__ import annotations

from ivos_bench.viz.blueprint import Paths, RunLayout, SequenceLayout, make_blueprint, paths
from ivos_bench.viz.classes import class_table, object_class_id
from ivos_bench.viz.log import (
    Polygon,
    SequenceTimeline,
    log_annotation_context,
    log_images,
    log_polygons,
    log_probabilities,
    log_scalars,
    log_segmentations,
)
from ivos_bench.viz.recording import (
    default_rrd_name,
    log_recording,
    stream_recording,
    write_recording,
)
from ivos_bench.viz.runs import Run, load_run
from ivos_bench.viz.sequence import log_sequence
from ivos_bench.viz.series import log_joint_profiles, log_recorded, log_scores, log_waypoints

__all__ = [
    "Paths",
    "Polygon",
    "Run",
    "RunLayout",
    "SequenceLayout",
    "SequenceTimeline",
    "class_table",
    "default_rrd_name",
    "load_run",
    "log_annotation_context",
    "log_images",
    "log_joint_profiles",
    "log_polygons",
    "log_probabilities",
    "log_recorded",
    "log_recording",
    "log_scalars",
    "log_scores",
    "log_segmentations",
    "log_sequence",
    "log_waypoints",
    "make_blueprint",
    "object_class_id",
    "paths",
    "stream_recording",
    "write_recording",
]
