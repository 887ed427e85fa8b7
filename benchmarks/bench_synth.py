"""How long the synthetic world takes to generate, per preset and per frame.

Run: .venv/bin/python benchmarks/bench_synth.py [--presets tiny,small] [--full-sample N]

Wall time is reported beside CPU time (the machine may be shared) and against a
reference operation timed in the same process (JPEG-encoding one 480x640 frame), so runs
on loaded machines stay comparable. The ``full`` preset is measured on a sample of its
sessions (N teaching sessions, N tasks, N DAVIS videos) and extrapolated by its counts.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def _timed(fn):  # type: ignore[no-untyped-def]
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def _reference() -> float:
    from ivos_bench.synth.background import encode_jpeg

    img = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    times = []
    for _ in range(20):
        t = time.perf_counter()
        encode_jpeg(img)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def bench_presets(names: list[str], ref: float) -> None:
    from ivos_bench.synth import generate

    print("| preset | layout | sequences | frames | wall s | CPU s | wall ms/frame | x ref |")
    print("|---|---|---|---|---|---|---|---|")
    for name in names:
        for layout in ("raw", "release", "davis"):
            with tempfile.TemporaryDirectory() as tmp:
                r, wall, cpu = _timed(lambda layout=layout, name=name, tmp=tmp: generate(
                    Path(tmp) / "w", name, 0, layout, progress=False))
            per = wall / max(r.frames, 1)
            print(f"| {name} | {layout} | {r.sequences} | {r.frames} | {wall:.1f} | {cpu:.1f} "
                  f"| {per * 1e3:.1f} | {per / ref:.0f} |")


def bench_full(sample: int, ref: float) -> None:
    from ivos_bench.synth.presets import PRESETS
    from ivos_bench.synth.raster import mask_polygon
    from ivos_bench.synth.scenes import render_davis
    from ivos_bench.synth.world import plan_davis, plan_tasks, plan_teaching
    from ivos_bench.synth.writers import render_task_spec, render_teaching_spec

    p = PRESETS["full"]
    teach, tasks, davis = plan_teaching(p, 0), plan_tasks(p, 0), plan_davis(p, 0)
    step = max(len(teach) // sample, 1)

    def run_teach() -> int:
        n = 0
        for spec in teach[::step][:sample]:
            for f in render_teaching_spec(spec, p, 0):
                for o in f.objects:
                    mask_polygon(o.mask)
                n += 1
        return n

    def run_tasks() -> int:
        n = 0
        for spec in tasks[:: max(len(tasks) // sample, 1)][:sample]:
            for f in render_task_spec(spec, p, 0).frames:
                for o in f.objects:
                    mask_polygon(o.mask)
                n += 1
        return n

    def run_davis() -> int:
        h, w = p.davis_size
        return sum(len(render_davis(0, s.name, p.davis_frames, h, w, s.num_objects))
                   for s in davis[:sample])

    print(f"\nfull preset, {sample} sessions of each kind rendered (+ polygons traced), "
          "extrapolated by count:\n")
    print("| part | sessions | frames/session | wall ms/frame | CPU ms/frame | x ref | "
          "extrapolated CPU min |")
    print("|---|---|---|---|---|---|---|")
    total = 0.0
    for label, fn, count, per_seq in (("teaching", run_teach, len(teach), p.teach_frames),
                                      ("tasks", run_tasks, len(tasks), p.task_frames),
                                      ("davis", run_davis, len(davis), p.davis_frames)):
        n, wall, cpu = _timed(fn)
        est = cpu / n * count * per_seq / 60
        total += est
        print(f"| {label} | {count} | {per_seq} | {wall / n * 1e3:.1f} | {cpu / n * 1e3:.1f} | "
              f"{wall / n / ref:.0f} | {est:.1f} |")
    print(f"\nextrapolated full generation (render + trace, file writes excluded): "
          f"{total:.1f} CPU min")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--presets", default="tiny,small")
    ap.add_argument("--full-sample", type=int, default=2)
    args = ap.parse_args()
    ref = _reference()
    print(f"reference: JPEG-encode one 480x640 frame = {ref * 1e3:.2f} ms\n")
    bench_presets([n for n in args.presets.split(",") if n], ref)
    if args.full_sample > 0:
        bench_full(args.full_sample, ref)


if __name__ == "__main__":
    main()
