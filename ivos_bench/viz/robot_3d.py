"""The robot in 3D: the arm drawn from its joint angles by forward kinematics
(:mod:`ivos_bench.trajectory.kinematics`), in step with the video.

Under ``<seq>/robot/arm`` (:meth:`Paths.robot_3d`), in metres in the robot's base frame
(z up):

- ``arm``: ``ViewCoordinates.RIGHT_HAND_Z_UP`` (static);
- ``arm/base``: the base frame's x, y, z axes as ``Arrows3D`` (static);
- ``arm/skeleton``: per frame one ``LineStrips3D`` strip through the 8 points of
  :func:`~ivos_bench.trajectory.kinematics.joint_positions` (base, DH frames 1..7);
- ``arm/joints``: the same 8 points as ``Points3D``, per frame;
- ``arm/flange_trail``: per frame the flange's path travelled so far (a ``LineStrips3D``
  of at most :data:`TRAIL_POINTS` points: every k-th sample and the current one);
- ``arm/flange_path``: the flange's path over the whole sequence (static);
- ``arm/waypoints``: the flange at each way-point, labelled ``wp <i> t=<s>s`` (static);
- ``arm/recorded_path``: the flange along the robot's recorded trajectory (static).

Per-frame rows go on the ``frame`` and ``time`` timelines with ``rr.send_columns``, at
the samples' ``frame_index`` and ``time_s`` (the same stamps as the joint plots of
:mod:`ivos_bench.viz.series`).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import rerun as rr

from ivos_bench.errors import IvosError
from ivos_bench.trajectory.kinematics import (
    DEFAULT_MODEL,
    NUM_JOINTS,
    NUM_POINTS,
    RobotModel,
    flange_position,
    joint_positions,
)
from ivos_bench.trajectory.kinematics import robot_model as resolve_model
from ivos_bench.viz.blueprint import Paths
from ivos_bench.viz.robot_table import rows_of_kind

#: Most frames per ``send_columns`` call (a frame's arm is about 200 bytes).
ARM_BATCH = 1024
#: Most flange points in one frame's travelled path (longer paths are subsampled).
TRAIL_POINTS = 256
#: Length of the drawn base axes, metres.
AXIS_LENGTH = 0.2

_ORANGE = (235, 110, 20)  # KUKA orange
_GREY = (170, 172, 178)
_PATH = (90, 140, 220)
_TRAIL = (250, 190, 40)
_WAYPOINT = (220, 40, 60)
_RECORDED = (120, 200, 120)
_Q_COLUMNS = [f"q{j}" for j in range(1, NUM_JOINTS + 1)]


def _indexes(frames: np.ndarray | None, times_s: np.ndarray) -> list[rr.TimeColumn]:
    cols = [rr.TimeColumn("time", duration=times_s)]
    if frames is not None:
        cols.insert(0, rr.TimeColumn("frame", sequence=frames))
    return cols


def trail_strips(path: np.ndarray, max_points: int = TRAIL_POINTS) -> list[np.ndarray]:
    """Per point ``k`` of an (N, 3) path, the path up to it: every ``ceil(N / max_points)``
    -th point before ``k`` and ``k`` itself (float32, at most ``max_points + 1`` points)."""
    n = len(path)
    stride = max(1, math.ceil(n / max_points))
    grid = np.arange(0, n, stride)
    pts = np.asarray(path, dtype=np.float32)
    return [pts[np.append(grid[grid < k], k)] for k in range(n)]


def _log_static(rec: rr.RecordingStream, p: Paths, flange: np.ndarray) -> None:
    rec.log(p.robot_3d(), rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(p.robot_3d("base"), rr.Arrows3D(
        origins=np.zeros((3, 3), np.float32), vectors=AXIS_LENGTH * np.eye(3, dtype=np.float32),
        colors=[(230, 60, 60), (60, 200, 60), (60, 90, 230)], labels=["x", "y", "z"]),
        static=True)
    rec.log(p.robot_3d("skeleton"), rr.LineStrips3D.from_fields(colors=_ORANGE, radii=0.02),
            static=True)
    rec.log(p.robot_3d("joints"), rr.Points3D.from_fields(colors=_GREY, radii=0.03),
            static=True)
    rec.log(p.robot_3d("flange_trail"), rr.LineStrips3D.from_fields(colors=_TRAIL, radii=0.006),
            static=True)
    rec.log(p.robot_3d("flange_path"), rr.LineStrips3D([flange.astype(np.float32)],
                                                       colors=_PATH, radii=0.003), static=True)


def log_arm(rec: rr.RecordingStream, p: Paths, model: RobotModel, times_s: np.ndarray,
            frames: np.ndarray | None, q: np.ndarray, *,
            waypoint_times_s: np.ndarray | None = None, waypoint_q: np.ndarray | None = None,
            recorded_q: np.ndarray | None = None, batch: int = ARM_BATCH) -> int:
    """Log the arm of ``model`` at (N, 7) joint angles ``q`` [rad] sampled at ``times_s``
    [s] (and at ``frames``, when they are frame samples), the flange's path, the (W, 7)
    way-points ``waypoint_q`` at ``waypoint_times_s`` and the flange along the recorded
    (R, 7) ``recorded_q``. Returns the number of poses logged."""
    t = np.asarray(times_s, dtype=np.float64)
    f = None if frames is None else np.asarray(frames, dtype=np.int64)
    pts = joint_positions(model, q).astype(np.float32)  # (N, 8, 3); checks q's shape
    if t.shape != (len(pts),) or (f is not None and f.shape != t.shape):
        raise IvosError(f"{p.robot_3d()}: times (and frames) must be 1-D, one per pose")
    flange = pts[:, -1]
    _log_static(rec, p, flange)
    trails = trail_strips(flange)
    for s in range(0, len(pts), batch):
        e = min(s + batch, len(pts))
        idx = _indexes(None if f is None else f[s:e], t[s:e])
        ones = [1] * (e - s)
        rec.send_columns(p.robot_3d("skeleton"), indexes=idx,
                         columns=rr.LineStrips3D.columns(strips=list(pts[s:e])).partition(ones))
        rec.send_columns(p.robot_3d("joints"), indexes=idx, columns=rr.Points3D.columns(
            positions=pts[s:e].reshape(-1, 3)).partition([NUM_POINTS] * (e - s)))
        rec.send_columns(p.robot_3d("flange_trail"), indexes=idx,
                         columns=rr.LineStrips3D.columns(strips=trails[s:e]).partition(ones))
    if waypoint_q is not None and len(waypoint_q):
        wt = np.asarray(waypoint_times_s, dtype=np.float64).reshape(-1)
        at = flange_position(model, waypoint_q).astype(np.float32)
        rec.log(p.robot_3d("waypoints"), rr.Points3D(
            at, radii=0.025, colors=_WAYPOINT, show_labels=True,
            labels=[f"wp {i} t={s:.2f}s" for i, s in enumerate(wt)]), static=True)
    if recorded_q is not None and len(recorded_q) > 1:
        rec.log(p.robot_3d("recorded_path"), rr.LineStrips3D(
            [flange_position(model, recorded_q).astype(np.float32)], colors=_RECORDED,
            radii=0.003), static=True)
    return len(pts)


def _finite_q(part: pd.DataFrame) -> pd.DataFrame:
    """The rows whose q1..q7 and time are all finite numbers."""
    values = part[[*_Q_COLUMNS, "time_s"]].to_numpy(np.float64, na_value=np.nan)
    return part[np.isfinite(values).all(axis=1)]


def log_arm_table(rec: rr.RecordingStream, p: Paths, table: pd.DataFrame | None,
                  model: str | RobotModel = DEFAULT_MODEL) -> str | None:
    """Draw the arm from a sequence's trajectories table (docs/index-schema.md): its
    ``sample`` rows per frame, its ``waypoint`` and ``recorded`` rows as static marks.
    Returns the robot model's name, or None when nothing was drawn (no table, no
    ``q1``..``q7`` columns, or no sample row with finite angles)."""
    arm = resolve_model(model)
    if table is None or table.empty or "kind" not in table.columns \
            or not {*_Q_COLUMNS, "time_s"} <= set(table.columns):
        return None
    samples = _finite_q(rows_of_kind(table, "sample"))
    if samples.empty:
        return None
    frames = (samples["frame_index"].to_numpy(np.int64)
              if "frame_index" in samples.columns and samples["frame_index"].notna().all()
              else None)
    way = _finite_q(rows_of_kind(table, "waypoint"))
    recorded = _finite_q(rows_of_kind(table, "recorded"))
    log_arm(rec, p, arm, samples["time_s"].to_numpy(np.float64), frames,
            samples[_Q_COLUMNS].to_numpy(np.float64),
            waypoint_times_s=way["time_s"].to_numpy(np.float64),
            waypoint_q=way[_Q_COLUMNS].to_numpy(np.float64),
            recorded_q=recorded[_Q_COLUMNS].to_numpy(np.float64))
    return arm.name
