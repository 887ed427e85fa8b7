"""VIA reading speed, and what the duplicate-key check costs.

Runnable script (``python benchmarks/bench_via_read.py``): writes a VIA 2 project of
``--images`` images x ``--regions`` polygons, then times, interleaved round by round (so
a change of machine load hits all alike): ``json.loads`` vs
``ivos_bench.annotations.json_keys.loads_checked`` on its text, and ``read_via``. With
``--baseline OLD_VIA_READ.py`` (e.g. ``git show REV:ivos_bench/annotations/via_read.py``)
that module's ``read_via`` is timed in the same rounds. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import random
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from ivos_bench.annotations import read_via
from ivos_bench.annotations.json_keys import loads_checked


def write_project(path: Path, images: int, regions: int, vertices: int = 12) -> None:
    """A VIA 2 project: ``images`` entries of ``regions`` random polygons each."""
    rng = random.Random(0)
    meta = {}
    for i in range(images):
        name = f"{i:06d}.jpg"
        regs = []
        for _ in range(regions):
            xs = [rng.randint(0, 640) for _ in range(vertices)]
            ys = [rng.randint(0, 480) for _ in range(vertices)]
            regs.append({"shape_attributes": {"name": "polygon", "all_points_x": xs,
                                              "all_points_y": ys},
                         "region_attributes": {"category": "bottle", "instance": "bottle2",
                                               "role": "object"}})
        meta[f"{name}12345"] = {"filename": name, "size": 12345, "regions": regs,
                                "file_attributes": {}}
    path.write_text(json.dumps({"_via_settings": {}, "_via_img_metadata": meta,
                                "_via_attributes": {"region": {}, "file": {}}}, indent=1))


def _load_module(path: str) -> Callable[..., object]:
    spec = importlib.util.spec_from_file_location("_baseline_via_read", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    fn: Callable[..., object] = mod.read_via
    return fn


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--images", type=int, default=2000)
    ap.add_argument("--regions", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--baseline", help="an older via_read.py to time in the same rounds")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.json"
        write_project(path, args.images, args.regions)
        text = path.read_text()
        cases: list[tuple[str, Callable[[], object]]] = [
            ("json.loads", lambda: json.loads(text)),
            ("loads_checked", lambda: loads_checked(text)),
            ("read_via", lambda: read_via(path)),
        ]
        if args.baseline:
            old = _load_module(args.baseline)
            cases.append(("read_via (baseline)", lambda: old(path)))
        times: list[list[float]] = [[] for _ in cases]
        for _, fn in cases:
            fn()
        for _ in range(args.rounds):
            for i, (_, fn) in enumerate(cases):
                t = time.perf_counter()
                fn()
                times[i].append(time.perf_counter() - t)
        med = [statistics.median(t) * 1000 for t in times]
        print(f"{args.images} images x {args.regions} polygons, {len(text) / 1e6:.1f} MB, "
              f"{args.rounds} rounds (median ms)\n")
        print("| case | median ms | min ms |\n|---|---|---|")
        for (name, _), m, t in zip(cases, med, times, strict=True):
            print(f"| {name} | {m:.1f} | {min(t) * 1000:.1f} |")
        print(f"\nloads_checked / json.loads: {med[1] / med[0]:.3f}")
        if args.baseline:
            print(f"read_via / baseline read_via: {med[2] / med[3]:.3f}")


if __name__ == "__main__":
    main()
