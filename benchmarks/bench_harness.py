"""Harness overhead per 480x854 frame with ``all-foreground`` (issue 6: target < 3 ms).

Generates (outside the timing) a DAVIS-layout dataset of S sequences x N frames at
480x854 with one textured object each (JPEG frames, palette PNG masks), indexes it, then
runs ``all-foreground`` under ``unsupervised`` (every frame segmented, written, scored)
in this process. Overhead = (run wall time - segmenter time) / frames, where the
segmenter time is what run.json records (``teach_s + segment_s``). As references in the
same process it times the pieces a frame cannot avoid: JPEG decode (``idx.image``), mask
decode (``idx.mask``), and prints the overhead as a multiple of the JPEG decode, so that
the number survives a loaded machine.

Run: .venv/bin/python benchmarks/bench_harness.py [--sequences 4] [--frames 40]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

H, W = 480, 854


def make_davis(root: Path, sequences: int, frames: int) -> None:
    from ivos_bench.masks import davis_palette

    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[0:H, 0:W]
    for s in range(sequences):
        seq = f"seq{s:02d}"
        background = cv2.GaussianBlur(rng.integers(0, 255, (H, W, 3), dtype=np.uint8), (0, 0), 3)
        colour = rng.integers(60, 255, 3)
        for i in range(frames):
            cy, cx = 240 + 60 * np.sin(i / 9 + s), 300 + 4 * i
            inside = ((yy - cy) / 110) ** 2 + ((xx - cx) / 150) ** 2 <= 1
            img = background.copy()
            img[inside] = colour
            lab = inside.astype(np.uint8)
            (root / "JPEGImages" / "480p" / seq).mkdir(parents=True, exist_ok=True)
            (root / "Annotations" / "480p" / seq).mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(root / "JPEGImages" / "480p" / seq / f"{i:05d}.jpg"), img)
            im = Image.fromarray(lab)
            im.putpalette(davis_palette())
            im.save(root / "Annotations" / "480p" / seq / f"{i:05d}.png")
    sets = root / "ImageSets" / "2016"
    sets.mkdir(parents=True, exist_ok=True)
    (sets / "val.txt").write_text("".join(f"seq{s:02d}\n" for s in range(sequences)))


def reference_ms(idx: object, sequences: list[str], frames: int) -> tuple[float, float]:
    """Median JPEG and mask decode time per frame (ms)."""
    jpeg, mask = [], []
    for seq in sequences:
        for i in range(frames):
            t0 = time.perf_counter()
            idx.image(seq, i)  # type: ignore[attr-defined]
            t1 = time.perf_counter()
            idx.mask(seq, i)  # type: ignore[attr-defined]
            t2 = time.perf_counter()
            jpeg.append(t1 - t0)
            mask.append(t2 - t1)
    return 1e3 * statistics.median(jpeg), 1e3 * statistics.median(mask)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sequences", type=int, default=4)
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--profile", action="store_true", help="print the top functions")
    args = parser.parse_args()

    from ivos_bench import open_index
    from ivos_bench.harness import run_segmenter
    from ivos_bench.index.build import build_index

    tmp = Path(tempfile.mkdtemp(prefix="bench-harness-"))
    try:
        make_davis(tmp / "data", args.sequences, args.frames)
        build_index(tmp / "data", tmp / "index", progress=False)
        idx = open_index(tmp / "index")
        seqs = sorted(idx.sequences()["sequence_id"])
        n = args.sequences * args.frames
        overheads, unit_overheads, ratios = [], [], []
        for r in range(args.repeat):
            jpeg_ms, mask_ms = reference_ms(idx, seqs, args.frames)
            profiler = cProfile.Profile() if args.profile and r == 0 else None
            t0 = time.perf_counter()
            if profiler:
                profiler.enable()
            result = run_segmenter(idx, "all-foreground", "unsupervised", tmp / f"run{r}",
                                   progress=False)
            if profiler:
                profiler.disable()
            wall = time.perf_counter() - t0
            run = json.loads((tmp / f"run{r}" / "run.json").read_text())
            seg = sum(u["timings"]["teach_s"] + u["timings"]["segment_s"] for u in run["units"])
            harness_unit = sum(u["timings"]["harness_s"] for u in run["units"])
            assert result.ok and len(result.scores) == n
            overhead = 1e3 * (wall - seg) / n
            overheads.append(overhead)
            unit_overheads.append(1e3 * harness_unit / n)
            ratios.append(overhead / jpeg_ms)
            print(f"run {r}: {n} frames, wall {wall:.2f} s, segmenter {1e3 * seg / n:.2f} ms/frame, "
                  f"overhead {overhead:.2f} ms/frame (in units {1e3 * harness_unit / n:.2f}), "
                  f"JPEG decode {jpeg_ms:.2f} ms, mask decode {mask_ms:.2f} ms, "
                  f"overhead / JPEG decode {overhead / jpeg_ms:.2f}")
            if profiler:
                s = io.StringIO()
                pstats.Stats(profiler, stream=s).sort_stats("tottime").print_stats(15)
                print(s.getvalue())
        print(f"median overhead {statistics.median(overheads):.2f} ms/frame "
              f"(per-unit part {statistics.median(unit_overheads):.2f}), "
              f"{statistics.median(ratios):.2f} x JPEG decode")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
