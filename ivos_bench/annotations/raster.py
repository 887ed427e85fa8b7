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


_amax = np.maximum.reduce
_amin = np.minimum.reduce
_runs = np.zeros(0, dtype=bool)


def _alternating(n: int) -> np.ndarray:
    """False, True, False, ... of length ``n`` (read-only; a cached array grown on demand)."""
    global _runs
    if len(_runs) < n:
        runs = np.zeros(max(n, 2 * len(_runs), 1024), dtype=bool)
        runs[1::2] = True
        runs.flags.writeable = False
        _runs = runs
    return _runs[:n]


def polygon_mask(points_xy: np.ndarray, height: int, width: int) -> np.ndarray:
    """bool (height, width) mask of the polygon ``points_xy`` (N, 2 x/y, pixels, not
    closed: the last vertex joins the first) under the even-odd pixel-centre rule above.
    Vertices may lie off the image. Fewer than 3 vertices give an empty mask.
    Raises IvosError for non-finite or absurd (> 1e9 px) coordinates."""
    _check_size(height, width)
    pts = np.asarray(points_xy, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1:] != (2,):
        pts = pts.reshape(-1, 2)
    n = len(pts)
    if n and not float(_amax(np.abs(pts), axis=None)) <= MAX_COORD:  # also catches NaN
        if not np.all(np.isfinite(pts)):
            raise IvosError("polygon has a non-finite vertex coordinate")
        raise IvosError(f"polygon vertex coordinate beyond ±{MAX_COORD:g} px")
    if n < 3 or height == 0 or width == 0:
        return np.zeros((height, width), dtype=bool)
    # A fixed, small number of numpy calls on arrays of N edges or T crossings whatever
    # the polygon (the fixed cost is what small polygons pay), then one pass over the box.
    # first(v), the smallest integer k with k + 0.5 >= v, is computed exactly as
    # c - (v <= c - 0.5) with c = ceil(v) (c - 1 < v <= c; c - 0.5 is exact below 2**52).
    ring = np.concatenate((pts, pts[:1]))  # closed: edge i joins ring[i] and ring[i + 1]
    y = ring[:, 1]
    ky = np.ceil(y)
    ky -= y <= ky - 0.5
    np.maximum(ky, 0, out=ky)
    np.minimum(ky, height, out=ky)
    # edge i crosses the centre lines of rows [first(min y), first(max y)), exactly the
    # rows where (y0 <= r + 0.5) != (y1 <= r + 0.5); first() is monotone, so per vertex
    rows_lo = np.minimum(ky[:-1], ky[1:])
    counts_f = np.maximum(ky[:-1], ky[1:])
    counts_f -= rows_lo
    counts = counts_f.astype(np.intp)
    ends = counts.cumsum()
    total = int(ends[-1])
    if total == 0:
        return np.zeros((height, width), dtype=bool)
    # per edge x0, y0, x1 - x0, y1 - y0 and (first row - number of its first crossing),
    # repeated once per crossing in one call
    offset = rows_lo  # (reusing its memory) first row + counts - ends
    offset += counts_f
    offset -= ends
    edge = np.concatenate((ring[:-1], ring[1:] - ring[:-1], offset[:, None]), axis=1)
    c = edge.repeat(counts, axis=0)
    r = np.arange(total, dtype=np.float64)  # the crossing's row (exact small integers)
    r += c[:, 4]
    # x = x0 + (y - y0) * (x1 - x0) / (y1 - y0) at y = r + 0.5, in that order
    xc = r + 0.5
    xc -= c[:, 1]
    xc *= c[:, 2]
    xc /= c[:, 3]
    xc += c[:, 0]
    # a crossing at x toggles the centres c + 0.5 < x, i.e. the columns [0, first(x)):
    # inside = [k1, k2) U [k3, k4) ... with the k of a row sorted. first() is monotone,
    # so sorting k sorts x; clipping k to [0, width] changes no centre.
    k = np.ceil(xc)
    k -= xc <= k - 0.5
    np.maximum(k, 0, out=k)
    np.minimum(k, width, out=k)
    # Each k as a flat position in the row-major box of rows [r0, r1), columns [c0, c1)
    # (the whole image when the box is most of it: no copy then). k = c1 is the next
    # row's first position, which keeps each row's crossings together once sorted.
    # Sorted, the positions cut the box into runs out, in, out, ..., out (each row has
    # an even number of crossings): np.repeat writes them in one pass.
    r0, r1 = int(_amin(ky)), int(_amax(ky))
    c0, c1 = int(_amin(k)), int(_amax(k))
    if 2 * (r1 - r0) * (c1 - c0) > height * width:
        r0, r1, c0, c1 = 0, height, 0, width
    ncols = c1 - c0
    r -= r0
    r *= ncols
    r += k
    cuts = np.empty(total + 2, dtype=np.intp)
    cuts[0] = c0
    cuts[-1] = (r1 - r0) * ncols + c0
    cuts[1:-1] = r
    cuts[1:-1].sort()
    box = _alternating(total + 1).repeat(cuts[1:] - cuts[:-1])
    if r1 - r0 == height and ncols == width:
        return box.reshape(height, width)
    mask = np.zeros((height, width), dtype=bool)
    mask[r0:r1, c0:c1] = box.reshape(r1 - r0, ncols)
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
