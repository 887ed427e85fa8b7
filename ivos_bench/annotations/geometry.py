"""Small exact geometry helpers shared by readers, writers and rasterization."""

from __future__ import annotations

import numpy as np

from ivos_bench.errors import IvosError


def circle_through(points: np.ndarray) -> tuple[float, float, float]:
    """Centre x, y and radius of the circle through 3 points (VIA 3 extreme circle).

    Raises IvosError when the points are collinear (no such circle)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] < 3:
        raise IvosError(f"an extreme circle needs 3 points, got {pts.shape[0]}")
    (ax, ay), (bx, by), (cx, cy) = pts[:3]
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    if d == 0.0 or not np.isfinite(d):
        raise IvosError("the 3 points of an extreme circle are collinear")
    a2, b2, c2 = ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy
    ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d
    uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d
    return float(ux), float(uy), float(np.hypot(ax - ux, ay - uy))
