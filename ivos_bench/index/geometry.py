"""Region geometry for the regions table: bounding box and area of a VIA shape (pixels).

Areas are of the continuous shape (shoelace for polygons, pi*r^2 for circles, ...), not a
pixel count; shapes without area (point, line, polyline) have area 0.
"""

from __future__ import annotations

import math

import numpy as np

from ivos_bench.annotations.model import Shape, ShapeKind

_min = np.minimum.reduce
_max = np.maximum.reduce


def _extreme_circle(points: np.ndarray) -> tuple[float, float, float]:
    from ivos_bench.annotations.geometry import circle_through

    return circle_through(points)


def bbox_area(shape: Shape) -> tuple[float, float, float, float, float]:
    """``(x, y, w, h, area)`` of ``shape``: the axis-aligned box and the enclosed area."""
    p = shape.params
    k = shape.kind
    if k is ShapeKind.RECT:
        return p["x"], p["y"], p["width"], p["height"], p["width"] * p["height"]
    if k is ShapeKind.CIRCLE:
        r = p["r"]
        return p["cx"] - r, p["cy"] - r, 2 * r, 2 * r, math.pi * r * r
    if k is ShapeKind.ELLIPSE:
        rx, ry, th = p["rx"], p["ry"], p.get("theta", 0.0)
        hx = math.hypot(rx * math.cos(th), ry * math.sin(th))
        hy = math.hypot(rx * math.sin(th), ry * math.cos(th))
        return p["cx"] - hx, p["cy"] - hy, 2 * hx, 2 * hy, math.pi * rx * ry
    if k is ShapeKind.EXTREME_CIRCLE:
        cx, cy, r = _extreme_circle(shape.points)
        return cx - r, cy - r, 2 * r, 2 * r, math.pi * r * r
    pts = shape.points
    if k is ShapeKind.POINT and not len(pts):
        return p["cx"], p["cy"], 0.0, 0.0, 0.0
    if not len(pts):
        return 0.0, 0.0, 0.0, 0.0, 0.0
    x0, y0 = _min(pts, axis=0)  # the ufunc reductions directly: no Python wrapper
    x1, y1 = _max(pts, axis=0)
    area = 0.0
    if k is ShapeKind.POLYGON and len(pts) >= 3:
        x, y = pts[:, 0], pts[:, 1]
        cross = float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1]))
        area = 0.5 * abs(cross + float(x[-1] * y[0] - x[0] * y[-1]))
    elif k is ShapeKind.EXTREME_RECT:
        area = float((x1 - x0) * (y1 - y0))
    return float(x0), float(y0), float(x1 - x0), float(y1 - y0), area
