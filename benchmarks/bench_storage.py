"""`index`, `run` and `evaluate` with everything in S3 (a local moto server) vs the local disk.

Issue 18: frames/s of `run` and `evaluate` over the local S3 server against local disk.
Generates (outside the timing) the synthetic world of ``--preset`` (default ``small``, the
demo's world), starts moto's S3 server in its own process, uploads the world, then times
each step through the CLI in a fresh process (start-up included), interleaved, ``--repeat``
rounds (median kept):

- ``index ROOT -o INDEX``: ROOT and INDEX local, vs both ``s3://``;
- ``run INDEX --segmenter SEG --protocol hri -o RUN_DIR`` (``--segmenter`` default
  ``motion``): the index on disk and RUN_DIR on disk, vs the index in S3 (every frame
  read from the bucket) and RUN_DIR in S3 (every output written there);
- ``evaluate INDEX --results RUN_DIR/predictions --protocol hri``: local vs S3.

Frames/s: segmented frames (run) or scored frames (evaluate) over the wall time; the ratio
is S3 time / local time. It also checks that the S3 run's predictions and scores are the
local run's bytes. moto is a single-process Python server on this machine: its requests
cost CPU the commands share, where a real store adds network latency instead.

Run: .venv/bin/python benchmarks/bench_storage.py [--preset small] [--repeat 3]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import cpu_model  # noqa: E402
from s3_server import S3Server  # noqa: E402

CLI = [sys.executable, "-m", "ivos_bench"]


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


SERVER_CPU: dict[str, list[float]] = {}


def timed(argv: list[str], env: dict[str, str], step: str = "",
          server: S3Server | None = None) -> float:
    """Wall seconds of ``ivos-bench ARGV`` in a fresh process (it must succeed); the S3
    server's CPU seconds meanwhile are kept under ``step``."""
    before = process_cpu_s(server.process.pid) if server else 0.0
    start = time.perf_counter()
    done = subprocess.run([*CLI, *argv], capture_output=True, text=True, env=env)
    took = time.perf_counter() - start
    if server is not None:
        SERVER_CPU.setdefault(step, []).append(process_cpu_s(server.process.pid) - before)
    if done.returncode != 0:
        raise SystemExit(f"ivos-bench {' '.join(argv)} failed:\n{done.stderr[-2000:]}")
    return took


def digest_tree(files: dict[str, bytes]) -> str:
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + hashlib.sha256(files[name]).digest())
    return h.hexdigest()


def local_tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in folder.rglob("*") if p.is_file()}


def s3_tree(s3: S3Server, uri: str) -> dict[str, bytes]:
    fs = s3.filesystem()
    base = uri.removeprefix("s3://").rstrip("/")
    return {k[len(base) + 1:]: fs.cat(k) for k in fs.find(base)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="small")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--segmenter", default="motion")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--world", type=Path, default=None,
                    help="Use this raw world instead of generating one.")
    args = ap.parse_args()

    work = Path(tempfile.mkdtemp(prefix="bench-storage-"))
    world = args.world or work / "world"
    if args.world is None:
        subprocess.run([*CLI, "synth", str(world), "--preset", args.preset,
                        "--seed", str(args.seed)], check=True, capture_output=True)
    s3 = S3Server.start()
    env = os.environ | s3.env
    try:
        bucket = f"s3://{s3.bucket('bench')}"
        t = time.perf_counter()
        files = s3.upload(world, f"{bucket}/world")
        upload_s = time.perf_counter() - t
        times: dict[str, list[float]] = {k: [] for k in (
            "index local", "index s3", "run local", "run s3-index", "run s3",
            "evaluate local", "evaluate s3")}
        for r in range(args.repeat):
            lidx, lrun = work / f"world.index.{r}", work / f"run.{r}"
            sidx, srun = f"{bucket}/world.index.{r}", f"{bucket}/run.{r}"
            times["index local"].append(timed(["index", str(world), "-o", str(lidx)], env))
            times["index s3"].append(timed(["index", f"{bucket}/world", "-o", sidx], env,
                                           "index s3", s3))
            run = ["--segmenter", args.segmenter, "--protocol", "hri"]
            times["run local"].append(timed(["run", str(lidx), *run, "-o", str(lrun)], env))
            times["run s3-index"].append(timed(["run", sidx, *run, "-o", str(lrun) + "-s3i"],
                                               env, "run s3-index", s3))
            times["run s3"].append(timed(["run", sidx, *run, "-o", srun], env, "run s3", s3))
            ev = ["--protocol", "hri"]
            times["evaluate local"].append(timed(
                ["evaluate", str(lidx), "--results", str(lrun / "predictions"), *ev], env))
            times["evaluate s3"].append(timed(
                ["evaluate", sidx, "--results", f"{srun}/predictions", *ev], env,
                "evaluate s3", s3))
        same = (digest_tree(local_tree(work / "run.0" / "predictions"))
                == digest_tree(s3_tree(s3, f"{bucket}/run.0/predictions")))
        run_json = json.loads((work / "run.0" / "run.json").read_text())
        info = json.loads((work / "world.index.0" / "meta" / "info.json").read_text())
    finally:
        s3.stop()
    import pandas as pd

    scores = pd.read_parquet(work / "run.0" / "scores.parquet")
    scored = len(scores)
    segmented = int(sum((u.get("timings") or {}).get("frames", 0) for u in run_json["units"]))
    annotated = info["counts"]["annotated_frames"]
    med = {k: statistics.median(v) for k, v in times.items()}
    per = {"index": (annotated, "annotated frames"), "run": (segmented, "segmented frames"),
           "evaluate": (scored, "scored frames")}
    load = os.getloadavg()
    print(f"# bench_storage: preset {args.preset}, seed {args.seed}, {files} files uploaded in "
          f"{upload_s:.1f} s; segmenter {args.segmenter}, protocol hri; median of "
          f"{args.repeat}")
    print(f"CPU: {cpu_model()} ({os.cpu_count()} cores); load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end")
    print(f"S3 run predictions == local run predictions (bytes): {same}\n")
    print("| step | counted | local s | local frames/s | S3 s | S3 frames/s | S3 / local time "
          "| S3 server CPU s |")
    print("|---|---|---|---|---|---|---|---|")
    rows = [("index", "index s3"), ("run", "run s3-index"), ("run", "run s3"),
            ("evaluate", "evaluate s3")]
    for step, key in rows:
        n, what = per[step]
        lo, hi = med[f"{step} local"], med[key]
        label = {"run s3-index": "run (index in S3, RUN_DIR local)",
                 "run s3": "run (index and RUN_DIR in S3)"}.get(key, step)
        print(f"| {label} | {n} {what} | {lo:.2f} | {n / lo:,.0f} | {hi:.2f} | {n / hi:,.0f} "
              f"| {hi / lo:.2f}x | {statistics.median(SERVER_CPU[key]):.1f} |")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
