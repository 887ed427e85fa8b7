"""Exact polygon rasterization and mask tracing under the pixel-centre convention.

Pixel (row r, column c) covers [c, c+1) x [r, r+1) and belongs to a polygon when its
centre (c + 0.5, r + 0.5) is inside it (even-odd rule and tie rule of
``ivos_bench.annotations.raster.polygon_mask``). :func:`fill_polygons` is the renderer's
fill, so a rendered object's pixels are exactly its polygon's rasterization.
:func:`trace_mask` goes the other way: it returns integer-vertex polygons that run along
pixel edges, whose rasterization is exactly the mask (holes are joined to their outer
boundary by zero-width bridges, so one VIA polygon can carry them).
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from ivos_bench.annotations.raster import polygon_mask


def fill_polygons(polygons: Sequence[np.ndarray], height: int, width: int) -> np.ndarray:
    """Union of polygons (float (N, 2) x/y arrays, each even-odd) rasterized at pixel
    centres into a bool (height, width) mask: the project's own rule
    (:func:`ivos_bench.annotations.raster.polygon_mask`), so that what is drawn is what
    a loader rasterizes from the same polygon."""
    out = np.zeros((height, width), dtype=bool)
    for pts in polygons:
        out |= polygon_mask(np.asarray(pts, dtype=np.float64), height, width)
    return out


def _snap(contour: np.ndarray) -> np.ndarray:
    """Map contour points of the 2x nearest-upsampled mask (sub-pixel indices X, Y) to the
    pixel-edge corners they sit on: ceil(X / 2), ceil(Y / 2)."""
    pts = contour.reshape(-1, 2).astype(np.int64)
    pts = (pts + 1) // 2
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
    pts = pts[keep]
    if len(pts) > 1 and np.all(pts[0] == pts[-1]):
        pts = pts[:-1]
    return _drop_collinear(pts)


def _drop_collinear(pts: np.ndarray) -> np.ndarray:
    if len(pts) < 4:
        return pts
    prev, nxt = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
    cross = (pts[:, 0] - prev[:, 0]) * (nxt[:, 1] - pts[:, 1]) - (
        pts[:, 1] - prev[:, 1]) * (nxt[:, 0] - pts[:, 0])
    dot = (pts[:, 0] - prev[:, 0]) * (nxt[:, 0] - pts[:, 0]) + (
        pts[:, 1] - prev[:, 1]) * (nxt[:, 1] - pts[:, 1])
    keep = (cross != 0) | (dot < 0)  # keep corners and U-turns (bridges)
    return pts[keep] if keep.sum() >= 3 else pts


def _bridge(outer: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Splice loop ``other`` (a hole, or another component) into ``outer`` through a
    zero-width bridge between their closest vertices. The bridge is walked there and back,
    so it adds no pixel under even-odd or non-zero filling (findContours gives holes the
    opposite orientation). It detours through an off-lattice point so that it never runs
    exactly through a pixel centre, where fill rules could disagree."""
    d = ((outer[:, None, :] - other[None, :, :]) ** 2).sum(axis=2)
    i, j = np.unravel_index(int(np.argmin(d)), d.shape)
    mid = (outer[i] + other[j]) / 2 + np.array([0.0137, 0.0071])
    loop = np.concatenate([other[j:], other[:j + 1]])
    return np.concatenate([outer[:i + 1], mid[None], loop, mid[None], outer[i:]])


def trace_mask(mask: np.ndarray, min_area: int = 1) -> list[np.ndarray]:
    """Polygons (float64 (N, 2) x/y, integer-valued, on pixel edges) whose pixel-centre
    rasterization is exactly ``mask``; one per 8-connected component of at least
    ``min_area`` pixels, holes bridged in."""
    mask = np.asarray(mask, dtype=bool)
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return []
    r0, c0 = int(rows[0]), int(cols[0])
    crop = mask[r0:int(rows[-1]) + 1, c0:int(cols[-1]) + 1]
    offset = np.array([c0, r0], dtype=np.float64)
    up = np.repeat(np.repeat(crop.astype(np.uint8), 2, axis=0), 2, axis=1)
    contours, hierarchy = cv2.findContours(up, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hierarchy is None:
        return []
    hier = hierarchy[0]
    polygons: list[np.ndarray] = []
    for k, contour in enumerate(contours):
        if hier[k][3] != -1:  # a hole: handled with its parent
            continue
        outer = _snap(contour).astype(np.float64)
        if len(outer) < 3:
            continue
        area = cv2.contourArea(outer.astype(np.float32))
        if area < min_area:
            continue
        child = hier[k][2]
        while child != -1:
            hole = _snap(contours[child])
            if len(hole) >= 3:
                outer = _bridge(outer, hole.astype(np.float64))
            child = hier[child][0]
        polygons.append(outer + offset)
    return polygons


def mask_polygon(mask: np.ndarray) -> np.ndarray | None:
    """One polygon whose pixel-centre rasterization is exactly ``mask`` (all components
    and holes joined by zero-width bridges), or None for an empty mask."""
    parts = trace_mask(mask)
    if not parts:
        return None
    merged = parts[0]
    for part in parts[1:]:
        merged = _bridge(merged, part)
    return merged
