"""The merge of a sequence that several units predict (docs/runs.md, "Merge"): each pixel
gets the object id whose staged probability is foreground there and highest; ties go to
the lower object id; unclaimed pixels are background."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ivos_bench import run_folder as rf
from ivos_bench.atomic import AtomicWriter
from ivos_bench.harness.outputs import FOREGROUND_Q
from ivos_bench.png import decode_png, encode_label_png


def merge_sequence(run_dir: Path, seq: str, units: Sequence[tuple[int, int]]) -> int:
    """Merge the staged probabilities of ``units`` ((ordinal, object id)) on ``seq`` into
    ``predictions/<seq>/`` (published together, as :class:`AtomicWriter` batches). Returns
    the number of frames written."""
    order = sorted(units, key=lambda t: (t[1], t[0]))
    names: set[str] = set()
    for o, label in order:
        folder = (run_dir / rf.staging_file(o, label, seq, "x")).parent
        if folder.is_dir():
            names.update(p.stem for p in folder.iterdir() if p.suffix == ".png")
    writer = AtomicWriter(run_dir)
    for name in sorted(names):
        best = labels = None
        for o, label in order:
            path = run_dir / rf.staging_file(o, label, seq, name)
            if not path.is_file():
                continue
            q = decode_png(path.read_bytes())
            if best is None or labels is None:
                best = np.zeros_like(q)
                labels = np.zeros_like(q)
            claim = (q >= FOREGROUND_Q) & (q > best)
            labels[claim] = label
            best[claim] = q[claim]
        if labels is not None:
            writer.write(rf.prediction_file(seq, name), encode_label_png(labels))
    writer.sync()
    return len(names)
