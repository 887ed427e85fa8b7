"""Robot trajectories: way-point files, clamped cubic splines, sampling at frame times."""

from __future__ import annotations

from ivos_bench.trajectory.spline import JointSpline, fit_spline, sample
from ivos_bench.trajectory.waypoints import Waypoints, read_waypoints

__all__ = ["JointSpline", "Waypoints", "fit_spline", "read_waypoints", "sample"]
