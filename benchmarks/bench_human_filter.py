"""The human filter of MotAdapt, measured: pixel precision, recall and IoU of human
segmenters against the human (hand and arm) regions of a synthetic world's ground truth,
per setting and illumination (or actor), with the segmenter's time per frame.

Every annotated frame counts (``--step N``: every N-th); frames without a human count
their false positives. Usage:

    .venv/bin/python benchmarks/bench_human_filter.py [--preset small] [--seed 0]
        [--segmenter baselines.motadapt.human:skin_mask ...] [--write FILE.md]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]


def _world(preset: str, seed: int, base: Path) -> Path:
    """The raw world of ``preset`` and ``seed`` and its index, made once under ``base``."""
    index = base / f"{preset}-seed{seed}.index"
    if not (index / "meta" / "info.json").is_file():
        world = base / f"{preset}-seed{seed}"
        cli = [sys.executable, "-m", "ivos_bench"]
        subprocess.run([*cli, "synth", str(world), "--preset", preset, "--seed", str(seed),
                        "--force"], check=True, capture_output=True)
        subprocess.run([*cli, "index", str(world), "-o", str(index)], check=True,
                       capture_output=True)
    return index


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--preset", default="small")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--index", type=Path,
                    help="score on this index instead of a synthetic world")
    ap.add_argument("--segmenter", action="append",
                    help="module:callable (repeatable; default the bundled skin_mask)")
    ap.add_argument("--step", type=int, default=1, help="every N-th annotated frame")
    ap.add_argument("--cache", type=Path,
                    default=Path(tempfile.gettempdir()) / "ivos-bench-human")
    ap.add_argument("--write", type=Path, help="write the markdown table to this file")
    args = ap.parse_args()
    from machine import cpu_model, emit

    from baselines.motadapt.human import load_human_segmenter
    from baselines.motadapt.human_eval import score_human_segmenter
    from ivos_bench import open_index

    index = args.index or _world(args.preset, args.seed, args.cache)
    idx = open_index(index)
    specs = args.segmenter or ["baselines.motadapt.human:skin_mask"]
    data = (f"index {index}" if args.index
            else f"synthetic world {args.preset}, seed {args.seed} (raw layout)")
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    command = " ".join(["benchmarks/bench_human_filter.py", *sys.argv[1:]])
    lines = ["# Human filter: precision and recall against the human regions", "",
             f"Data: {data}, every annotated frame (step {args.step}). CPU: {cpu_model()}, "
             f"{os.cpu_count()} cores; load {load}.",
             f"Command: `.venv/bin/python {command}`", ""]
    for spec in specs:
        report = score_human_segmenter(idx, load_human_segmenter(spec), frame_step=args.step)
        df = report.to_pandas()
        lines += [f"## `{spec}`", "",
                  "| group | frames | with a human | precision | recall | IoU | ms/frame |",
                  "|---|---|---|---|---|---|---|"]
        for r in df.to_dict("records"):
            lines.append(f"| {r['group']} | {r['frames']} | {r['frames_with_human']} | "
                         f"{r['precision']:.3f} | {r['recall']:.3f} | {r['iou']:.3f} | "
                         f"{r['ms_per_frame']:.2f} |")
        lines.append("")
    emit("\n".join(lines), args.write)


if __name__ == "__main__":
    main()
