"""Harness overhead per 480x854 frame with ``all-foreground`` (issue 6: target < 3 ms).

Generates (outside the timing) a DAVIS-layout dataset of S sequences x N frames at
480x854 with one textured object each (JPEG frames, palette PNG masks), indexes it, then
runs ``all-foreground`` under ``unsupervised`` (every frame segmented, written, scored)
in this process. Overhead = (run wall time - segmenter time) / frames, where the
segmenter time is what run.json records (``teach_s + segment_s``). As references in the
same process it times the pieces a frame cannot avoid: JPEG decode (``idx.image``), mask
decode (``idx.mask``), and prints the overhead as a multiple of the JPEG decode, so that
the number survives a loaded machine.

Run: .venv/bin/python benchmarks/bench_harness.py [--sequences 4] [--frames 60]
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


def reference_ms(idx: object, sequences: list[str], frames: int) -> float:
    """Wall ms per frame of reading it and its ground truth (``idx.image`` + ``idx.mask``),
    one after the other: the I/O a scored frame cannot avoid."""
    t0 = time.perf_counter()
    for seq in sequences:
        for i in range(frames):
            idx.image(seq, i)  # type: ignore[attr-defined]
            idx.mask(seq, i)  # type: ignore[attr-defined]
    return 1e3 * (time.perf_counter() - t0) / (len(sequences) * frames)


def components_ms(idx: object, seq: str, frames: int, repeat: int = 5) -> dict[str, float]:
    """Per-frame cost of each step of the harness for one frame, min over ``repeat``
    passes (the least disturbed estimate on a loaded machine), serial, one thread."""
    from ivos_bench.harness.outputs import validate
    from ivos_bench.harness.post import score_chunk
    from ivos_bench.index.protocols import Evaluation
    from ivos_bench.png import encode_label_png

    best: dict[str, float] = {}

    def note(key: str, t0: float) -> float:
        t1 = time.perf_counter()
        best[key] = min(best.get(key, 1e9), 1e3 * (t1 - t0))
        return t1

    for _ in range(repeat):
        fgs = {}
        for i in range(frames):
            t = time.perf_counter()
            image = idx.image(seq, i)  # type: ignore[attr-defined]
            t = note("read frame (idx.image)", t)
            out = validate(np.ones(image.shape[:2], np.float32), image.shape[:2])
            t = note("validate output (float32)", t)
            encode_label_png(out.fg.view(np.uint8))
            note("encode prediction PNG", t)
            fgs[i] = out.fg
        t0 = time.perf_counter()
        score_chunk(idx, Evaluation(seq, tuple(fgs), (1,), "val"), fgs)
        per = 1e3 * (time.perf_counter() - t0) / frames
        best["score (idx.mask + J/F, chunked)"] = min(best.get("score (idx.mask + J/F, chunked)",
                                                               1e9), per)
    best["sum"] = sum(best.values())
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sequences", type=int, default=4)
    parser.add_argument("--frames", type=int, default=60)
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
        rows = []
        for r in range(args.repeat):
            reads_ms = reference_ms(idx, seqs, args.frames)
            profiler = cProfile.Profile() if args.profile and r == 0 else None
            c0, t0 = time.process_time(), time.perf_counter()
            if profiler:
                profiler.enable()
            result = run_segmenter(idx, "all-foreground", "unsupervised", tmp / f"run{r}",
                                   progress=False)
            if profiler:
                profiler.disable()
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            run = json.loads((tmp / f"run{r}" / "run.json").read_text())
            seg = sum(u["timings"]["teach_s"] + u["timings"]["segment_s"] for u in run["units"])
            assert result.ok and len(result.scores) == n
            row = {"overhead": 1e3 * (wall - seg) / n, "cpu": 1e3 * (cpu - seg) / n,
                   "seg": 1e3 * seg / n, "reads": reads_ms}
            rows.append(row)
            print(f"run {r}: {n} frames in {wall:.2f} s; segmenter {row['seg']:.2f} ms/frame; "
                  f"overhead {row['overhead']:.2f} ms/frame wall, {row['cpu']:.2f} ms/frame CPU; "
                  f"reference reads {reads_ms:.2f} ms/frame; "
                  f"overhead / reads {row['overhead'] / reads_ms:.2f}")
            if profiler:
                s = io.StringIO()
                pstats.Stats(profiler, stream=s).sort_stats("tottime").print_stats(15)
                print(s.getvalue())
        parts = components_ms(idx, seqs[0], min(args.frames, 64))
        for key, value in parts.items():
            print(f"  {key:32s} {value:6.2f} ms/frame")
        best = min(rows, key=lambda x: x["overhead"])
        med = statistics.median(x["overhead"] for x in rows)
        ratio = statistics.median(x["overhead"] / x["reads"] for x in rows)
        print(f"overhead: best {best['overhead']:.2f} ms/frame (reads {best['reads']:.2f}), "
              f"median {med:.2f} ms/frame; median overhead / reads {ratio:.2f}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
