"""A tiny indexed world and real runs of the bundled baselines, for leaderboard and
submission tests (built with the layout test builders, the index and the harness)."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "layouts"))

from ivos_layout_builders import make_raw


def build_world(base: Path, seed: int = 0) -> Path:
    """``base/world`` (raw layout) and its index ``base/index``; returns the index path."""
    from ivos_bench.index.build import build_index

    root = make_raw(base / "world", seed=seed)
    build_index(root, base / "index", progress=False)
    return base / "index"


def make_run(index: Path, out: Path, spec: str = "all-foreground", protocol: str = "hri",
             selection: dict[str, Any] | None = None) -> Path:
    from ivos_bench.harness.runner import run_segmenter

    result = run_segmenter(index, spec, protocol, out, selection=selection, progress=False)
    assert result is not None
    return out


def copy_run(run: Path, dest: Path) -> Path:
    shutil.copytree(run, dest)
    return dest


def edit_run_json(run: Path, **changes: Any) -> None:
    """Set dotted keys of run.json (``dataset.fingerprint=...``)."""
    path = run / "run.json"
    data = json.loads(path.read_text())
    for dotted, value in changes.items():
        node = data
        *parents, last = dotted.split("__")
        for p in parents:
            node = node[p]
        node[last] = value
    path.write_text(json.dumps(data, indent=2, sort_keys=True))
