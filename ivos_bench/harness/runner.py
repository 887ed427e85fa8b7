"""The run loop: plan units, dispatch them to an executor, write ``RUN_DIR`` (docs/runs.md).

The client alone writes ``RUN_DIR``: each file atomically, then ``run.json`` after every
finished unit, so an interrupted run keeps its finished units and ``--resume`` does the
rest. Sequences that several units predict are merged once all of them have finished.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import shutil
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ivos_bench import __version__
from ivos_bench.atomic import write_bytes, write_text
from ivos_bench.errors import IvosError
from ivos_bench.harness.discovery import ResolvedSegmenter, resolve
from ivos_bench.harness.encode import decode_png, encode_label_png
from ivos_bench.harness.executors import make_executor
from ivos_bench.harness.params import build_config, config_to_json
from ivos_bench.harness.units import (
    FOREGROUND_Q,
    UnitResult,
    UnitTask,
    prediction_labels_of,
    staging_path,
    unit_seed,
)
from ivos_bench.index.selection import Selection
from ivos_bench.vocab import EXECUTORS, PROTOCOLS

RUN_SCHEMA = "ivos-bench-run"
RUN_SCHEMA_VERSION = 1

#: run.json fields that must agree for ``--resume``.
_IDENTITY = ("segmenter.class", "segmenter.params", "protocol", "selection", "seed",
             "dataset.fingerprint")


@dataclass
class RunResult:
    """The outcome of :func:`run_segmenter`. ``scores``: the per-frame table
    (``scores.parquet``); ``per_split``: ``ivos_bench.evaluate.global_table`` of it (row
    ``all``, then one per split: DAVIS statistics, the IVOS mIoU, FBMS P/R/F); ``run``:
    run.json."""

    run_dir: Path
    run: dict[str, Any]
    scores: Any
    per_split: Any
    failures: list[dict[str, Any]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when every unit is done."""
        return not self.failures


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _get(d: Mapping[str, Any], dotted: str) -> Any:
    for part in dotted.split("."):
        d = d.get(part) if isinstance(d, Mapping) else None  # type: ignore[assignment]
    return d


def _environment() -> dict[str, Any]:
    torch = sys.modules.get("torch")
    return {"python": platform.python_version(), "implementation": platform.python_implementation(),
            "platform": platform.platform(), "machine": platform.machine(),
            "cpu_count": os.cpu_count(), "numpy": np.__version__,
            "torch": getattr(torch, "__version__", None) if torch is not None else None}


def _unit_ids(units: Sequence[Any]) -> list[str]:
    """Stable, unique ids: the instance in hri, else the sequence (docs/runs.md)."""
    instances = [u.instance for u in units]
    seqs = [u.teach_sequence_id for u in units]
    ids = []
    for u in units:
        if u.instance is not None and instances.count(u.instance) == 1:
            ids.append(str(u.instance))
        elif seqs.count(u.teach_sequence_id) == 1:
            ids.append(str(u.teach_sequence_id))
        elif u.instance is not None:
            ids.append(f"{u.teach_sequence_id}/{u.instance}")
        else:
            first = min((int(o) for e in u.evaluations for o in e.object_ids), default=0)
            ids.append(f"{u.teach_sequence_id}/{first}")
    seen: dict[str, int] = {}
    out = []
    for i in ids:
        seen[i] = seen.get(i, 0) + 1
        out.append(i if seen[i] == 1 else f"{i}#{seen[i]}")
    return out


def _unit_entry(ordinal: int, uid: str, unit: Any, seed: int) -> dict[str, Any]:
    return {"ordinal": ordinal, "id": uid, "instance": unit.instance,
            "teach_sequence_id": unit.teach_sequence_id,
            "teach_frames": [int(i) for i in unit.teach_frames],
            "masks_given": bool(unit.masks_given), "seed": seed,
            "evaluations": [{"sequence_id": e.sequence_id, "split": e.split,
                             "object_ids": sorted(int(o) for o in e.object_ids),
                             "frames": len(e.frame_indices)} for e in unit.evaluations],
            "status": "pending", "error": None, "worker": None, "timings": None,
            "peak_rss_mib": None}


