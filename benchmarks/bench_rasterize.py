"""Polygon rasterization speed: ivos_bench.annotations.polygon_mask vs skimage and cv2.

Runnable script (``python benchmarks/bench_rasterize.py``): prints a markdown table of
median times per call and the speed-up over ``skimage.draw.polygon`` measured in the same
process (ratios, so a loaded machine still compares like with like). Also reports how many
pixels each method disagrees with the exact pixel-centre rule.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import cv2
import numpy as np
from skimage.draw import polygon as sk_polygon

from ivos_bench.annotations import polygon_mask


def star_polygon(n: int, h: int, w: int, scale: float, seed: int) -> np.ndarray:
    """A random concave, star-shaped polygon of ``n`` vertices centred in an h x w image."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    rad = rng.uniform(0.4, 1.0, n) * scale * min(h, w) / 2
    return np.stack([w / 2 + rad * 1.7 * np.cos(ang), h / 2 + rad * np.sin(ang)], axis=1)


def interleaved_median_ms(fns: list[Callable[[], object]], repeat: int,
                          block: int = 10) -> list[float]:
    """Median ms per call of each function. Each round times a block of ``block``
    consecutive calls of every function in turn, so that a change of machine load hits
    all of them alike, while each function runs as it does in real use (many polygons in
    a row, as when an index rasterizes a sequence) rather than with caches flushed by the
    other methods before every single call."""
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, ts in zip(fns, times, strict=True):
            t = time.perf_counter()
            for _ in range(block):
                fn()
            ts.append((time.perf_counter() - t) / block)
    return [statistics.median(ts) * 1e3 for ts in times]


def skimage_mask(pts: np.ndarray, h: int, w: int) -> np.ndarray:
    # skimage tests pixel centres at integer coordinates: shift by half a pixel
    rr, cc = sk_polygon(pts[:, 1] - 0.5, pts[:, 0] - 0.5, (h, w))
    m = np.zeros((h, w), dtype=bool)
    m[rr, cc] = True
    return m


def cv2_mask(pts: np.ndarray, h: int, w: int) -> np.ndarray:
    m = np.zeros((h, w), dtype=np.uint8)
    shift = 8
    fixed = np.round((pts - 0.5) * (1 << shift)).astype(np.int32)
    cv2.fillPoly(m, [fixed], 1, lineType=cv2.LINE_8, shift=shift)
    return m.astype(bool)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=15, help="rounds")
    ap.add_argument("--block", type=int, default=10, help="consecutive calls per round")
    args = ap.parse_args()
    h, w = 480, 854
    print(f"polygon rasterization, {h}x{w}, median over {args.repeat} rounds of "
          f"{args.block} consecutive calls (ms per call)\n")
    print("| case | skimage.draw.polygon | cv2.fillPoly (not exact) | ivos polygon_mask "
          "| speed-up vs skimage | px differing from exact: skimage / cv2 |")
    print("|---|---|---|---|---|---|")
    for n, scale, label in [(40, 0.9, "40 vertices, large"), (40, 0.35, "40 vertices, small"),
                            (200, 0.9, "200 vertices, large")]:
        pts = star_polygon(n, h, w, scale, seed=n)
        exact = polygon_mask(pts, h, w)
        t_sk, t_cv, t_iv = interleaved_median_ms(
            [lambda pts=pts: skimage_mask(pts, h, w), lambda pts=pts: cv2_mask(pts, h, w),
             lambda pts=pts: polygon_mask(pts, h, w)], args.repeat, args.block)
        d_sk = int((skimage_mask(pts, h, w) ^ exact).sum())
        d_cv = int((cv2_mask(pts, h, w) ^ exact).sum())
        print(f"| {label} ({int(exact.sum())} px) | {t_sk:.3f} | {t_cv:.3f} | {t_iv:.3f} "
              f"| {t_sk / t_iv:.0f}x | {d_sk} / {d_cv} |")


if __name__ == "__main__":
    main()
