"""The index's trajectories table -> robot joint time series (:mod:`ivos_bench.viz.series`).

The table (docs/index-schema.md) has one row per sample: ``kind`` says what it is
(``waypoint``: a kinesthetic-teaching way-point; ``sample``: the clamped spline sampled at
a frame's timestamp; ``recorded``: the robot's own trajectory.csv), ``time_s`` on the
robot's clock, ``frame_index`` for frame samples, and per joint j = 1..7 ``q<j>``,
``dq<j>``, ``ddq<j>`` (rad, rad/s, rad/s²; null where not defined). Joints are named
``a1`` .. ``a7`` as in ``waypoints.csv``.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import rerun as rr

from ivos_bench.errors import IvosError
from ivos_bench.viz.blueprint import Paths
from ivos_bench.viz.log import SequenceTimeline
from ivos_bench.viz.series import log_joint_profiles, log_recorded, log_waypoints

_KINDS = {"waypoint": "waypoint", "waypoints": "waypoint", "sample": "sample",
          "samples": "sample", "spline": "sample", "recorded": "recorded",
          "trajectory": "recorded", "executed": "recorded"}
_Q = re.compile(r"^q(\d+)$")


def _joints(table: pd.DataFrame) -> list[int]:
    return sorted(int(m.group(1)) for c in table.columns if (m := _Q.match(str(c))))


def _matrix(df: pd.DataFrame, prefix: str, joints: list[int]) -> np.ndarray | None:
    cols = [f"{prefix}{j}" for j in joints]
    if not all(c in df.columns for c in cols):
        return None
    arr = df[cols].to_numpy(np.float64, na_value=np.nan)
    return None if np.all(np.isnan(arr)) else arr


def trajectory_kinds(table: pd.DataFrame) -> pd.Series:
    """Each row's kind, normalised to ``sample``, ``waypoint`` or ``recorded`` (plural and
    older spellings accepted; anything else is kept, lower-cased)."""
    return table["kind"].map(lambda k: _KINDS.get(str(k).lower(), str(k).lower()))


def rows_of_kind(table: pd.DataFrame, kind: str) -> pd.DataFrame:
    """The rows of one (normalised) ``kind``, in time order (then ``row``)."""
    part = table[trajectory_kinds(table) == kind]
    order = [c for c in ("time_s", "row") if c in part.columns]
    return part.sort_values(order, kind="stable")


def log_trajectory_table(rec: rr.RecordingStream, p: Paths, timeline: SequenceTimeline,
                         table: pd.DataFrame | None) -> bool:
    """Log a sequence's trajectories; returns whether there was anything to log."""
    if table is None or table.empty:
        return False
    joints = _joints(table)
    if "kind" not in table.columns or "time_s" not in table.columns or not joints:
        raise IvosError("trajectories table lacks kind, time_s or q<j> columns")
    names = [f"a{j}" for j in joints]
    logged = False
    for kind in ("sample", "waypoint", "recorded"):
        part = rows_of_kind(table, kind)
        if not len(part):
            continue
        times = part["time_s"].to_numpy(np.float64)
        pos = _matrix(part, "q", joints)
        if pos is None:
            continue
        if kind == "sample":
            frames = (part["frame_index"].to_numpy(np.int64)
                      if "frame_index" in part.columns and part["frame_index"].notna().all()
                      else None)
            log_joint_profiles(rec, p, names, times, frames, pos, _matrix(part, "dq", joints),
                               _matrix(part, "ddq", joints))
        elif kind == "waypoint":
            log_waypoints(rec, p, names, times, pos, timeline)
        else:
            log_recorded(rec, p, names, times, pos)
        logged = True
    return logged
