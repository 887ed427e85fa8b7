"""``polygon_facts`` speed on the polygons of a raw world's VIA files, vs an older version.

Run: .venv/bin/python benchmarks/bench_polygon_facts.py [--root RAW_ROOT | --preset small]
     [--baseline REV] [--repeat N]

Without ``--root`` the synthetic world of ``--preset`` (seed 0, raw layout) is generated
once into ``--cache`` (default ``/tmp/ivos-bench-world-<preset>``) and reused. The polygons
of each VIA file are passed to ``polygon_facts`` file by file, as ``validate`` does. The
baseline is ``ivos_bench/annotations/polygon_facts.py`` at git revision ``--baseline``
(default: the commit before the monotone-chain search), loaded as a separate module.
Both must give the same facts for every file (compared by repr) before anything is timed;
then the two run interleaved in this one process, ``--repeat`` rounds: the ratios of the
minima (wall and CPU time: the CPU time of this process is steadier on a loaded machine),
and the median of the rounds' wall-time ratios.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
from machine import cpu_model

from ivos_bench.annotations import polygon_facts as current
from ivos_bench.annotations.model import ShapeKind
from ivos_bench.annotations.via_read import read_via

REPO = Path(__file__).resolve().parent.parent

#: The last commit whose polygon_facts searched meeting edges on a grid only.
DEFAULT_BASELINE = "5730652"


def _world(args: argparse.Namespace) -> Path:
    if args.root is not None:
        return Path(args.root)
    root = Path(args.cache or f"/tmp/ivos-bench-world-{args.preset}")
    if not root.exists():
        subprocess.run([sys.executable, "-m", "ivos_bench", "synth", str(root), "--preset",
                        args.preset, "--seed", "0", "--layout", "raw"], check=True, cwd=REPO)
    return root


def _polygons(root: Path) -> list[list[np.ndarray]]:
    """The polygons of each VIA file under ``root`` (files without any left out)."""
    files = []
    for path in sorted(root.rglob("*.json")):
        try:
            project = read_via(path)
        except Exception:  # not a VIA file (dataset.json, sessions)
            continue
        polys = [r.shape.points for r in project.regions if r.shape.kind == ShapeKind.POLYGON]
        if polys:
            files.append(polys)
    return files


def _baseline(rev: str) -> ModuleType:
    source = subprocess.run(["git", "show", f"{rev}:ivos_bench/annotations/polygon_facts.py"],
                            check=True, capture_output=True, text=True, cwd=REPO).stdout
    folder = tempfile.mkdtemp(prefix="bench-polygon-facts-")
    path = Path(folder) / "polygon_facts_baseline.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("polygon_facts_baseline", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _time(fn: Callable[[list[np.ndarray]], object],
          files: list[list[np.ndarray]]) -> tuple[float, float]:
    """Wall and CPU seconds of ``fn`` on every file."""
    wall, cpu = time.perf_counter(), time.process_time()
    for polys in files:
        fn(polys)
    return time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", help="a raw dataset root (else a synthetic world)")
    parser.add_argument("--preset", default="small", help="synth preset when --root is absent")
    parser.add_argument("--cache", help="where the synthetic world is kept")
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="git revision to compare")
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    files = _polygons(_world(args))
    old = _baseline(args.baseline)
    for polys in files:
        if repr(old.polygon_facts(polys)) != repr(current.polygon_facts(polys)):
            raise SystemExit("the two versions disagree on a file: no timing")
    runs: dict[str, list[tuple[float, float]]] = {"baseline": [], "current": []}
    for _ in range(args.repeat):
        runs["baseline"].append(_time(old.polygon_facts, files))
        runs["current"].append(_time(current.polygon_facts, files))
    best = {name: min(t[0] for t in times) for name, times in runs.items()}
    best_cpu = {name: min(t[1] for t in times) for name, times in runs.items()}
    paired = sorted(b[0] / c[0] for b, c in zip(runs["baseline"], runs["current"], strict=True))
    n_poly = sum(len(p) for p in files)
    n_vert = sum(len(q) for p in files for q in p)
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"{len(files)} VIA files, {n_poly} polygons, {n_vert} vertices; "
          f"CPU {cpu_model()}; load average {load}; min of {args.repeat}\n")
    print("| version | wall time (s) | CPU time (s) | wall per vertex (ns) |")
    print("|---|---|---|---|")
    for name, t in best.items():
        print(f"| {name} | {t:.4f} | {best_cpu[name]:.4f} | {t / n_vert * 1e9:.0f} |")
    print(f"\nspeed-up: {best['baseline'] / best['current']:.2f}x of the wall minima, "
          f"{best_cpu['baseline'] / best_cpu['current']:.2f}x of the CPU minima; "
          f"{paired[len(paired) // 2]:.2f}x the median of the {args.repeat} rounds' ratios "
          f"({paired[0]:.2f}-{paired[-1]:.2f}); same facts for every file")


if __name__ == "__main__":
    main()
