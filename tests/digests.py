"""Digests of what a run or an evaluation writes, to show that a refactor keeps the bytes.

``tree_digest`` hashes every file under the given sub-folders (name and bytes);
``scores_digest`` hashes a per-frame scores table by its values (Parquet bytes carry the
writer's version, the values are what users rely on). Run as a script to print the
digests of every run folder under a folder (e.g. the demo's ``runs/``):

    python tests/digests.py ~/.cache/ivos-bench/demo/small-seed0/runs
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

#: Sub-folders of RUN_DIR whose files are outputs (docs/runs.md).
OUTPUT_FOLDERS = ("predictions", "probabilities", "pseudo_labels")


def tree_digest(root: Path, folders: tuple[str, ...] = OUTPUT_FOLDERS) -> str:
    """sha256 over (relative path, bytes) of every file under ``root/<folder>``, sorted."""
    h = hashlib.sha256()
    for folder in folders:
        base = root / folder
        if not base.is_dir():
            continue
        for path in sorted(p for p in base.rglob("*") if p.is_file()):
            h.update(path.relative_to(root).as_posix().encode() + b"\0")
            h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def scores_digest(scores: Any) -> str:
    """sha256 of a scores DataFrame: column names, dtypes and every value (floats by repr)."""
    h = hashlib.sha256()
    h.update(json.dumps([[str(c), str(t)] for c, t in scores.dtypes.items()]).encode())
    for row in scores.itertuples(index=False):
        h.update(repr(tuple(row)).encode() + b"\n")
    return h.hexdigest()


def run_digest(run_dir: Path) -> dict[str, str]:
    """The digests of one RUN_DIR: its output files and its ``scores.parquet`` values."""
    import pandas as pd

    return {"files": tree_digest(run_dir),
            "scores": scores_digest(pd.read_parquet(run_dir / "scores.parquet"))}


def main(argv: list[str]) -> int:
    base = Path(argv[0])
    out = {p.name: run_digest(p) for p in sorted(base.iterdir()) if (p / "run.json").is_file()}
    print(json.dumps(out, indent=2, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
