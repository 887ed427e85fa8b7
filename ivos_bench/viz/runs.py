"""Read what the viewer shows of a ``RUN_DIR`` (docs/runs.md): predictions, probabilities,
pseudo-labels and per-frame scores. Read-only; tolerant of the optional parts."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ivos_bench import run_folder as rf
from ivos_bench.errors import InputUnreadable, IvosError

#: Score columns the viewer plots.
SCORE_COLUMNS = ("sequence_id", "frame_index", "object_id", "J", "F")


def read_png(path: Path) -> np.ndarray:
    """A grey PNG (8 or 16 bit) or palette PNG as a 2-D array of its stored values (for
    probabilities; label maps are read with :func:`ivos_bench.masks.read_label_png`)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            if im.mode not in ("P", "L", "I;16", "I", "1"):
                raise IvosError(f"expected an indexed or grey PNG, got mode {im.mode}", file=path)
            arr = np.asarray(im)
    except (OSError, UnidentifiedImageError) as exc:
        raise InputUnreadable(f"cannot read PNG: {exc}", file=path) from exc
    if arr.dtype == bool:
        arr = arr.astype(np.uint8) * 255
    return arr


@dataclass(frozen=True)
class PseudoLabelSet:
    """The pseudo-labels of one unit: the teaching sequence and a PNG per frame name."""

    unit_id: str
    sequence_id: str | None
    files: dict[str, Path] = field(default_factory=dict)


@dataclass
class Run:
    """One ``RUN_DIR`` as the viewer needs it. ``name`` labels its entities and views."""

    path: Path
    name: str
    info: dict[str, Any]
    scores: pd.DataFrame
    pseudo_labels: list[PseudoLabelSet]

    def prediction_files(self, sequence_id: str) -> dict[str, Path]:
        """``name -> PNG`` of the sequence's predicted frames (empty when none)."""
        return _pngs(self.path / rf.PREDICTIONS / sequence_id)

    def probability_files(self, sequence_id: str) -> dict[int, dict[str, Path]]:
        """``object_id -> name -> PNG`` of saved foreground probabilities (empty when none)."""
        root = self.path / rf.PROBABILITIES / sequence_id
        out: dict[int, dict[str, Path]] = {}
        if root.is_dir():
            for sub in sorted(root.iterdir()):
                if sub.is_dir() and sub.name.isdigit():
                    files = _pngs(sub)
                    if files:
                        out[int(sub.name)] = files
        return out

    def pseudo_labels_of(self, sequence_id: str) -> list[PseudoLabelSet]:
        """Pseudo-label sets taught on ``sequence_id``."""
        return [p for p in self.pseudo_labels if p.sequence_id == sequence_id]

    def covered_sequences(self) -> set[str]:
        """Sequences the run predicted or taught on: run.json ``sequences`` and
        ``units[].teach_sequence_id``, the scored sequences, the pseudo-label sequences."""
        out = {str(s) for s in (self.info.get("sequences") or {})} \
            if isinstance(self.info.get("sequences"), dict) else set()
        out |= {str(u["teach_sequence_id"]) for u in self.info.get("units", [])
                if isinstance(u, dict) and u.get("teach_sequence_id")}
        if not self.scores.empty:
            out |= {str(s) for s in self.scores["sequence_id"].unique()}
        out |= {p.sequence_id for p in self.pseudo_labels if p.sequence_id}
        return out

    def sequence_scores(self, sequence_id: str) -> pd.DataFrame:
        """The run's score rows of one sequence (may be empty)."""
        if self.scores.empty:
            return self.scores
        return self.scores[self.scores["sequence_id"] == sequence_id]


def _pngs(folder: Path) -> dict[str, Path]:
    if not folder.is_dir():
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.png")) if p.is_file()}


def _read_scores(run_dir: Path) -> pd.DataFrame:
    path = run_dir / rf.SCORES_PARQUET
    if not path.is_file():
        return pd.DataFrame(columns=[*SCORE_COLUMNS, "instance"])
    df = rf.read_scores(run_dir)
    missing = [c for c in SCORE_COLUMNS if c not in df.columns]
    if missing:
        raise IvosError(f"scores table lacks column(s) {', '.join(missing)}", file=path)
    if "instance" not in df.columns:
        df["instance"] = None
    return df


def _pseudo_sets(path: Path, info: dict[str, Any]) -> list[PseudoLabelSet]:
    root = path / rf.PSEUDO_LABELS
    if not root.is_dir():
        return []
    teach_of = {str(u.get("id")): u.get("teach_sequence_id")
                for u in info.get("units", []) if isinstance(u, dict)}
    sets = []
    # A unit id may nest (``<sequence_id>/<instance>``): every folder holding PNGs is a unit.
    for folder in sorted({p.parent for p in root.rglob("*.png")}):
        unit_id = folder.relative_to(root).as_posix()
        # Outside hri a unit id is its sequence id, so that is the fallback.
        seq = teach_of.get(unit_id) or unit_id
        sets.append(PseudoLabelSet(unit_id, seq, _pngs(folder)))
    return sets


def load_run(path: str | Path, name: str | None = None) -> Run:
    """Open a ``RUN_DIR``. ``run.json`` is required (``ivos_bench.run_folder.read_run_json``:
    this schema and version); every other part is optional.
    ``name`` (default: the folder's name) labels the run's entities, views and series."""
    path = Path(path)
    info = rf.read_run_json(path)
    return Run(path=path, name=name or path.resolve().name or "run", info=info,
               scores=_read_scores(path), pseudo_labels=_pseudo_sets(path, info))
