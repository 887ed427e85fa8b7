"""The client side of a run: the one writer of ``RUN_DIR`` (docs/runs.md).

:class:`RunState` holds run.json as a dict, accepts each :class:`SequencePart` (an
evaluated sequence a running unit finished: its files, its score rows under ``units/``,
listed in the unit's ``sequences_done``) and each :class:`UnitResult` (the rest of the
unit), merges a shared sequence once every unit of it has finished, and rewrites run.json
after each, so that ``--resume`` redoes neither a finished unit nor a finished sequence.
:meth:`RunState.accept` and :meth:`RunState.accept_part` may be called from two threads
(the runner publishes a unit while the next one runs); they take turns.

``RUN_DIR`` is a local folder (files published by :class:`ivos_bench.atomic.AtomicWriter`:
temp file, fsync, rename) or a folder in a store (:class:`ivos_bench.storage.StoreWriter`:
one object per file). Either way run.json, the commit record, is written after the files
it lists.
"""

from __future__ import annotations

import datetime as _dt
import io
import os
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ivos_bench import run_folder as rf
from ivos_bench.harness.merge import merge_sequence
from ivos_bench.harness.worker import PartKey, SequencePart, UnitResult
from ivos_bench.storage import AnyPath, StorePath, arrow_filesystem, batch_writer, write_bytes


def now_utc() -> str:
    """The current UTC time as run.json writes it (``2026-01-31T12:00:00Z``)."""
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def scores_frame(parts: Sequence[Any]) -> Any:
    """One sorted scores table of ``parts`` (empty parts skipped; none: an empty table)."""
    import pandas as pd

    from ivos_bench.evaluate import empty_scores, sort_scores

    parts = [p for p in parts if len(p)]
    return sort_scores(pd.concat(parts, ignore_index=True)) if parts else empty_scores()


def _read_parquet(path: AnyPath) -> Any:
    import pandas as pd

    fs, where = arrow_filesystem(path)
    return pd.read_parquet(where) if fs is None else pd.read_parquet(where, filesystem=fs)


