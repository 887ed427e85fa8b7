"""Clamped cubic splines through way-points and their sampling at frame times.

One ``scipy.interpolate.CubicSpline(t, q, bc_type="clamped")`` per joint (C2, zero
velocity at both ends). Outside ``[t0, tN]`` the robot is at rest at the end: position
held, velocity and acceleration 0 (docs/data-layout.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ivos_bench.trajectory.waypoints import Waypoints


@dataclass(frozen=True)
class JointSpline:
    """The fitted spline (all joints at once) and its time range in seconds."""

    spline: CubicSpline
    t0: float
    t1: float


def fit_spline(waypoints: Waypoints) -> JointSpline:
    """Fit the clamped cubic spline of every joint through ``waypoints``."""
    cs = CubicSpline(waypoints.t, waypoints.q, axis=0, bc_type="clamped")
    return JointSpline(cs, float(waypoints.t[0]), float(waypoints.t[-1]))


def sample(js: JointSpline, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position (rad), velocity (rad/s), acceleration (rad/s^2) at ``times`` (s), each (T, 7).

    Times outside the way-points' range are clamped to the nearest end, with velocity and
    acceleration 0 there.
    """
    times = np.asarray(times, dtype=np.float64)
    inside = (times >= js.t0) & (times <= js.t1)
    tc = np.clip(times, js.t0, js.t1)
    pos = js.spline(tc)
    vel = js.spline(tc, 1)
    acc = js.spline(tc, 2)
    vel[~inside] = 0.0
    acc[~inside] = 0.0
    return pos, vel, acc
