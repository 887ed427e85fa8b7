"""Time series: per-frame scores of runs and robot joint profiles, on plain arrays and
DataFrames.

Scores (the per-frame scores table of docs/runs.md) go to ``<seq>/scores/J|F/<run>/<object>``
and ``<seq>/scores/IoU/<run>`` (the frame's mean J over the scored objects; equal to J for
one object). Robot joints go to ``<seq>/robot/position|velocity|acceleration/<joint>``
(frame and time timelines), the way-points to ``<seq>/robot/waypoints/<joint>`` as markers
(time, and the nearest frame), the recorded (controller) trajectory to
``<seq>/robot/recorded/<joint>`` (time timeline only: it is sampled between frames).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import rerun as rr

from ivos_bench.errors import IvosError
from ivos_bench.viz.blueprint import Paths
from ivos_bench.viz.classes import object_label
from ivos_bench.viz.log import SequenceTimeline, log_scalars, log_series_style


def log_scores(rec: rr.RecordingStream, p: Paths, timeline: SequenceTimeline, run: str,
               scores: pd.DataFrame) -> int:
    """Log one run's per-frame J, F (per object) and IoU (per frame) of one sequence.

    ``scores`` has columns ``frame_index, object_id, J, F`` and optionally ``instance``
    (rows of other sequences must already be filtered out). Returns the rows logged.
    """
    if scores.empty:
        return 0
    missing = [c for c in ("frame_index", "object_id", "J", "F") if c not in scores.columns]
    if missing:
        raise IvosError(f"scores lack column(s) {', '.join(missing)}")
    df = scores.sort_values(["object_id", "frame_index"], kind="stable")
    instances = df["instance"] if "instance" in df.columns else pd.Series(None, index=df.index)
    for _, group in df.groupby("object_id", sort=True):
        label = object_label(int(group["object_id"].iloc[0]), instances.loc[group.index].iloc[0])
        frames = group["frame_index"].to_numpy(np.int64)
        times = timeline.times_of(frames)
        for metric in ("J", "F"):
            entity = p.score(metric, run, label)
            log_series_style(rec, entity, f"{run} {label}")
            log_scalars(rec, entity, frames, times, group[metric].to_numpy(np.float64))
    per_frame = df.groupby("frame_index", sort=True)["J"].mean()
    frames = per_frame.index.to_numpy(np.int64)
    entity = p.score("IoU", run)
    log_series_style(rec, entity, f"{run} IoU")
    log_scalars(rec, entity, frames, timeline.times_of(frames), per_frame.to_numpy(np.float64))
    return len(df)


def _check_joint_array(name: str, values: np.ndarray, n: int, joints: int) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != (n, joints):
        raise IvosError(f"{name} must have shape ({n}, {joints}), got {arr.shape}")
    return arr


def log_joint_profiles(rec: rr.RecordingStream, p: Paths, joint_names: Sequence[str],
                       times_s: np.ndarray, frames: np.ndarray | None,
                       position: np.ndarray, velocity: np.ndarray | None = None,
                       acceleration: np.ndarray | None = None) -> None:
    """Log (T, J) joint positions [rad], velocities [rad/s] and accelerations [rad/s²]
    sampled at ``times_s`` (and at ``frames`` when they are frame samples)."""
    t = np.asarray(times_s, dtype=np.float64)
    n, j = t.size, len(joint_names)
    for quantity, values in (("position", position), ("velocity", velocity),
                             ("acceleration", acceleration)):
        if values is None:
            continue
        arr = _check_joint_array(quantity, values, n, j)
        for k, joint in enumerate(joint_names):
            entity = p.robot(quantity, joint)
            log_series_style(rec, entity, joint)
            log_scalars(rec, entity, frames, t, arr[:, k])


def log_waypoints(rec: rr.RecordingStream, p: Paths, joint_names: Sequence[str],
                  times_s: np.ndarray, positions: np.ndarray,
                  timeline: SequenceTimeline | None = None) -> None:
    """Mark the (W, J) way-points as series points; with ``timeline`` they are placed on
    the ``frame`` timeline too, at the frame nearest in time."""
    t = np.asarray(times_s, dtype=np.float64)
    arr = _check_joint_array("way-points", positions, t.size, len(joint_names))
    frames = timeline.nearest_frames(t) if timeline is not None and t.size else None
    for k, joint in enumerate(joint_names):
        entity = p.robot("waypoints", joint)
        log_series_style(rec, entity, f"{joint} way-point", points=True)
        log_scalars(rec, entity, frames, t, arr[:, k])


def log_recorded(rec: rr.RecordingStream, p: Paths, joint_names: Sequence[str],
                 times_s: np.ndarray, positions: np.ndarray) -> None:
    """Log the robot's recorded (T, J) joint trajectory on the ``time`` timeline."""
    t = np.asarray(times_s, dtype=np.float64)
    arr = _check_joint_array("recorded trajectory", positions, t.size, len(joint_names))
    for k, joint in enumerate(joint_names):
        entity = p.robot("recorded", joint)
        log_series_style(rec, entity, f"{joint} recorded")
        log_scalars(rec, entity, None, t, arr[:, k])
