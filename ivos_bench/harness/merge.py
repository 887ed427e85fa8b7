"""The merge of a sequence that several units predict (docs/runs.md, "Merge"): each pixel
gets the object id whose staged probability is foreground there and highest; ties go to
the lower object id; unclaimed pixels are background."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ivos_bench import run_folder as rf
from ivos_bench.harness.outputs import FOREGROUND_Q
from ivos_bench.png import decode_png, encode_label_png
from ivos_bench.storage import AnyPath, BatchWriter, batch_writer


def merge_sequence(run_dir: AnyPath, seq: str, units: Sequence[tuple[int, int]],
                   writer: BatchWriter | None = None) -> list[str]:
    """Merge the staged probabilities of ``units`` ((ordinal, object id)) on ``seq`` into
    ``predictions/<seq>/`` (published together, as one batch of ``writer``, by default
    :func:`ivos_bench.storage.batch_writer` of ``run_dir``). Returns the RUN_DIR-relative
    paths written."""
    order = sorted(units, key=lambda t: (t[1], t[0]))
    staged: dict[tuple[int, int], set[str]] = {}  # one listing per unit's staging folder
    for o, label in order:
        folder = (run_dir / rf.staging_file(o, label, seq, "x")).parent
        staged[o, label] = ({p.stem for p in folder.iterdir() if p.suffix == ".png"}
                            if folder.is_dir() else set())
    names = set().union(*staged.values()) if staged else set()
    writer = writer if writer is not None else batch_writer(run_dir)
    written = []
    for name in sorted(names):
        best = labels = None
        for o, label in order:
            if name not in staged[o, label]:
                continue
            path = run_dir / rf.staging_file(o, label, seq, name)
            q = decode_png(path.read_bytes())
            if best is None or labels is None:
                best = np.zeros_like(q)
                labels = np.zeros_like(q)
            claim = (q >= FOREGROUND_Q) & (q > best)
            labels[claim] = label
            best[claim] = q[claim]
        if labels is not None:
            rel = rf.prediction_file(seq, name)
            writer.write(rel, encode_label_png(labels))
            written.append(rel)
    writer.sync()
    return written
