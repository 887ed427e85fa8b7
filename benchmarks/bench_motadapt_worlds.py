"""MotAdapt across worlds and run seeds: mIoU (scale / rotation / tasks) of the baseline,
the teacher, MotAdapt-1 and MotAdapt-2 under the ``hri`` protocol, per world the mean
and the spread (min..max) over run seeds, and the two margins issue 20 asks for
(MotAdapt-2 - baseline on scale; MotAdapt-2 - MotAdapt-1 on scale and rotation).

A world is ``PRESET:SEED[:STYLE]`` (the synthetic generator, made once under ``--cache``;
STYLE a world style of ``ivos-bench synth --style``) or the
path of an index built elsewhere (another generator, real data). Every run is the CLI,
end to end. Usage:

    .venv/bin/python benchmarks/bench_motadapt_worlds.py --world small:0 [--world medium:1 ...]
        [--seeds 0,1,2] [--segmenters baseline,teacher,motadapt-continuous,motadapt-discrete]
        [--param threads=1] [--write FILE.md]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]

WEIGHTS = ROOT / "baselines" / "motadapt" / "weights"
SEGMENTERS = ("baseline", "teacher", "motadapt-continuous", "motadapt-discrete")
SPLITS = ("scale", "rotation", "tasks")


def _cli(*args: str) -> None:
    done = subprocess.run([sys.executable, "-m", "ivos_bench", *args], capture_output=True,
                          text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"ivos-bench {' '.join(args)} failed:\n{done.stderr[-2000:]}")


def world_index(world: str, cache: Path) -> Path:
    """The index of ``PRESET:SEED[:STYLE]`` (generated and indexed once; STYLE: a world
    style of ``ivos-bench synth --style``) or an index path."""
    if ":" not in world:
        return Path(world)
    preset, seed, *style = world.split(":", 2)
    name = f"{preset}-seed{seed}" + (f"-{style[0]}" if style else "")
    index = cache / f"{name}.index"
    if not (index / "meta" / "info.json").is_file():
        raw = cache / name
        _cli("synth", str(raw), "--preset", preset, "--seed", seed, "--force",
             *(("--style", style[0]) if style else ()))
        _cli("index", str(raw), "-o", str(index))
    return index


def run_key(params: list[str]) -> str:
    """What a cached run depends on besides world, segmenter and seed: the ``--param``
    values, the bytes of the bundled weights and of MotAdapt's own source files (a run made
    with other weights, parameters or defaults is never reused)."""
    h = hashlib.sha256("\n".join(params).encode())
    for path in [*sorted(WEIGHTS.glob("*.pt")), *sorted(WEIGHTS.parent.glob("*.py"))]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:10]


def split_miou(run_dir: Path) -> dict[str, float]:
    """mIoU (%) per split of a run, as ``ivos-bench run`` prints it (the global table of
    its scores.parquet)."""
    from ivos_bench.evaluate import global_table
    from ivos_bench.run_folder import read_scores

    table = global_table(read_scores(run_dir)).set_index("Split")["mIoU"]
    return {s: 100.0 * float(table[s]) if s in table.index else float("nan") for s in SPLITS}


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--world", action="append", required=True,
                    help="PRESET:SEED[:STYLE] of the synthetic generator, or an index path "
                         "(repeatable)")
    ap.add_argument("--seeds", default="0,1,2", help="run seeds, comma-separated")
    ap.add_argument("--segmenters", default=",".join(SEGMENTERS))
    ap.add_argument("--param", action="append", default=[], help="passed to every run")
    ap.add_argument("--cache", type=Path,
                    default=Path(tempfile.gettempdir()) / "ivos-bench-worlds")
    ap.add_argument("--write", type=Path)
    args = ap.parse_args()
    from machine import cpu_model, emit

    seeds = [int(s) for s in args.seeds.split(",")]
    segmenters = args.segmenters.split(",")
    rows = []
    run_id = run_key(args.param)
    t0 = time.perf_counter()
    for world in args.world:
        index = world_index(world, args.cache)
        for seg in segmenters:
            for seed in seeds:
                out = args.cache / "runs" / world.replace("/", "_").replace(":", "-") / \
                    f"{seg}-seed{seed}-{run_id}"
                if not (out / "run.json").is_file():
                    params = [x for p in args.param for x in ("--param", p)]
                    _cli("run", str(index), "--segmenter", seg, "--protocol", "hri",
                         "--seed", str(seed), "-o", str(out), "--force", *params)
                rows.append({"world": world, "segmenter": seg, "seed": seed,
                             **split_miou(out)})
    df = pd.DataFrame(rows)
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    lines = ["# MotAdapt across worlds and run seeds (hri, mIoU %)", "",
             f"Command: `.venv/bin/python benchmarks/bench_motadapt_worlds.py "
             f"{' '.join(sys.argv[1:])}`; CPU: {cpu_model()}, {os.cpu_count()} cores; "
             f"load {load}; {time.perf_counter() - t0:.0f} s.", "",
             "| world | segmenter | " + " | ".join(f"{s} mean (min..max)" for s in SPLITS) + " |",
             "|---|---|" + "---|" * len(SPLITS)]
    for (world, seg), g in df.groupby(["world", "segmenter"], sort=False):
        cells = [f"{g[s].mean():.1f} ({g[s].min():.1f}..{g[s].max():.1f})" for s in SPLITS]
        lines.append(f"| {world} | {seg} | " + " | ".join(cells) + " |")
    lines += ["", "| world | MotAdapt-2 - baseline, scale | MotAdapt-2 - MotAdapt-1, scale | "
              "MotAdapt-2 - MotAdapt-1, rotation |", "|---|---|---|---|"]
    mean = df.groupby(["world", "segmenter"])[list(SPLITS)].mean()
    for world in args.world:
        def m(seg: str, split: str, world: str = world) -> float:
            key = (world, seg)
            return float(mean.loc[key, split]) if key in mean.index else float("nan")
        md2, md1 = "motadapt-discrete", "motadapt-continuous"
        gaps = (m(md2, "scale") - m("baseline", "scale"), m(md2, "scale") - m(md1, "scale"),
                m(md2, "rotation") - m(md1, "rotation"))
        # a segmenter not run in this invocation leaves its margin out
        lines.append(f"| {world} | " + " | ".join("n/a" if g != g else f"{g:+.1f}" for g in gaps)
                     + " |")
    emit("\n".join(lines), args.write)


if __name__ == "__main__":
    main()
