"""The index's regions table -> outlines logged as ``rr.LineStrips2D`` at ``<seq>/polygons``.

Each region row becomes one labelled strip on its frame: polygons closed, polylines and
lines open, rect/circle/ellipse outlined from their parameters, points skipped. The
label is ``<instance or category> (<role>)``; the class id is the object's stable id
(:func:`ivos_bench.viz.classes.object_class_id`), so outlines take the segmentation's
colour.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
import rerun as rr

from ivos_bench.errors import IvosError
from ivos_bench.viz import classes as C
from ivos_bench.viz.blueprint import Paths
from ivos_bench.viz.log import Polygon, SequenceTimeline, log_polygons

_OPEN = {"polyline", "line"}
_SKIP = {"point"}
#: Vertices used to outline a circle or ellipse.
ELLIPSE_VERTICES = 48


def _get(row: Mapping[Any, Any], *names: str) -> Any:
    for n in names:
        v = row.get(n)
        if v is not None and not (isinstance(v, float) and math.isnan(v)):
            return v
    return None


def _text(v: Any) -> str | None:
    return v if isinstance(v, str) and v else None


def _ellipse(cx: float, cy: float, rx: float, ry: float, theta: float = 0.0) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, ELLIPSE_VERTICES, endpoint=False)
    x, y = rx * np.cos(a), ry * np.sin(a)
    c, s = math.cos(theta), math.sin(theta)
    return np.stack([cx + c * x - s * y, cy + s * x + c * y], axis=1)


def _params(row: Mapping[Any, Any]) -> dict[str, float]:
    raw = _get(row, "params", "shape_params")
    if isinstance(raw, str):
        import json

        raw = json.loads(raw)
    return {str(k): float(v) for k, v in dict(raw or {}).items() if v is not None}


def region_points(row: Mapping[Any, Any]) -> np.ndarray | None:
    """The outline of one region row as (N, 2) x/y, or None for shapes with no outline."""
    kind = str(_get(row, "shape", "kind", "shape_kind") or "polygon").lower()
    if kind in _SKIP:
        return None
    xs, ys = _get(row, "points_x", "xs", "all_points_x"), _get(row, "points_y", "ys",
                                                               "all_points_y")
    if xs is not None and ys is not None:
        pts = np.stack([np.asarray(xs, np.float64), np.asarray(ys, np.float64)], axis=1)
    elif (raw := _get(row, "points", "points_xy")) is not None:
        flat = np.concatenate([np.ravel(np.asarray(v, dtype=np.float64)) for v in raw]) \
            if len(raw) and not np.isscalar(raw[0]) else np.asarray(raw, dtype=np.float64)
        if flat.size % 2:
            raise IvosError("region points have an odd number of coordinates")
        pts = flat.reshape(-1, 2)
    else:
        pts = np.zeros((0, 2))
    if len(pts) >= 2:
        return pts
    p = _params(row)
    if kind == "rect" and {"x", "y", "width", "height"} <= p.keys():
        x, y, w, h = p["x"], p["y"], p["width"], p["height"]
        return np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
    if kind == "circle" and {"cx", "cy", "r"} <= p.keys():
        return _ellipse(p["cx"], p["cy"], p["r"], p["r"])
    if kind == "ellipse" and {"cx", "cy", "rx", "ry"} <= p.keys():
        return _ellipse(p["cx"], p["cy"], p["rx"], p["ry"], p.get("theta", 0.0))
    return None


def region_polygons(regions: pd.DataFrame) -> dict[int, list[Polygon]]:
    """Frame index -> outlines, in region order, from a regions table (rows without a
    frame index or an outline are skipped)."""
    out: dict[int, list[Polygon]] = {}
    if regions is None or regions.empty:
        return out
    order = [c for c in ("frame_index", "region_index", "index") if c in regions.columns]
    for row in regions.sort_values(order, kind="stable").to_dict("records"):
        frame = _get(row, "frame_index", "frame")
        if frame is None:
            continue
        pts = region_points(row)
        if pts is None:
            continue
        instance, category, role = (_text(_get(row, "instance")), _text(_get(row, "category")),
                                    _text(_get(row, "role")))
        name = instance or category or role or "region"
        label = f"{name} ({role})" if role and role != name else name
        kind = str(_get(row, "shape", "kind", "shape_kind") or "polygon").lower()
        oid = _get(row, "object_id")
        out.setdefault(int(frame), []).append(
            Polygon(pts, label, C.object_class_id(instance, category, role,
                                                  None if oid is None else int(oid)),
                    closed=kind not in _OPEN))
    return out


def log_region_table(rec: rr.RecordingStream, p: Paths, timeline: SequenceTimeline,
                     regions: pd.DataFrame | None) -> int:
    """Log a sequence's regions table as outlines; returns the number of frames logged."""
    if regions is None:
        return 0
    if "sequence_id" in regions.columns and regions["sequence_id"].nunique() > 1:
        raise IvosError("regions of several sequences given for one sequence")
    by_frame = region_polygons(regions)
    known = set(timeline.frame_indices.tolist())
    frames = sorted(f for f in by_frame if f in known)
    return log_polygons(rec, p.polygons, timeline, frames, [by_frame[f] for f in frames])