def parquet_bytes(df: Any, metadata: dict[str, str] | None = None) -> bytes:
    """``df`` as Parquet (pyarrow, zstd, no index); ``metadata`` (key -> value) is added to
    the file's key-value metadata beside pandas' own."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ivos_bench.index.schema import with_metadata

    table = with_metadata(pa.Table.from_pandas(df, preserve_index=False), metadata or {})
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    return buf.getvalue()


def _count_png(folder: str) -> int:
    """How many entries of local ``folder`` have the suffix ``.png`` (as ``Path.suffix``
    says: ``.png`` alone is a name without one); 0 when it is not a folder. The names
    only, no Path per entry: run.json counts them at every save."""
    try:
        names = os.listdir(folder)
    except (FileNotFoundError, NotADirectoryError):
        return 0
    return sum(1 for n in names if n.endswith(".png") and len(n) > 4)


class RunState:
    """``RUN_DIR`` and its run.json (``run``; keys starting with ``_`` stay private) for
    the plan's ``units``; ``coverage``: ``ivos_bench.harness.plan.coverage(units)``."""

    def __init__(self, run_dir: AnyPath, run: dict[str, Any], units: Sequence[Any],
                 coverage: dict[str, list[tuple[int, int]]]) -> None:
        self.dir = run_dir
        self.run = run
        self.units = units
        self.coverage = coverage
        self.parts: dict[int, Any] = {}  # ordinal -> scores of a done unit
        self.partials: dict[int, list[Any]] = {}  # ordinal -> scores of its finished sequences
        self.writer = batch_writer(run_dir)
        self._lock = threading.Lock()  # accept / accept_part: one at a time
        # in a store: the prediction frames per sequence (names), kept as they are written
        # instead of listing every sequence's folder at every save; seeded by one listing
        self._predicted: dict[str, set[str]] | None = None
        if isinstance(run_dir, StorePath):
            self._predicted = {}
            folder = run_dir / rf.PREDICTIONS
            if folder.is_dir():
                for path in folder.listed().glob("**/*.png"):
                    self._note(path.relative_to(run_dir).as_posix())

    def _write(self, rel: str, data: bytes) -> None:
        self.writer.write(rel, data)
        self._note(rel)

    def _note(self, rel: str) -> None:
        """Count ``rel`` if it is a prediction (stores only)."""
        head = rf.PREDICTIONS + "/"
        if self._predicted is not None and rel.startswith(head) and rel.endswith(".png"):
            seq, _, name = rel[len(head):].rpartition("/")
            self._predicted.setdefault(seq, set()).add(name)

    def public(self) -> dict[str, Any]:
        """run.json as written (the private ``_`` keys left out)."""
        return {k: v for k, v in self.run.items() if not k.startswith("_")}

    def save(self) -> None:
        """Recompute the summary, failures and sequence states; rewrite run.json."""
        entries = self.run["units"]
        self.run["updated_utc"] = now_utc()
        self.run["summary"] = {
            "units": len(entries),
            "done": sum(e["status"] == "done" for e in entries),
            "failed": sum(e["status"] == "failed" for e in entries),
            "pending": sum(e["status"] == "pending" for e in entries),
            "frames_scored": int(sum(len(p) for p in self.parts.values())
                                 + sum(len(p) for ps in self.partials.values() for p in ps)),
            "wall_s": round(self.run.get("_wall", 0.0), 3)}
        self.run["failures"] = [
            {"unit": e["id"], "sequence_id": (e["error"] or {}).get("sequence_id"),
             "frame_index": (e["error"] or {}).get("frame_index"),
             "message": (e["error"] or {}).get("message")}
            for e in entries if e["status"] == "failed"]
        self.run["sequences"] = {seq: self._sequence_state(seq) for seq in sorted(self.coverage)}
        rf.write_run_json(self.dir, self.public())

    def _sequence_state(self, seq: str) -> dict[str, Any]:
        ords = sorted({o for o, _ in self.coverage[seq]})
        states = [self.run["units"][o]["status"] for o in ords]
        status = "pending" if "pending" in states else "partial" if "failed" in states else "done"
        frames = 0
        if self._predicted is not None:
            frames = len(self._predicted.get(seq, ()))
        elif isinstance(self.dir, Path):
            frames = _count_png(os.path.join(self.dir, rf.PREDICTIONS, seq))
        elif (folder := self.dir / rf.PREDICTIONS / seq).is_dir():
            frames = sum(1 for p in folder.iterdir() if p.suffix == ".png")
        return {"units": ords, "status": status, "frames": frames}

    def load_parts(self) -> None:
        """Read the score rows of the units, and of the sequences of unfinished units,
        done before a resume; a unit (or sequence) whose rows are lost is redone. In a
        store, one listing of ``units/`` answers which files are there."""
        base: AnyPath = self.dir
        if isinstance(base, StorePath) and any(
                e["status"] == "done" or e.get("sequences_done") for e in self.run["units"]):
            units = base / rf.UNITS
            base = units.listed().parent if units.is_dir() else base
        for e in self.run["units"]:
            ordinal = e["ordinal"]
            if e["status"] == "done":
                path = base / rf.unit_scores_file(ordinal)
                if path.is_file():
                    self.parts[ordinal] = _read_parquet(path)
                    continue
                e["status"] = "pending"  # bookkeeping lost: run it again
                e["sequences_done"] = []
            kept = []
            for done in e.get("sequences_done") or []:
                path = base / rf.unit_part_file(ordinal, int(done["part"]))
                if path.is_file():
                    self.partials.setdefault(ordinal, []).append(_read_parquet(path))
                    kept.append(done)
            e["sequences_done"] = kept

    def done_sequences(self, ordinal: int) -> frozenset[PartKey]:
        """The evaluated sequences of unit ``ordinal`` finished before it was done."""
        return frozenset((d["object"], d["sequence_id"])
                         for d in self.run["units"][ordinal].get("sequences_done") or [])

    def accept_part(self, part: SequencePart) -> None:
        """Record one finished sequence of a running unit: its files and score rows."""
        with self._lock:
            self._accept_part(part)

    def _accept_part(self, part: SequencePart) -> None:
        entry = self.run["units"][part.ordinal]
        for rel, data in part.files:
            self._write(rel, data)
        self.writer.sync()
        rows = scores_frame(part.scores)
        done = entry.setdefault("sequences_done", [])
        number = len(done)
        write_bytes(self.dir / rf.unit_part_file(part.ordinal, number), parquet_bytes(rows))
        self.partials.setdefault(part.ordinal, []).append(rows)
        done.append({"object": part.key[0], "sequence_id": part.key[1], "part": number})
        self.save()

    def accept(self, result: UnitResult) -> None:
        """Record one finished unit: its files and score rows (when done), the merges it
        completes, run.json."""
        with self._lock:
            self._accept(result)

    def _accept(self, result: UnitResult) -> None:
        entry = self.run["units"][result.ordinal]
        entry.update(status=result.status, error=result.error, worker=result.worker,
                     timings=result.timings, peak_rss_mib=result.peak_rss_mib)
        if result.status == "done":
            for rel, data in result.files:
                self._write(rel, data)
            self.writer.sync()
            partials = self.partials.pop(result.ordinal, [])
            # one table from the worker is sorted and typed already (SequenceScorer.take)
            rows = (result.scores[0] if not partials and len(result.scores) == 1
                    else scores_frame([*partials, *result.scores]))
            write_bytes(self.dir / rf.unit_scores_file(result.ordinal), parquet_bytes(rows))
            self.parts[result.ordinal] = rows
        else:  # its finished sequences stay (files, rows, sequences_done) for --resume
            self.parts.pop(result.ordinal, None)
        for ev in self.units[result.ordinal].evaluations:
            self.maybe_merge(ev.sequence_id)
        self.save()

    def maybe_merge(self, seq: str) -> None:
        """Merge ``seq`` when several units predict it and none of them is pending."""
        cover = self.coverage.get(seq, [])
        if len(cover) < 2:
            return
        if any(self.run["units"][o]["status"] == "pending" for o, _ in cover):
            return
        written = merge_sequence(self.dir, seq, [(o, lab) for o, lab in cover
                                                 if self.run["units"][o]["status"] == "done"])
        for rel in written:
            self._note(rel)

    def write_scores(self) -> Any:
        """Write ``scores.parquet`` of every done unit; returns the table."""
        df = scores_frame([self.parts[k] for k in sorted(self.parts)])
        write_bytes(self.dir / rf.SCORES_PARQUET,
                    parquet_bytes(df, rf.scores_provenance(self.run)))
        return df
