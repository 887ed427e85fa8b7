"""Read what the viewer shows of a ``RUN_DIR`` (docs/runs.md): predictions, probabilities,
pseudo-labels and per-frame scores. Read-only; tolerant of the optional parts. A run
folder may be in a store (a URI): it is listed once, each file read on its own."""

from __future__ import annotations

import io
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ivos_bench import run_folder as rf
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath, StorePath, as_path, relative

#: Score columns the viewer plots.
SCORE_COLUMNS = ("sequence_id", "frame_index", "object_id", "J", "F")


def read_png(path: AnyPath) -> np.ndarray:
    """A grey PNG (8 or 16 bit) or palette PNG as a 2-D array of its stored values (for
    probabilities; label maps are read with :func:`ivos_bench.masks.read_label_png`)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path if isinstance(path, Path) else io.BytesIO(path.read_bytes())) as im:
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
    files: dict[str, AnyPath] = field(default_factory=dict)


@dataclass
class Run:
    """One ``RUN_DIR`` as the viewer needs it. ``name`` labels its entities and views."""

    path: AnyPath
    name: str
    info: dict[str, Any]
    scores: pd.DataFrame
    pseudo_labels: list[PseudoLabelSet]

    def prediction_files(self, sequence_id: str) -> dict[str, AnyPath]:
        """``name -> PNG`` of the sequence's predicted frames (empty when none)."""
        return _pngs(self.path / rf.PREDICTIONS / sequence_id)

    def probability_files(self, sequence_id: str) -> dict[int, dict[str, AnyPath]]:
        """``object_id -> name -> PNG`` of saved foreground probabilities (empty when none)."""
        root = self.path / rf.PROBABILITIES / sequence_id
        out: dict[int, dict[str, AnyPath]] = {}
        if root.is_dir():
            for sub in _sorted(root.iterdir()):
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


def _pngs(folder: AnyPath) -> dict[str, AnyPath]:
    if not folder.is_dir():
        return {}
    return {p.stem: p for p in _sorted(folder.glob("*.png")) if p.is_file()}


def _sorted(paths: Iterable[Path] | Iterable[StorePath]) -> list[AnyPath]:
    """Paths of one kind, in their own order (pathlib's for local ones)."""
    out: list[AnyPath] = []
    out.extend(sorted(paths))
    return out


def _read_scores(run_dir: AnyPath) -> pd.DataFrame:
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


def _pseudo_sets(path: AnyPath, info: dict[str, Any]) -> list[PseudoLabelSet]:
    root = path / rf.PSEUDO_LABELS
    if not root.is_dir():
        return []
    teach_of = {str(u.get("id")): u.get("teach_sequence_id")
                for u in info.get("units", []) if isinstance(u, dict)}
    sets = []
    # A unit id may nest (``<sequence_id>/<instance>``): every folder holding PNGs is a unit.
    folders: list[AnyPath] = (sorted({p.parent for p in root.rglob("*.png")})
                              if isinstance(root, Path) else
                              sorted({p.parent for p in root.glob("**/*.png")}))
    for folder in folders:
        unit_id = relative(folder, root)
        # Outside hri a unit id is its sequence id, so that is the fallback.
        seq = teach_of.get(unit_id) or unit_id
        sets.append(PseudoLabelSet(unit_id, seq, _pngs(folder)))
    return sets


def load_run(path: str | AnyPath, name: str | None = None) -> Run:
    """Open a ``RUN_DIR`` (a folder or a URI). ``run.json`` is required
    (``ivos_bench.run_folder.read_run_json``: this schema and version); every other part
    is optional. ``name`` (default: the folder's name) labels the run's entities, views
    and series."""
    path = as_path(path)
    info = rf.read_run_json(path)
    if isinstance(path, StorePath):
        path = path.listed()  # one listing answers every folder check and glob below
    return Run(path=path, name=name or path.resolve().name or "run", info=info,
               scores=_read_scores(path), pseudo_labels=_pseudo_sets(path, info))
