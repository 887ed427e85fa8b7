"""J + F per object-frame at 480x854: ivos_bench.metrics against two references, same process.

References: (1) the plain per-pixel reference of the tests (tests/metrics/metrics_reference.py,
loops, written from the definitions); (2) an official-style full-image implementation (as
davis2017-evaluation: boundary maps, cv2.dilate with the skimage disk and np.sum over the
whole frame). Every case checks that the numbers agree (to 1e-12). Target (issue 5):
>= 5x faster than the reference.

Run: .venv/bin/python benchmarks/bench_metrics.py [--repeat N] [--plain-frames K]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
from skimage.morphology import disk

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "metrics"))
from metrics_reference import ref_jaccard, ref_prf

from ivos_bench.metrics import score_masks, seg2bmap

H, W = 480, 854


def _object(rng: np.random.Generator, cy: int, cx: int, ry: int, rx: int) -> np.ndarray:
    """An irregular blob: an ellipse with a wobbly outline (polygon fill)."""
    t = np.linspace(0, 2 * np.pi, 90, endpoint=False)
    wobble = 1 + 0.12 * np.sin(5 * t + rng.uniform(0, 6)) + 0.05 * rng.standard_normal(t.size)
    pts = np.stack([cx + rx * wobble * np.cos(t), cy + ry * wobble * np.sin(t)], axis=1)
    m = np.zeros((H, W), np.uint8)
    cv2.fillPoly(m, [np.round(pts).astype(np.int32)], 1)
    return m.astype(bool)


def cases(seed: int = 0) -> list[tuple[str, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for name, (ry, rx) in (("small", (30, 40)), ("medium", (90, 120)), ("large", (190, 330))):
        for k in range(3):
            cy, cx = int(rng.integers(ry, H - ry)), int(rng.integers(rx, W - rx))
            gt = _object(rng, cy, cx, ry, rx)
            dy, dx = rng.integers(-12, 13, size=2)
            pred = _object(rng, cy + int(dy), cx + int(dx), int(ry * 0.95), int(rx * 1.05))
            out.append((f"{name}-{k}", gt, pred))
    return out


def official_style(gt: np.ndarray, pred: np.ndarray) -> tuple[float, float]:
    kernel = disk(8).astype(np.uint8)
    fb, gb = seg2bmap(pred), seg2bmap(gt)
    fd = cv2.dilate(fb.astype(np.uint8), kernel)
    gd = cv2.dilate(gb.astype(np.uint8), kernel)
    p = np.sum(fb * gd) / float(np.sum(fb))
    r = np.sum(gb * fd) / float(np.sum(gb))
    f = 0.0 if p + r == 0 else 2 * p * r / (p + r)
    union = np.sum(gt | pred)
    return float(np.sum(gt & pred) / union), float(f)


def ours(gt: np.ndarray, pred: np.ndarray) -> tuple[float, float]:
    s = score_masks(gt, pred)
    return s.J, s.F


def plain(gt: np.ndarray, pred: np.ndarray) -> tuple[float, float]:
    return ref_jaccard(gt, pred), ref_prf(gt, pred)[2]


def _per_call(fn: Callable[[np.ndarray, np.ndarray], tuple[float, float]],
              data: list[tuple[str, np.ndarray, np.ndarray]]) -> float:
    """Mean seconds per object-frame of one pass over ``data``."""
    t0 = time.perf_counter()
    for _, g, p in data:
        fn(g, p)
    return (time.perf_counter() - t0) / len(data)


def _paired(data: list[tuple[str, np.ndarray, np.ndarray]], repeat: int
            ) -> tuple[float, float, float]:
    """(ours, official-style, median ratio): the two alternate round by round, so that a
    load change on the shared machine hits both alike."""
    ours_t, off_t, ratios = [], [], []
    for _ in range(repeat):
        a = _per_call(ours, data)
        b = _per_call(official_style, data)
        ours_t.append(a)
        off_t.append(b)
        ratios.append(b / a)
    return statistics.median(ours_t), statistics.median(off_t), statistics.median(ratios)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--plain-frames", type=int, default=2,
                        help="object-frames timed with the (slow) plain reference")
    args = parser.parse_args()
    data = cases()
    cv2.setNumThreads(1)
    for name, g, p in data:  # same numbers, every case
        a, b = ours(g, p), official_style(g, p)
        assert abs(a[0] - b[0]) < 1e-12 and abs(a[1] - b[1]) < 1e-12, name
    for name, g, p in data[: args.plain_frames]:
        a, c = ours(g, p), plain(g, p)
        assert abs(a[0] - c[0]) < 1e-12 and abs(a[1] - c[1]) < 1e-12, name
    t_ours, t_off, ratio = _paired(data, args.repeat)
    t_plain = _per_call(plain, data[: args.plain_frames])
    t_ours_plain = _per_call(ours, data[: args.plain_frames])
    print(f"object-frames: {len(data)} (small/medium/large objects at {H}x{W}), "
          f"{args.repeat} alternating rounds, cv2 threads 1")
    print("| implementation | ms per object-frame (J + F) | ours is faster by |")
    print("|---|---|---|")
    print(f"| plain reference (tests, loops; {args.plain_frames} small objects) | "
          f"{t_plain * 1e3:.0f} | {t_plain / t_ours_plain:.0f}x |")
    print(f"| official-style, full image | {t_off * 1e3:.2f} | {ratio:.1f}x (median ratio) |")
    print(f"| ivos_bench.metrics.score_masks | {t_ours * 1e3:.2f} | 1.0x |")
    for size in ("small", "medium", "large"):
        sub = [c for c in data if c[0].startswith(size)]
        a, b, r = _paired(sub, args.repeat)
        print(f"| {size}: official-style / ours | {b * 1e3:.2f} / {a * 1e3:.2f} | {r:.1f}x |")

if __name__ == "__main__":
    main()
