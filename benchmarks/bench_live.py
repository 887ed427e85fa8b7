"""Live teaching speed of the bundled lite MotAdapt-2 (``motadapt-discrete``) at 320x240 on
CPU: adaptation (``teach``) time, then sustained segmentation throughput and latency
(capture to result, median and p95) once adapted, the way ``ivos-bench live`` runs it.

Two sessions on the test clip (tests/live/clip.py, 15 frames/s): unpaced (``--no-pace``:
throughput the loop sustains) and paced at the clip's rate (a camera: latency, drops).
Targets: >= 15 frames/s once adapted, adaptation <= 5 s. Usage:

    .venv/bin/python benchmarks/bench_live.py [--threads 2] [--frames 150] \\
        [--write benchmarks/results/live.md]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks"), str(ROOT / "tests" / "live")]

from ivos_bench.live.loop import LiveStats  # noqa: E402


def _session(clip_path: Path, threads: int, teach_frames: int, pace: bool,
             max_frames: int, params: dict[str, str]) -> LiveStats:
    from ivos_bench.harness.discovery import resolve
    from ivos_bench.harness.params import build_config
    from ivos_bench.live.loop import LiveSession, TeachPlan, live_params
    from ivos_bench.live.source import Capture, open_source

    cls = resolve("motadapt-discrete").cls
    given = {**params, "threads": str(threads)}
    seg = cls(build_config(cls.Config, live_params(cls, given), cls.name))  # as `live` does
    source = open_source(str(clip_path))
    capture = Capture(source, 2, pace=pace, max_frames=max_frames)
    return LiveSession(seg, capture, TeachPlan(frames=teach_frames),
                       sequence_id="live/toy1", name=cls.name, instance="toy1",
                       wait_for_teach=not pace).run()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", default="2,1",
                    help="torch thread counts to measure, comma-separated")
    ap.add_argument("--frames", type=int, default=150, help="frames of the unpaced session")
    ap.add_argument("--paced-seconds", type=float, default=40.0,
                    help="length of the paced session, s (adaptation included)")
    ap.add_argument("--teach-frames", type=int, default=3)
    ap.add_argument("--steps", type=int, default=0,
                    help="MotAdapt adaptation steps (0 = the preset's: lite 50)")
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                    help="a motadapt-discrete parameter, as `live --param` (repeatable)")
    ap.add_argument("--write", default="")
    ap.add_argument("--append", action="store_true", help="append to --write's file")
    args = ap.parse_args()

    import torch
    from clip import make_clip
    from machine import cpu_model

    from ivos_bench.harness.params import parse_param_args

    threads = [int(t) for t in args.threads.split(",")]
    params = parse_param_args(args.param)
    if args.steps:
        params["steps"] = str(args.steps)
    before = " ".join(f"{v:.2f}" for v in os.getloadavg())
    with tempfile.TemporaryDirectory() as tmp:
        paced_frames = int(args.paced_seconds * 15)
        clip = make_clip(Path(tmp) / "clip.avi", num_frames=max(args.frames, paced_frames))
        rows = []
        for n in threads:
            torch.set_num_threads(n)
            for pace in (False, True):
                s = _session(clip.path, n, args.teach_frames, pace,
                             paced_frames if pace else args.frames, params)
                rows.append((n, pace, s))
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    cmd = (f"ivos-bench live --segmenter motadapt-discrete --source clip.avi (320x240, "
           f"15 fps) --teach-frames {args.teach_frames} --param threads=T "
           + "".join(f"--param {k}={v} " for k, v in params.items()) +
           f"(--no-pace --max-frames {args.frames} | --max-frames {paced_frames})")
    lines = [
        f"Command: `{cmd}` (in process, no viewer, no recording)  ",
        f"CPU: {cpu_model()}, {os.cpu_count()} cores; MotAdapt adaptation: "
        + (", ".join(f"{k}={v}" for k, v in params.items()) or "as `live` runs it (the lite "
                                                                 "preset's 50 steps; live "
                                                                 "default adapt_scale=0.75)")
        + "  ",
        f"Load average (1/5/15 min): before {before}, after {load}",
        "",
        "| threads | session | adaptation [s] | segmented | dropped | frames/s "
        "| latency median [ms] "
        "| latency p95 [ms] |",
        "|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for n, pace, s in rows:
        med, p95 = s.latency_ms(0.5), s.latency_ms(0.95)
        lines.append(
            f"| {n} | {'paced 15 fps (camera)' if pace else 'unpaced (--no-pace)'} | "
            f"{s.teach_s:.2f} | {s.segmented} | {s.dropped} | "
            f"{s.fps:.1f} | {med or 0:.0f} | {p95 or 0:.0f} |")
    lines += ["", "Targets: >= 15 frames/s once adapted; adaptation <= 5 s."]
    text = "\n".join(lines)
    print(text)
    if args.write:
        out = Path(args.write)
        if args.append and out.exists():
            out.write_text(out.read_text() + "\n" + text + "\n")
        else:
            out.write_text("# Live teaching (benchmarks/bench_live.py)\n\n" + text + "\n")


if __name__ == "__main__":
    main()