def _prepare_dir(run_dir: Path, resume: bool, force: bool) -> dict[str, Any] | None:
    """Check/clear ``run_dir``; return the old run.json for ``resume`` (None: fresh run)."""
    if run_dir.exists() and not run_dir.is_dir():
        raise IvosError("exists and is not a folder", file=run_dir)
    if not run_dir.exists() or not any(run_dir.iterdir()):
        return None
    run_json = run_dir / "run.json"
    if resume:
        if not run_json.is_file():
            raise IvosError("cannot resume: the folder holds no run.json", file=run_dir)
        try:
            old: dict[str, Any] = json.loads(run_json.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise IvosError(f"cannot resume: run.json is unreadable ({exc})",
                            file=run_json) from exc
        if old.get("schema") != RUN_SCHEMA:
            raise IvosError("cannot resume: not an ivos-bench run.json", file=run_json)
        return old
    if force:
        if not run_json.is_file():
            raise IvosError("refusing to delete a non-empty folder that is not a run "
                            "(no run.json)", file=run_dir)
        shutil.rmtree(run_dir)
        return None
    raise IvosError("exists and is not empty: use --resume to finish it or --force to replace it",
                    file=run_dir)


def _scores_frame(parts: Sequence[Any]) -> Any:
    import pandas as pd

    from ivos_bench.evaluate import empty_scores, sort_scores

    parts = [p for p in parts if len(p)]
    return sort_scores(pd.concat(parts, ignore_index=True)) if parts else empty_scores()


def _parquet_bytes(df: Any) -> bytes:
    import io

    buf = io.BytesIO()
    df.to_parquet(buf, index=False, engine="pyarrow", compression="zstd")
    return buf.getvalue()


class _Progress:
    """A tqdm bar (frames, units in the postfix) on a terminal; log lines otherwise."""

    def __init__(self, total_frames: int, total_units: int, enabled: bool | None,
                 log: Callable[[str], None] | None) -> None:
        self.units_total = total_units
        self.units_done = 0
        tty = sys.stderr.isatty() if enabled is None else enabled
        self.log = log if log is not None else (None if tty or enabled is False else
                                                lambda m: print(m, file=sys.stderr, flush=True))
        self.bar: Any = None
        if tty and enabled is not False:
            from tqdm import tqdm

            self.bar = tqdm(total=total_frames, unit="frame", file=sys.stderr, dynamic_ncols=True,
                            desc=f"units 0/{total_units}")

    def frames(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def unit(self, uid: str, result: UnitResult, counted_frames: bool) -> None:
        self.units_done += 1
        if self.bar is not None:
            if not counted_frames:
                self.bar.update(result.frames)
            self.bar.set_description(f"units {self.units_done}/{self.units_total}")
        if self.log is not None:
            what = "done" if result.status == "done" else f"FAILED: {result.error['message']}" \
                if result.error else "FAILED"
            self.log(f"[{self.units_done}/{self.units_total}] {uid}: {what} "
                     f"({result.frames} frames, {result.timings.get('wall_s', 0.0):.2f} s)")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class _Writer:
    """Atomic file writes (temp sibling + ``os.replace``, like :mod:`ivos_bench.atomic`)
    for the many small files of a run: folders are created once, the temp name is fixed
    (only this process writes ``RUN_DIR``)."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.made: set[Path] = set()
        self.suffix = f".{os.getpid()}.tmp"

    def write(self, rel: str, data: bytes) -> None:
        path = self.root / rel
        folder = path.parent
        if folder not in self.made:
            folder.mkdir(parents=True, exist_ok=True)
            self.made.add(folder)
        tmp = folder / f".{path.name}{self.suffix}"
        try:
            with open(tmp, "wb") as fh:
                fh.write(data)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise


class _Run:
    """The client side of one run: owns ``RUN_DIR`` and run.json."""

    def __init__(self, run_dir: Path, run: dict[str, Any], units: Sequence[Any],
                 coverage: dict[str, list[tuple[int, int]]]) -> None:
        self.dir = run_dir
        self.run = run
        self.units = units
        self.coverage = coverage
        self.parts: dict[int, Any] = {}
        self.writer = _Writer(run_dir)

    def save(self) -> None:
        entries = self.run["units"]
        self.run["updated_utc"] = _now()
        self.run["summary"] = {
            "units": len(entries),
            "done": sum(e["status"] == "done" for e in entries),
            "failed": sum(e["status"] == "failed" for e in entries),
            "pending": sum(e["status"] == "pending" for e in entries),
            "frames_scored": int(sum(len(p) for p in self.parts.values())),
            "wall_s": round(self.run.get("_wall", 0.0), 3)}
        self.run["failures"] = [
            {"unit": e["id"], "sequence_id": (e["error"] or {}).get("sequence_id"),
             "frame_index": (e["error"] or {}).get("frame_index"),
             "message": (e["error"] or {}).get("message")}
            for e in entries if e["status"] == "failed"]
        self.run["sequences"] = {seq: self._sequence_state(seq) for seq in sorted(self.coverage)}
        public = {k: v for k, v in self.run.items() if not k.startswith("_")}
        write_text(self.dir / "run.json", json.dumps(public, indent=2, sort_keys=True) + "\n")

    def _sequence_state(self, seq: str) -> dict[str, Any]:
        ords = sorted({o for o, _ in self.coverage[seq]})
        states = [self.run["units"][o]["status"] for o in ords]
        status = "pending" if "pending" in states else "partial" if "failed" in states else "done"
        frames = 0
        folder = self.dir / "predictions" / seq
        if folder.is_dir():
            frames = sum(1 for p in folder.iterdir() if p.suffix == ".png")
        return {"units": ords, "status": status, "frames": frames}

    def load_parts(self) -> None:
        import pandas as pd

        for e in self.run["units"]:
            if e["status"] == "done":
                path = self.dir / "units" / str(e["ordinal"]) / "scores.parquet"
                if not path.is_file():
                    e["status"] = "pending"  # bookkeeping lost: run it again
                    continue
                self.parts[e["ordinal"]] = pd.read_parquet(path)

    def accept(self, result: UnitResult) -> None:

        entry = self.run["units"][result.ordinal]
        entry.update(status=result.status, error=result.error, worker=result.worker,
                     timings=result.timings, peak_rss_mib=result.peak_rss_mib)
        if result.status == "done":
            for rel, data in result.files:
                self.writer.write(rel, data)
            part = _scores_frame(result.scores)
            write_bytes(self.dir / "units" / str(result.ordinal) / "scores.parquet",
                        _parquet_bytes(part))
            self.parts[result.ordinal] = part
        else:
            self.parts.pop(result.ordinal, None)
        for ev in self.units[result.ordinal].evaluations:
            self._maybe_merge(ev.sequence_id)
        self.save()

    def _maybe_merge(self, seq: str) -> None:
        cover = self.coverage.get(seq, [])
        if len(cover) < 2:
            return
        if any(self.run["units"][o]["status"] == "pending" for o, _ in cover):
            return
        merge_sequence(self.dir, seq, [(o, lab) for o, lab in cover
                                       if self.run["units"][o]["status"] == "done"])

    def write_scores(self) -> Any:
        df = _scores_frame([self.parts[k] for k in sorted(self.parts)])
        write_bytes(self.dir / "scores.parquet", _parquet_bytes(df))
        return df


def merge_sequence(run_dir: Path, seq: str, units: Sequence[tuple[int, int]]) -> int:
    """Merge the staged probabilities of ``units`` ((ordinal, object id)) on ``seq`` into
    ``predictions/<seq>/``: highest quantised probability among foreground claims wins,
    ties -> lower object id. Returns the number of frames written."""
    order = sorted(units, key=lambda t: (t[1], t[0]))
    names: set[str] = set()
    for o, label in order:
        folder = (run_dir / staging_path(o, label, seq, "x")).parent
        if folder.is_dir():
            names.update(p.stem for p in folder.iterdir() if p.suffix == ".png")
    for name in sorted(names):
        best = labels = None
        for o, label in order:
            path = run_dir / staging_path(o, label, seq, name)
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
            write_bytes(run_dir / "predictions" / seq / f"{name}.png", encode_label_png(labels))
    return len(names)


def run_segmenter(index_path: str | Path | Any, spec: str, protocol: str, out_dir: str | Path,
                  selection: Any = None, params: Mapping[str, Any] | None = None,
                  workers: int = 1, executor: str = "local", address: str | None = None,
                  worker_index: str | None = None, resume: bool = False, force: bool = False,
                  save_probabilities: bool = False, save_pseudo_labels: bool = False,
                  seed: int = 0, progress: bool | None = None,
                  log: Callable[[str], None] | None = None,
                  units: Sequence[Any] | None = None) -> RunResult:
    """Run segmenter ``spec`` under ``protocol`` on ``selection`` of the index at
    ``index_path`` and write ``out_dir`` (docs/runs.md).

    ``params``: Config values (text or Python values); ``executor``: ``local`` (``workers``
    processes; 1 = in this process) or ``dask`` (``address`` of a scheduler, or a
    LocalCluster of ``workers`` processes); ``worker_index``: the index path as workers
    see it; ``index_path`` may also be an open index. ``units``: run these ``TeachUnit``s
    instead of the protocol's plan (custom plans, tests).
    ``progress``: None = a bar on a terminal, log lines otherwise. A unit that fails
    is recorded and the run goes on: check ``RunResult.ok``. Bad arguments, an unsupported
    protocol or a refused ``out_dir`` raise :class:`IvosError`.
    """
    from ivos_bench import open_index
    from ivos_bench.index.protocols import plan

    t_start = time.perf_counter()
    if protocol not in PROTOCOLS:
        raise IvosError(f"unknown protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    resolved: ResolvedSegmenter = resolve(spec)
    cls = resolved.cls
    seg_name = cls.name or spec
    if protocol not in cls.protocols:
        raise IvosError(f"segmenter {seg_name} does not support the {protocol} protocol "
                        f"(it supports: {', '.join(cls.protocols) or 'none'})")
    config = build_config(cls.Config, params, seg_name)
    params_json = config_to_json(config)
    _check_executor_args(executor, workers, address)
    if isinstance(index_path, (str, Path)):
        from ivos_bench import open_index

        index_path = Path(index_path).resolve()
        idx = open_index(index_path)
    else:
        idx, index_path = index_path, Path(index_path.path).resolve()
        from ivos_bench.harness.units import _INDEXES

        _INDEXES.setdefault(str(index_path), idx)
    sel = Selection.coerce(selection)
    if units is None:
        from ivos_bench.index.protocols import plan

        units = plan(idx, protocol, sel)
    units = list(units)
    if not units:
        raise IvosError(f"the {protocol} protocol has nothing to run on selection "
                        f"{sel.describe()}", file=index_path)
    uids = _unit_ids(units)
    info = idx.info
    run_dir = Path(out_dir)
    new: dict[str, Any] = {
        "schema": RUN_SCHEMA, "schema_version": RUN_SCHEMA_VERSION, "status": "running",
        "created_utc": _now(), "updated_utc": _now(), "ivos_bench_version": __version__,
        "segmenter": {"spec": spec, "name": seg_name, "class": resolved.class_path,
                      "description": cls.description, "is_oracle": bool(cls.is_oracle),
                      "source": resolved.source, "source_sha256": resolved.source_sha256,
                      "params": params_json},
        "protocol": protocol, "selection": sel.as_dict(), "seed": int(seed),
        "dataset": {"name": info.name, "fingerprint": info.fingerprint,
                    "layout": getattr(info, "layout", None),
                    "schema_version": getattr(info, "schema_version", None),
                    "index_path": str(index_path)},
        "options": {"executor": executor, "workers": workers, "address": address,
                    "worker_index": worker_index, "save_probabilities": save_probabilities,
                    "save_pseudo_labels": save_pseudo_labels},
        "environment": _environment(),
        "units": [_unit_entry(i, uid, u, unit_seed(seed, uid))
                  for i, (uid, u) in enumerate(zip(uids, units, strict=True))],
    }
    if resume and force:
        raise IvosError("--resume and --force exclude each other")
    old = _prepare_dir(run_dir, resume, force)
    if old is not None:
        _check_resumable(old, new, run_dir)
    executor_obj = make_executor(executor, workers, address, idx)
    try:
        if old is not None:
            for entry, prev in zip(new["units"], old["units"], strict=True):
                if prev.get("status") == "done":
                    entry.update({k: prev.get(k) for k in ("status", "worker", "timings",
                                                           "peak_rss_mib")})
            new["created_utc"] = old.get("created_utc", new["created_utc"])
            new["_wall"] = float((old.get("summary") or {}).get("wall_s") or 0.0)
            new["options"]["save_probabilities"] = bool(
                old.get("options", {}).get("save_probabilities", save_probabilities))
            new["options"]["save_pseudo_labels"] = bool(
                old.get("options", {}).get("save_pseudo_labels", save_pseudo_labels))
        run_dir.mkdir(parents=True, exist_ok=True)
        coverage: dict[str, list[tuple[int, int]]] = {}
        for i, u in enumerate(units):
            for seq, label in prediction_labels_of(u):
                coverage.setdefault(seq, []).append((i, label))
        merge = frozenset(s for s, c in coverage.items() if len(c) > 1)
        state = _Run(run_dir, new, units, coverage)
        state.load_parts()
        todo = [i for i, e in enumerate(new["units"]) if e["status"] != "done"]
        state.save()
        task_index = str(worker_index) if worker_index else str(index_path)
        tasks = [UnitTask(ordinal=i, unit_id=uids[i], unit=units[i], protocol=protocol,
                          index_path=task_index, spec=resolved.portable_spec, params=params_json,
                          seed=new["units"][i]["seed"],
                          source_text=resolved.source_text if executor == "dask" else None,
                          merge_sequences=merge,
                          save_probabilities=new["options"]["save_probabilities"],
                          save_pseudo_labels=new["options"]["save_pseudo_labels"])
                 for i in todo]
        total_frames = sum(len(ev.frame_indices) for i in todo for ev in units[i].evaluations)
        bar = _Progress(total_frames, len(todo), progress, log)
        live = executor == "local" and workers == 1
        try:
            for result in executor_obj.run(tasks, bar.frames if live else None):
                state.accept(result)
                bar.unit(uids[result.ordinal], result, live)
            for seq in merge:  # sequences whose units were all done before a resume
                state._maybe_merge(seq)
            failed = any(e["status"] == "failed" for e in new["units"])
            new["status"] = "failed" if failed else "complete"
            if not failed:
                for i in range(len(units)):
                    shutil.rmtree(run_dir / "units" / str(i) / "staging", ignore_errors=True)
        except KeyboardInterrupt:
            new["status"] = "interrupted"
            raise
        finally:
            bar.close()
            new["environment"] = _environment()
            new["_wall"] = float(new.get("_wall", 0.0)) + time.perf_counter() - t_start
            scores = state.write_scores()
            state.save()
    finally:
        executor_obj.close()
    public = {k: v for k, v in new.items() if not k.startswith("_")}
    from ivos_bench.evaluate import global_table

    return RunResult(run_dir, public, scores, global_table(scores), list(public["failures"]))


def _check_executor_args(executor: str, workers: int, address: str | None) -> None:
    if executor not in EXECUTORS:
        raise IvosError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if workers < 1:
        raise IvosError(f"--workers must be at least 1, got {workers}")
    if address and executor != "dask":
        raise IvosError("--address is for --executor dask")


def _check_resumable(old: Mapping[str, Any], new: Mapping[str, Any], run_dir: Path) -> None:
    for key in _IDENTITY:
        if _get(old, key) != _get(new, key):
            raise IvosError(f"cannot resume: {key} differs (run has {_get(old, key)!r}, "
                            f"now {_get(new, key)!r}); use --force to start afresh",
                            file=run_dir / "run.json")
    old_ids = [u.get("id") for u in old.get("units", [])]
    new_ids = [u["id"] for u in new["units"]]
    if old_ids != new_ids:
        raise IvosError("cannot resume: the protocol plan differs from the run's units; "
                        "use --force to start afresh", file=run_dir / "run.json")
