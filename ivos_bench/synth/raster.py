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


def _crosses(p: np.ndarray, q: np.ndarray, loops: list[np.ndarray]) -> bool:
    """Whether segment p-q properly crosses an edge of any closed loop (touching at an
    endpoint or running along an edge does not count)."""
    for loop in loops:
        a, b = loop, np.roll(loop, -1, axis=0)

        def orient(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
            return np.sign((v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1])
                           - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0]))

        d1, d2 = orient(p, q, a), orient(p, q, b)
        d3, d4 = orient(a, b, p), orient(a, b, q)
        if np.any((d1 * d2 < 0) & (d3 * d4 < 0)):
            return True
    return False


def _bridge(merged: np.ndarray, other: np.ndarray, obstacles: list[np.ndarray],
            strict: bool = True) -> np.ndarray | None:
    """Splice loop ``other`` (a hole, or another component) into ``merged`` through a
    zero-width bridge walked there and back, so it adds no pixel under even-odd or
    non-zero filling (findContours gives holes the opposite orientation). The bridge joins
    the closest vertex pair whose bridge crosses no edge of ``merged``, ``other`` or
    ``obstacles`` (None when ``strict`` and there is none; else the closest pair). It
    detours through an off-lattice point so that it never runs exactly through a pixel
    centre, where fill rules could disagree."""
    d = ((merged[:, None, :] - other[None, :, :]) ** 2).sum(axis=2)
    order = np.argsort(d, axis=None, kind="stable")[:48]
    both = np.concatenate([merged, other])
    centre = (both.min(axis=0) + both.max(axis=0)) / 2
    walls = [merged, other, *obstacles]
    pick = None
    for flat in order:
        i, j = np.unravel_index(int(flat), d.shape)
        mid = (merged[i] + other[j]) / 2
        mid = mid + np.where(centre >= mid, 1.0, -1.0) * np.array([0.0137, 0.0071])
        if not (_crosses(merged[i], mid, walls) or _crosses(mid, other[j], walls)):
            pick = (int(i), int(j), mid)
            break
    if pick is None:
        if strict:
            return None
        i0, j0 = np.unravel_index(int(order[0]), d.shape)
        pick = (int(i0), int(j0), (merged[i0] + other[j0]) / 2 + np.array([0.0137, 0.0071]))
    bi, bj, bmid = pick
    loop = np.concatenate([other[bj:], other[:bj + 1]])
    return np.concatenate([merged[:bi + 1], bmid[None], loop, bmid[None], merged[bi:]])


def _loops(mask: np.ndarray) -> tuple[list[np.ndarray], list[int]]:
    """The pixel-edge boundary loops of ``mask`` and each loop's parent (-1 for an outer
    boundary, the outer's index for a hole)."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return [], []
    r0, c0 = int(rows[0]), int(cols[0])
    crop = mask[r0:int(rows[-1]) + 1, c0:int(cols[-1]) + 1]
    offset = np.array([c0, r0], dtype=np.float64)
    up = np.repeat(np.repeat(crop.astype(np.uint8), 2, axis=0), 2, axis=1)
    contours, hierarchy = cv2.findContours(up, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hierarchy is None:
        return [], []
    loops: list[np.ndarray] = []
    parents: list[int] = []
    index: dict[int, int] = {}
    for k, contour in enumerate(contours):
        pts = _snap(contour)
        if len(pts) < 3:
            continue
        index[k] = len(loops)
        loops.append(pts.astype(np.float64) + offset)
        parents.append(int(hierarchy[0][k][3]))
    parents = [index.get(p, -1) if p != -1 else -1 for p in parents]
    return loops, parents


def _merge(loops: list[np.ndarray], parents: list[int]) -> np.ndarray:
    """Join loops into one polygon: start from the largest outer boundary, then bridge in
    the nearest remaining loop whose bridge crosses nothing (a hole only after its outer)."""
    outers = [k for k, p in enumerate(parents) if p == -1]
    start = max(outers, key=lambda k: abs(cv2.contourArea(loops[k].astype(np.float32))))
    merged, done = loops[start], {start}
    while len(done) < len(loops):
        todo = [k for k in range(len(loops)) if k not in done]
        eligible = [k for k in todo if parents[k] == -1 or parents[k] in done]
        dist = {k: float(((merged[:, None] - loops[k][None]) ** 2).sum(axis=2).min())
                for k in eligible}
        eligible.sort(key=lambda k: (dist[k], k))
        joined = None
        for k in eligible:
            obstacles = [loops[m] for m in todo if m != k]
            joined = _bridge(merged, loops[k], obstacles)
            if joined is not None:
                break
        if joined is None:  # every bridge would cross something: take the nearest anyway
            k = eligible[0]
            joined = _bridge(merged, loops[k], [], strict=False)
            assert joined is not None
        merged = joined
        done.add(k)
    return merged


def trace_mask(mask: np.ndarray) -> list[np.ndarray]:
    """Polygons (float64 (N, 2) x/y, integer-valued, on pixel edges) whose pixel-centre
    rasterization is exactly ``mask``; one per 8-connected component, holes bridged in."""
    loops, parents = _loops(np.asarray(mask, dtype=bool))
    out = []
    for k, p in enumerate(parents):
        if p == -1:
            members = [k] + [m for m, q in enumerate(parents) if q == k]
            out.append(_merge([loops[m] for m in members], [-1] + [0] * (len(members) - 1)))
    return out


def mask_polygon(mask: np.ndarray) -> np.ndarray | None:
    """One polygon whose pixel-centre rasterization is exactly ``mask`` (all components
    and holes joined by zero-width bridges that cross no edge wherever the geometry
    allows), or None for an empty mask."""
    loops, parents = _loops(np.asarray(mask, dtype=bool))
    return _merge(loops, parents) if loops else None
