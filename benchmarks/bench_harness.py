"""Harness overhead per 480x854 frame with ``all-foreground`` (issue 17: target < 2 ms).

Generates (outside the timing) a DAVIS-layout dataset of S sequences x N frames at
480x854 with one textured object each (JPEG frames, palette PNG masks), indexes it, then
times, interleaved in this one process (``--repeat`` rounds, min and median kept):

- **harness**: ``run_segmenter(idx, "all-foreground", "unsupervised", RUN_DIR)`` end to
  end (the library call behind ``ivos-bench run``: plan, read ahead, segment, validate,
  encode and write every prediction atomically, score every frame, run.json, Parquet).
  Overhead = (wall time - the segmenter's own time that run.json records) / frames.
  The segmenter's recorded time includes any slowdown the harness's own threads cause
  it (they share the cores), so the overhead is also given against the segmenter timed
  alone on the same frames (serially, min of 5 passes): (wall - frames x that time) /
  frames, the conservative figure (a change that only shifts work into the segmenter's
  time does not improve it).
- **plain reference loop**: what a straightforward script does for the same frames, one
  after the other: ``cv2.imread``, the segmenter, ``p >= 0.5``, Pillow's palette PNG
  written with ``open``; no scoring, no validation, no fsync. Its overhead is its wall
  time minus its own segmenter time, per frame.

It prints both overheads per frame (wall, and CPU time of all threads), their ratio
(harness / plain: below 1 means the harness does more per frame, scoring included, in
less time) and, serially on one thread (min of 5 passes), the cost of each step a frame
goes through in the harness.
``--cli`` also times ``ivos-bench run`` as a subprocess (process start included).

Run: .venv/bin/python benchmarks/bench_harness.py [--sequences 4] [--frames 60] [--repeat 5]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from PIL import Image

H, W = 480, 854


def make_davis(root: Path, sequences: int, frames: int) -> None:
    """S sequences x N frames of 480x854 JPEGs with one moving ellipse, and its masks."""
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


def plain_loop(data: Path, out: Path) -> tuple[float, float, int]:
    """The straightforward loop over every frame of ``data``: (wall s, segmenter s, frames)."""
    from baselines.simple import AllForeground
    from ivos_bench.masks import davis_palette

    seg = AllForeground()
    palette = davis_palette()
    frames = sorted((data / "JPEGImages" / "480p").glob("*/*.jpg"))
    seg_s = 0.0
    t0 = time.perf_counter()
    for path in frames:
        image = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
        t1 = time.perf_counter()
        p = seg.segment(image)
        seg_s += time.perf_counter() - t1
        im = Image.fromarray((p >= 0.5).astype(np.uint8))
        im.putpalette(palette)
        target = out / path.parent.name / f"{path.stem}.png"
        target.parent.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        im.save(buf, format="PNG")
        with open(target, "wb") as fh:
            fh.write(buf.getvalue())
    return time.perf_counter() - t0, seg_s, len(frames)


def harness_run(idx: Any, out: Path) -> tuple[float, float, int]:
    """``run_segmenter`` end to end: (wall s, segmenter s from run.json, frames scored)."""
    from ivos_bench.harness import run_segmenter

    t0 = time.perf_counter()
    result = run_segmenter(idx, "all-foreground", "unsupervised", out, progress=False)
    wall = time.perf_counter() - t0
    run = json.loads((out / "run.json").read_text())
    seg = sum(u["timings"]["teach_s"] + u["timings"]["segment_s"] for u in run["units"])
    assert result.ok
    return wall, seg, len(result.scores)


def cli_run(index: Path, out: Path) -> tuple[float, float, int]:
    """``ivos-bench run`` in a fresh process: (wall s incl. start, segmenter s, frames)."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ivos_bench", "run", str(index), "--segmenter",
                    "all-foreground", "--protocol", "unsupervised", "-o", str(out)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    wall = time.perf_counter() - t0
    run = json.loads((out / "run.json").read_text())
    seg = sum(u["timings"]["teach_s"] + u["timings"]["segment_s"] for u in run["units"])
    frames = sum(int(u["timings"]["frames"]) for u in run["units"])
    return wall, seg, frames


def segmenter_alone_ms(idx: Any, seq: str, frames: int, repeat: int = 5) -> float:
    """``all-foreground``'s own time per frame, alone on this thread: min over ``repeat``
    passes over the first ``frames`` frames of ``seq`` (decoded beforehand)."""
    from baselines.simple import AllForeground

    seg = AllForeground()
    images = [idx.image(seq, i) for i in range(frames)]
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for image in images:
            seg.segment(image)
        best = min(best, (time.perf_counter() - t0) / len(images))
    return 1e3 * best


