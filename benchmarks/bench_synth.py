"""How long the synthetic world takes to generate, per preset and per frame.

Run: .venv/bin/python benchmarks/bench_synth.py [--presets tiny,small] [--full-sample N]

Wall time is reported beside CPU time (the machine may be shared) and against a
reference operation timed in the same process (JPEG-encoding one 480x640 frame), so runs
on loaded machines stay comparable. The ``full`` preset is measured by generating a fraction
of it for real (N instances, N tasks, N DAVIS videos) and extrapolated by frame count.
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
    """Generate a fraction of the full preset for real (files written) and extrapolate by
    frame count: ``sample`` instances (x 10 sessions), ``sample`` tasks (human and robot
    alternately), ``sample`` DAVIS videos, all at the full preset's sizes."""
    import dataclasses

    from ivos_bench.synth import generate
    from ivos_bench.synth.presets import PRESETS
    from ivos_bench.synth.world import plan_davis, plan_tasks, plan_teaching

    full = PRESETS["full"]
    per_actor = len(full.tasks) // 2
    tasks = tuple(full.tasks[(k % 2) * 7 + (k // 2) * per_actor // sample] for k in range(sample))
    part = dataclasses.replace(full, instances=full.instances[:sample], tasks=tasks,
                               davis_train=sample, davis_val=0)
    n_full = {"raw": len(plan_teaching(full, 0)) * full.teach_frames
              + len(plan_tasks(full, 0)) * full.task_frames,
              "davis": len(plan_davis(full, 0)) * full.davis_frames}
    print(f"\nfull preset: a fraction generated for real ({sample} instances x 10 sessions, "
          f"{sample} tasks, {sample} DAVIS videos), extrapolated by frame count:\n")
    print("| layout | frames generated | wall ms/frame | CPU ms/frame | x ref | full frames | "
          "extrapolated wall min | extrapolated CPU min |")
    print("|---|---|---|---|---|---|---|---|")
    for layout in ("raw", "davis"):
        with tempfile.TemporaryDirectory() as tmp:
            r, wall, cpu = _timed(lambda layout=layout, tmp=tmp: generate(
                Path(tmp) / "w", part, 0, layout, progress=False))
        n = r.frames
        print(f"| {layout} | {n} | {wall / n * 1e3:.1f} | {cpu / n * 1e3:.1f} | "
              f"{wall / n / ref:.0f} | {n_full[layout]} | {wall / n * n_full[layout] / 60:.1f} | "
              f"{cpu / n * n_full[layout] / 60:.1f} |")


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
