"""Shapes -> exact boolean masks under the pixel-centre convention.

Convention (docs/annotations.md): continuous coordinates; pixel (r, c) covers
[c, c+1) x [r, r+1); it belongs to an area shape iff its centre (c + 0.5, r + 0.5) is
inside. Polygons use the even-odd rule with a half-open tie rule: an edge from
(x0, y0) to (x1, y1) crosses the row centre line y = r + 0.5 iff (y0 <= y) != (y1 <= y),
at x = x0 + (y - y0) * (x1 - x0) / (y1 - y0) (float64, in that order); a centre px is
inside iff an odd number of crossings lie strictly right of it (x > px). So a centre on
a left boundary is in, one on a right or bottom boundary is out, and a VIA rect of
width w covers exactly w columns. Rect, circle and ellipse use the same half-open idea.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from ivos_bench.annotations.geometry import circle_through
from ivos_bench.annotations.model import Shape, ShapeKind
from ivos_bench.errors import IvosError

#: Vertex coordinates beyond this many pixels are refused (garbage, and float overflow).
MAX_COORD = 1e9


def _check_size(height: int, width: int) -> None:
    if height < 0 or width < 0:
        raise IvosError(f"mask size must be non-negative, got {height}x{width}")


def _first_center_at_or_after(v: np.ndarray) -> np.ndarray:
    """Smallest integer k with k + 0.5 >= v, exactly (fixed up after the float ceil)."""
    k = np.ceil(v - 0.5)
    k = np.where(k - 0.5 >= v, k - 1, k)
    return np.where(k + 0.5 < v, k + 1, k)


def polygon_mask(points_xy: np.ndarray, height: int, width: int) -> np.ndarray:
    """bool (height, width) mask of the polygon ``points_xy`` (N, 2 x/y, pixels, not
    closed: the last vertex joins the first) under the even-odd pixel-centre rule above.
    Vertices may lie off the image. Fewer than 3 vertices give an empty mask.
    Raises IvosError for non-finite or absurd (> 1e9 px) coordinates."""
    _check_size(height, width)
    mask = np.zeros((height, width), dtype=bool)
    pts = np.asarray(points_xy, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1:] != (2,):
        pts = pts.reshape(-1, 2)
    if pts.size and not float(np.abs(pts).max()) <= MAX_COORD:  # also catches NaN
        if not np.all(np.isfinite(pts)):
            raise IvosError("polygon has a non-finite vertex coordinate")
        raise IvosError(f"polygon vertex coordinate beyond ±{MAX_COORD:g} px")
    if len(pts) < 3 or height == 0 or width == 0:
        return mask
    x0, y0 = pts[:, 0], pts[:, 1]
    x1, y1 = np.empty_like(x0), np.empty_like(y0)  # the next vertex (np.roll is slower)
    x1[:-1], x1[-1] = x0[1:], x0[0]
    y1[:-1], y1[-1] = y0[1:], y0[0]
    # edge i crosses the centre lines of rows [first(min y), first(max y)), exactly the
    # rows where (y0 <= r + 0.5) != (y1 <= r + 0.5)
    rows_lo = np.clip(_first_center_at_or_after(np.minimum(y0, y1)), 0, height).astype(np.intp)
    rows_hi = np.clip(_first_center_at_or_after(np.maximum(y0, y1)), 0, height).astype(np.intp)
    counts = rows_hi - rows_lo
    total = int(counts.sum())
    if total == 0:
        return mask
    e = np.repeat(np.arange(len(pts)), counts)
    r = rows_lo[e] + (np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts))
    r0, r1 = int(r.min()), int(r.max()) + 1
    y = r + 0.5
    xe, ye = x0[e], y0[e]
    xc = xe + (y - ye) * (x1[e] - xe) / (y1[e] - ye)
    r -= r0
    if r1 - r0 < 2**15:  # sort by x, then stably by row: numpy radix-sorts int16 keys
        order = np.argsort(xc)
        order = order[np.argsort(r[order].astype(np.int16), kind="stable")]
    else:
        order = np.lexsort((xc, r))
    rs, xs = r[order], xc[order]
    # each row has an even number of crossings; inside = [x1, x2) U [x3, x4) ...
    # (clipping to [-1, width + 1] keeps every comparison with centres in 0.5..width-0.5)
    cols = _first_center_at_or_after(np.clip(xs, -1.0, width + 1.0))
    np.clip(cols, 0, width, out=cols)
    lo, hi = cols[0::2], cols[1::2]
    keep = lo < hi
    rows, lo_i, hi_i = rs[0::2][keep], lo[keep].astype(np.intp), hi[keep].astype(np.intp)
    if rows.size == 0:
        return mask
    c0, c1 = int(lo_i.min()), int(hi_i.max())
    # Span starts +1, ends -1, then a running sum. The difference image is kept column-major
    # (columns as rows) because numpy's cumsum along axis 0 is vectorised across a whole
    # row and ~4x faster than along axis 1; cv2.transpose then moves the 0/1 bytes back.
    diff = np.zeros((c1 - c0 + 1, r1 - r0), dtype=np.int8)
    diff[lo_i - c0, rows] += 1  # starts are unique within a row, as are ends
    diff[hi_i - c0, rows] -= 1
    np.cumsum(diff, axis=0, dtype=np.int8, out=diff)
    mask[r0:r1, c0:c1] = cv2.transpose(diff[:-1].view(np.uint8)).view(bool)
    return mask


def _rect_mask(x: float, y: float, w: float, h: float, height: int, width: int) -> np.ndarray:
    """Centres with x <= px < x + w and y <= py < y + h (negative w/h flip the corner)."""
    if w < 0:
        x, w = x + w, -w
    if h < 0:
        y, h = y + h, -h
    mask = np.zeros((height, width), dtype=bool)
    bounds = _first_center_at_or_after(np.array([x, x + w, y, y + h], dtype=np.float64))
    c0, c1, r0, r1 = (int(np.clip(b, 0, n)) for b, n in zip(bounds, (width, width, height, height),
                                                             strict=True))
    mask[r0:r1, c0:c1] = True
    return mask


def _ellipse_mask(cx: float, cy: float, rx: float, ry: float, theta: float, height: int,
                  width: int) -> np.ndarray:
    """Centres with ((u/rx)^2 + (v/ry)^2) < 1 where (u, v) is the centre in the ellipse's
    frame rotated by ``theta`` (radians). The boundary itself is outside."""
    mask = np.zeros((height, width), dtype=bool)
    rx, ry = abs(rx), abs(ry)
    if rx == 0 or ry == 0 or height == 0 or width == 0:
        return mask
    ct, st = math.cos(theta), math.sin(theta)
    ex = math.hypot(rx * ct, ry * st)  # half extents of the rotated bounding box
    ey = math.hypot(rx * st, ry * ct)
    c0 = max(0, math.floor(cx - ex - 0.5))
    c1 = min(width, math.ceil(cx + ex + 0.5) + 1)
    r0 = max(0, math.floor(cy - ey - 0.5))
    r1 = min(height, math.ceil(cy + ey + 0.5) + 1)
    if c0 >= c1 or r0 >= r1:
        return mask
    dx = (np.arange(c0, c1, dtype=np.float64) + 0.5) - cx
    dy = (np.arange(r0, r1, dtype=np.float64) + 0.5)[:, None] - cy
    if theta == 0.0:
        inside = (dx / rx) ** 2 + (dy / ry) ** 2 < 1.0
    else:
        u = dx * ct + dy * st
        v = -dx * st + dy * ct
        inside = (u / rx) ** 2 + (v / ry) ** 2 < 1.0
    mask[r0:r1, c0:c1] = inside
    return mask


def _finite(values: list[float], what: str) -> None:
    for v in values:
        if not math.isfinite(v):
            raise IvosError(f"{what} has a non-finite parameter ({v})")
        if abs(v) > MAX_COORD:
            raise IvosError(f"{what} parameter beyond ±{MAX_COORD:g} px")


def shape_mask(shape: Shape, height: int, width: int) -> np.ndarray:
    """bool (height, width) mask of an area shape under the pixel-centre convention.

    rect: x <= px < x+w, y <= py < y+h; circle/ellipse: strictly inside (ellipse rotated
    by ``theta`` radians, x axis towards y); polygon: :func:`polygon_mask`; extreme rect:
    the bounding box of its 4 points as a rect; extreme circle: the circle through its 3
    points. Points, lines and polylines have no area: IvosError, never a silent mask.
    """
    _check_size(height, width)
    k, p = shape.kind, shape.params
    if not k.has_area:
        raise IvosError(f"a {k.value} has no area and cannot be rasterized to a mask")
    try:
        if k == ShapeKind.POLYGON:
            return polygon_mask(shape.points, height, width)
        if k == ShapeKind.RECT:
            vals = [float(p["x"]), float(p["y"]), float(p["width"]), float(p["height"])]
            _finite(vals, "rect")
            return _rect_mask(vals[0], vals[1], vals[2], vals[3], height, width)
        if k == ShapeKind.CIRCLE:
            vals = [float(p["cx"]), float(p["cy"]), float(p["r"])]
            _finite(vals, "circle")
            return _ellipse_mask(vals[0], vals[1], vals[2], vals[2], 0.0, height, width)
        if k == ShapeKind.ELLIPSE:
            vals = [float(p["cx"]), float(p["cy"]), float(p["rx"]), float(p["ry"]),
                    float(p.get("theta", 0.0))]
            _finite(vals, "ellipse")
            return _ellipse_mask(vals[0], vals[1], vals[2], vals[3], vals[4], height, width)
    except KeyError as exc:
        raise IvosError(f"{k.value} lacks parameter {exc.args[0]!r}") from None
    pts = np.asarray(shape.points, dtype=np.float64).reshape(-1, 2)
    _finite([float(v) for v in pts.ravel()], k.value)
    if k == ShapeKind.EXTREME_RECT:
        if len(pts) == 0:
            raise IvosError("an extreme rect has no points")
        (xa, ya), (xb, yb) = pts.min(axis=0), pts.max(axis=0)
        return _rect_mask(float(xa), float(ya), float(xb - xa), float(yb - ya), height, width)
    cx, cy, r = circle_through(pts)
    return _ellipse_mask(cx, cy, r, r, 0.0, height, width)
