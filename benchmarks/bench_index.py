"""Indexing speed of a raw dataset: annotated frames per second, against references.

Run: .venv/bin/python benchmarks/bench_index.py [--root RAW_ROOT | --preset small] [--repeat N]

References measured in the same process (the machine is shared, so ratios are what
compare across runs): ``read_via`` over every annotation file alone (the floor the index
is bound by) and decoding every frame with OpenCV (the work the index avoids: it reads
image headers only). Target (issue 4): >= 2,000 annotated frames/s on 2 cores.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _median_time(fn, repeat: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--root", type=Path, help="an existing raw dataset")
    parser.add_argument("--preset", default="small", help="synth preset when --root is absent")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--decode-sample", type=int, default=200,
                        help="frames decoded for the image-decoding reference")
    args = parser.parse_args()

    import cv2

    from ivos_bench.annotations import read_via
    from ivos_bench.index.build import build_index
    from ivos_bench.layouts.raw import find_sessions

    tmp = Path(tempfile.mkdtemp(prefix="bench-index-"))
    root = args.root
    if root is None:
        root = tmp / "world"
        subprocess.run([sys.executable, "-m", "ivos_bench", "synth", str(root), "--preset",
                        args.preset, "--layout", "raw"], check=True)
    sessions = find_sessions(root)
    ann_files = [(s.annotation_path, float(s.meta.get("fps", 30.0))) for s in sessions
                 if s.annotation_path is not None]
    frames = [f for s in sessions for f in s.frames]

    counter = iter(range(10**6))
    info = build_index(root, tmp / "idx-warm")
    n_ann = info.counts["annotated_frames"]
    t_index = _median_time(lambda: build_index(root, tmp / f"idx{next(counter)}", workers=1),
                           args.repeat)
    t_via = _median_time(lambda: [read_via(p, fps=fps) for p, fps in ann_files], args.repeat)
    sample = frames[:: max(1, len(frames) // args.decode_sample)]
    t_dec = _median_time(lambda: [cv2.imread(str(f)) for f in sample], 1)
    t_dec *= len(frames) / len(sample)
    t_index2 = _median_time(lambda: build_index(root, tmp / f"idx{next(counter)}", workers=2),
                            args.repeat)

    print(f"dataset: {root} ({len(sessions)} sessions, {len(frames)} frames, "
          f"{n_ann} annotated, {info.counts['regions']} regions)")
    print(f"index build, 1 process: {t_index:.3f} s = {n_ann / t_index:,.0f} annotated frames/s")
    print(f"index build, 2 worker processes: {t_index2:.3f} s = "
          f"{n_ann / t_index2:,.0f} annotated frames/s")
    print(f"read_via alone: {t_via:.3f} s = {n_ann / t_via:,.0f} annotated frames/s "
          f"(index / read_via time = {t_index / t_via:.2f})")
    print(f"decoding every frame (estimated from {len(sample)}): {t_dec:.3f} s "
          f"(index / decode time = {t_index / t_dec:.2f})")


if __name__ == "__main__":
    main()
