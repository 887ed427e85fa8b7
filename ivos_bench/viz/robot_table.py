"""The index's trajectories table -> robot joint time series (:mod:`ivos_bench.viz.series`).

The table (docs/index-schema.md) has one row per (sample, joint): ``kind`` says what the
sample is (``waypoint``: a kinesthetic-teaching way-point; ``spline``: the clamped spline
sampled at a frame's timestamp; ``executed``: the controller's trajectory), ``time_s``
on the robot's clock, ``frame_index`` for spline samples, ``joint``, and ``position``,
``velocity``, ``acceleration`` (rad, rad/s, rad/s²; velocity/acceleration only where
they are defined).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import rerun as rr

from ivos_bench.errors import IvosError
from ivos_bench.viz.blueprint import Paths
from ivos_bench.viz.log import SequenceTimeline
from ivos_bench.viz.series import log_executed, log_joint_profiles, log_waypoints

_KINDS = {"waypoint": "waypoint", "waypoints": "waypoint", "spline": "spline",
          "sample": "spline", "samples": "spline", "executed": "executed",
          "trajectory": "executed"}


def _wide(df: pd.DataFrame, value: str, joints: list[str], by: str) -> np.ndarray:
    table = df.pivot_table(index=by, columns="joint", values=value, aggfunc="first",
                           dropna=False, sort=True)
    return table.reindex(columns=joints).to_numpy(np.float64)


def _joint_order(df: pd.DataFrame) -> list[str]:
    if "joint_index" in df.columns:
        pairs = df[["joint_index", "joint"]].drop_duplicates().sort_values("joint_index")
        return [str(j) for j in pairs["joint"]]
    return [str(j) for j in dict.fromkeys(df["joint"])]


def log_trajectory_table(rec: rr.RecordingStream, p: Paths, timeline: SequenceTimeline,
                         table: pd.DataFrame | None) -> bool:
    """Log a sequence's trajectories; returns whether there was anything to log."""
    if table is None or table.empty:
        return False
    need = [c for c in ("kind", "time_s", "joint", "position") if c not in table.columns]
    if need:
        raise IvosError(f"trajectories table lacks column(s) {', '.join(need)}")
    df = table.assign(kind=table["kind"].map(lambda k: _KINDS.get(str(k).lower(), str(k))))
    joints = _joint_order(df)
    logged = False
    spline = df[df["kind"] == "spline"]
    if len(spline):
        by = "frame_index" if "frame_index" in spline.columns else "time_s"
        times = spline.groupby(by, sort=True)["time_s"].first().to_numpy(np.float64)
        frames = (spline.groupby(by, sort=True)[by].first().to_numpy(np.int64)
                  if by == "frame_index" else None)
        cols = {q: _wide(spline, q, joints, by) if q in spline.columns else None
                for q in ("position", "velocity", "acceleration")}
        assert cols["position"] is not None
        log_joint_profiles(rec, p, joints, times, frames, cols["position"], cols["velocity"],
                           cols["acceleration"])
        logged = True
    for kind, fn in (("waypoint", "waypoints"), ("executed", "executed")):
        part = df[df["kind"] == kind]
        if not len(part):
            continue
        times = np.sort(part["time_s"].unique().astype(np.float64))
        pos = _wide(part, "position", joints, "time_s")
        if fn == "waypoints":
            log_waypoints(rec, p, joints, times, pos, timeline)
        else:
            log_executed(rec, p, joints, times, pos)
        logged = True
    return logged
