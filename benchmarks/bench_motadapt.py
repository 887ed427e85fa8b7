"""Speed of the MotAdapt lite networks on CPU (2 threads, 240x320 frames).

Measures: student inference (frames/s), one adaptation (15 Adam steps on 2 frames, s; and
the preset's default adaptation as the segmenters run it: its steps, loss, head lr and
augmentation),
teacher per frame (DIS flow + colour coding + forward, ms) and its ratio to the student.
Timings are medians of repeats; the machine may be shared, so the ratio (measured in the
same process) is the stable number. Usage:

    .venv/bin/python benchmarks/bench_motadapt.py [--config lite] \\
        [--write benchmarks/results/motadapt.md]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch


def _median_time(fn: Callable[[], object], repeats: int, warmup: int = 2) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="lite")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--write", default="")
    args = ap.parse_args()

    from baselines.motadapt.adapt import Augment, adapt_student, student_prob, teacher_prob
    from baselines.motadapt.flow import dis_flow
    from baselines.motadapt.nets import Student, Teacher, preset
    from baselines.motadapt.segmenters import (
        PRESET_HEAD_LR_MULT,
        PRESET_LOSS,
        PRESET_LR,
        PRESET_STEPS,
    )

    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    cfg = preset(args.config)
    student, teacher = Student(cfg).eval(), Teacher(cfg).eval()
    dev = torch.device("cpu")
    rng = np.random.default_rng(0)
    f0 = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    f1 = np.roll(f0, 2, axis=1)

    t_student = _median_time(lambda: student_prob(student, f0, dev), args.repeats)
    t_flow = _median_time(lambda: dis_flow(f0, f1), args.repeats)
    t_teacher = _median_time(lambda: teacher_prob(teacher, f0, dis_flow(f0, f1), dev),
                             args.repeats)
    tgt = [np.zeros((240, 320), np.float32)] * 2
    val = [np.ones((240, 320), bool)] * 2
    tgt[0][60:180, 80:240] = 1.0
    lr = PRESET_LR.get(args.config, 1e-5)
    t_adapt = _median_time(lambda: adapt_student(student, [f0, f1], tgt, val, steps=15, lr=lr,
                                                 seed=0, device=dev), max(3, args.repeats // 5),
                           warmup=1)
    steps = PRESET_STEPS.get(args.config, 15)
    t_default = _median_time(
        lambda: adapt_student(student, [f0, f1], tgt, val, steps=steps, lr=lr, seed=0, device=dev,
                              augment=Augment(),
                              balanced=PRESET_LOSS.get(args.config) == "balanced",
                              head_lr_mult=PRESET_HEAD_LR_MULT.get(args.config, 1.0)),
        3, warmup=1)
    rows = [
        ("student inference", f"{1000 * t_student:.1f} ms/frame = {1 / t_student:.1f} frames/s",
         ">= 15 frames/s"),
        ("adaptation, 15 steps on 2 frames", f"{t_adapt:.2f} s", "< 5 s"),
        (f"default adaptation ({steps} steps, augmented, preset loss)", f"{t_default:.2f} s", ""),
        ("DIS flow (fast preset)", f"{1000 * t_flow:.1f} ms/frame", ""),
        ("teacher per frame (flow + colour + forward)", f"{1000 * t_teacher:.1f} ms/frame", ""),
        ("teacher / student cost", f"{t_teacher / t_student:.2f}x", "<= 2x"),
    ]
    text = [f"config `{args.config}`, {args.threads} CPU threads, 240x320 RGB, torch "
            f"{torch.__version__}, median of {args.repeats} runs", "",
            "| measure | result | target |", "|---|---|---|"]
    text += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    out = "\n".join(text)
    print(out)
    if args.write:
        from pathlib import Path

        p = Path(args.write)
        head = p.read_text().split("<!-- results -->")[0] if p.exists() else ""
        if head:
            p.write_text(head + "<!-- results -->\n" + out + "\n")
        else:
            p.write_text("# MotAdapt speed\n\n<!-- results -->\n" + out + "\n")


if __name__ == "__main__":
    main()