def steps_ms(idx: Any, seq: str, frames: int, repeat: int = 5) -> dict[str, float]:
    """Per-frame cost of each step of the harness, serial on one thread, min over
    ``repeat`` passes (the least disturbed estimate on a loaded machine)."""
    from ivos_bench.evaluate.scoring import SequenceScorer
    from ivos_bench.harness.outputs import validate
    from ivos_bench.index.protocols import Evaluation
    from ivos_bench.png import encode_label_png

    best: dict[str, float] = {}

    def note(key: str, t0: float, n: int = 1) -> float:
        t1 = time.perf_counter()
        best[key] = min(best.get(key, 1e9), 1e3 * (t1 - t0) / n)
        return t1

    for _ in range(repeat):
        scorer = SequenceScorer(idx, Evaluation(seq, (), (1,), "val"))
        for i in range(frames):
            t = time.perf_counter()
            image = idx.image(seq, i)
            t = note("read frame (idx.image: JPEG)", t)
            idx.mask(seq, i)
            t = note("read ground truth (idx.mask: PNG)", t)
            out = validate(np.ones(image.shape[:2], np.float32), image.shape[:2])
            t = note("validate output (float32)", t)
            encode_label_png(out.fg.view(np.uint8))
            t = note("encode prediction PNG", t)
            scorer.frame(i, out.fg)
            note("score frame (idx.mask + J/F)", t)
        t = time.perf_counter()
        scorer.take()
        note("scores table, per frame", t, frames)
    best["sum (mask read counted in score)"] = sum(
        v for k, v in best.items() if not k.startswith("read ground"))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sequences", type=int, default=4)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cli", action="store_true", help="also time `ivos-bench run`")
    parser.add_argument("--no-steps", action="store_true", help="skip the steps alone")
    args = parser.parse_args()

    from ivos_bench import open_index
    from ivos_bench.index.build import build_index

    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs, "
          f"{args.sequences} x {args.frames} frames at {H}x{W}")
    tmp = Path(tempfile.mkdtemp(prefix="bench-harness-"))
    try:
        make_davis(tmp / "data", args.sequences, args.frames)
        build_index(tmp / "data", tmp / "index", progress=False)
        idx = open_index(tmp / "index")
        seqs = sorted(idx.sequences()["sequence_id"])
        harness_run(idx, tmp / "warm")  # imports, index tables, page cache
        plain_loop(tmp / "data", tmp / "warm-plain")
        alone = segmenter_alone_ms(idx, seqs[0], min(args.frames, 64))
        print(f"segmenter alone: {alone:.3f} ms/frame")
        rows: list[dict[str, float]] = []
        for r in range(args.repeat):
            c0 = time.process_time()
            pw, ps, pn = plain_loop(tmp / "data", tmp / f"plain{r}")
            c1 = time.process_time()
            hw, hs, hn = harness_run(idx, tmp / f"run{r}")
            c2 = time.process_time()
            row = {"plain": 1e3 * (pw - ps) / pn, "harness": 1e3 * (hw - hs) / hn,
                   "seg": 1e3 * hs / hn, "wall": 1e3 * hw / hn,
                   "vs alone": 1e3 * hw / hn - alone, "plain CPU": 1e3 * (c1 - c0 - ps) / pn,
                   "harness CPU": 1e3 * (c2 - c1 - hs) / hn}
            if args.cli:
                cw, cs, cn = cli_run(tmp / "index", tmp / f"cli{r}")
                row["cli"] = 1e3 * (cw - cs) / cn
            row["ratio"] = row["harness"] / row["plain"]
            rows.append(row)
            print(f"round {r}: overhead ms/frame: harness {row['harness']:.2f}, plain loop "
                  f"{row['plain']:.2f} (ratio {row['ratio']:.2f})"
                  + (f", CLI incl. start {row['cli']:.2f}" if args.cli else "")
                  + f"; CPU (all threads) harness {row['harness CPU']:.2f}, plain "
                  f"{row['plain CPU']:.2f}; segmenter {row['seg']:.2f}; wall {row['wall']:.2f}, "
                  f"overhead against the segmenter alone {row['vs alone']:.2f}")
        if not args.no_steps:
            print("steps alone, serial, ms/frame (min of 5):")
            for key, value in steps_ms(idx, seqs[0], min(args.frames, 64)).items():
                print(f"  {key:36s} {value:6.2f}")
        for key in ("harness", "vs alone", "plain", "cli", "harness CPU", "plain CPU"):
            if key in rows[0]:
                vals = [x[key] for x in rows]
                label = "harness overhead against the segmenter alone" if key == "vs alone" \
                    else f"{key} overhead"
                print(f"{label}: min {min(vals):.2f}, median "
                      f"{statistics.median(vals):.2f} ms/frame")
        walls = [x["wall"] for x in rows]
        print(f"harness wall per frame (segmenter included): min {min(walls):.2f}, median "
              f"{statistics.median(walls):.2f} ms")
        print(f"ratio harness / plain loop: min-of-each "
              f"{min(x['harness'] for x in rows) / min(x['plain'] for x in rows):.2f}, "
              f"median of rounds {statistics.median(x['ratio'] for x in rows):.2f}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
