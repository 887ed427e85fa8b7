"""A plain reference implementation of the DAVIS metrics, written from the definitions.

Loops over pixels, no cropping, no OpenCV: slow and obviously correct. The tests and
benchmarks/bench_metrics.py compare ``ivos_bench.metrics`` against it.
"""

from __future__ import annotations

import math

import numpy as np


def ref_radius(h: int, w: int, bound_th: float) -> float:
    if bound_th >= 1:
        return float(bound_th)
    return float(math.ceil(bound_th * math.sqrt(h * h + w * w)))


def ref_disk_offsets(r: float) -> list[tuple[int, int]]:
    n = math.floor(r)
    return [(dy, dx) for dy in range(-n, n + 1) for dx in range(-n, n + 1)
            if dy * dy + dx * dx <= r * r]


def ref_bmap(seg: np.ndarray) -> np.ndarray:
    h, w = seg.shape
    s = seg.astype(bool)
    b = np.zeros((h, w), dtype=bool)
    for y in range(h):
        for x in range(w):
            last_row, last_col = y == h - 1, x == w - 1
            if last_row and last_col:
                b[y, x] = False
            elif last_row:
                b[y, x] = s[y, x] != s[y, x + 1]
            elif last_col:
                b[y, x] = s[y, x] != s[y + 1, x]
            else:
                b[y, x] = ((s[y, x] != s[y, x + 1]) or (s[y, x] != s[y + 1, x])
                           or (s[y, x] != s[y + 1, x + 1]))
    return b


def _matched(src: np.ndarray, other: np.ndarray, offsets: list[tuple[int, int]]) -> int:
    h, w = src.shape
    count = 0
    for y, x in zip(*np.nonzero(src), strict=True):
        for dy, dx in offsets:
            yy, xx = y + dy, x + dx
            if 0 <= yy < h and 0 <= xx < w and other[yy, xx]:
                count += 1
                break
    return count


def ref_prf(gt: np.ndarray, pred: np.ndarray, void: np.ndarray | None = None,
            bound_th: float = 0.008) -> tuple[float, float, float]:
    g = gt.astype(bool)
    p = pred.astype(bool)
    if void is not None:
        g = g & ~void.astype(bool)
        p = p & ~void.astype(bool)
    gb, pb = ref_bmap(g), ref_bmap(p)
    n_g, n_p = int(gb.sum()), int(pb.sum())
    if n_g == 0 and n_p == 0:
        return 1.0, 1.0, 1.0
    if n_p == 0:
        return 1.0, 0.0, 0.0
    if n_g == 0:
        return 0.0, 1.0, 0.0
    offsets = ref_disk_offsets(ref_radius(*g.shape, bound_th))
    precision = _matched(pb, gb, offsets) / n_p
    recall = _matched(gb, pb, offsets) / n_g
    f = 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)
    return precision, recall, f


def ref_jaccard(gt: np.ndarray, pred: np.ndarray, void: np.ndarray | None = None) -> float:
    inter = union = 0
    for gv, pv, vv in zip(gt.ravel().astype(bool), pred.ravel().astype(bool),
                          (np.zeros(gt.size, bool) if void is None else void.ravel().astype(bool)),
                          strict=True):
        if vv:
            continue
        inter += int(gv and pv)
        union += int(gv or pv)
    return 1.0 if union == 0 else inter / union


def ref_statistics(values: list[float]) -> tuple[float, float, float]:
    n = len(values)
    mean = sum(values) / n
    recall = sum(1 for v in values if v > 0.5) / n
    # linspace(1, n, 5)[i] = 1 + i (n - 1) / 4, rounded half up, minus 1
    edges = [math.floor(1 + i * (n - 1) / 4 + 0.5) - 1 for i in range(5)]
    first = values[edges[0]:edges[1] + 1]
    last = values[edges[3]:edges[4] + 1]
    return mean, recall, sum(first) / len(first) - sum(last) / len(last)


def official_style_prf(gt: np.ndarray, pred: np.ndarray, void: np.ndarray | None = None,
                       bound_th: float = 0.008) -> tuple[float, float, float]:
    """davis2017-evaluation ``f_measure`` transcribed: whole-image boundary maps, cv2.dilate
    with the skimage disk, np.sum. Vectorised, so usable at 480x854."""
    import cv2
    from skimage.morphology import disk

    keep = np.ones(gt.shape, bool) if void is None else ~void.astype(bool)
    fg = _official_bmap(pred.astype(bool) & keep)
    gtb = _official_bmap(gt.astype(bool) & keep)
    r = ref_radius(*gt.shape, bound_th)
    kernel = disk(r).astype(np.uint8)
    fg_dil = cv2.dilate(fg.astype(np.uint8), kernel)
    gt_dil = cv2.dilate(gtb.astype(np.uint8), kernel)
    n_fg, n_gt = np.sum(fg), np.sum(gtb)
    if n_fg == 0 and n_gt > 0:
        p, rec = 1.0, 0.0
    elif n_fg > 0 and n_gt == 0:
        p, rec = 0.0, 1.0
    elif n_fg == 0 and n_gt == 0:
        p, rec = 1.0, 1.0
    else:
        p = float(np.sum(fg * gt_dil) / n_fg)
        rec = float(np.sum(gtb * fg_dil) / n_gt)
    f = 0.0 if p + rec == 0 else 2 * p * rec / (p + rec)
    return p, rec, f


def _official_bmap(seg: np.ndarray) -> np.ndarray:
    e = np.zeros_like(seg)
    s = np.zeros_like(seg)
    se = np.zeros_like(seg)
    e[:, :-1] = seg[:, 1:]
    s[:-1, :] = seg[1:, :]
    se[:-1, :-1] = seg[1:, 1:]
    b = seg ^ e | seg ^ s | seg ^ se
    b[-1, :] = seg[-1, :] ^ e[-1, :]
    b[:, -1] = seg[:, -1] ^ s[:, -1]
    b[-1, -1] = 0
    return b
