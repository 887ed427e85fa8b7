"""The run loop (docs/runs.md), in named steps: check the request, plan the units,
prepare ``RUN_DIR`` (fresh, or resumed), dispatch the units to an executor, finalise.

The client alone writes ``RUN_DIR`` (:class:`~ivos_bench.harness.run_state.RunState`):
each file atomically, then ``run.json`` after every finished unit, so an interrupted run
keeps its finished units and ``--resume`` does the rest. Sequences that several units
predict are merged once all of them have finished. The index and ``RUN_DIR`` may be
folders or URIs (``s3://...``; docs/runs.md, "Run folders in object storage"): workers
read the frames through the index, the client writes ``RUN_DIR``.
"""

from __future__ import annotations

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
from ivos_bench import run_folder as rf
from ivos_bench.errors import IvosError
from ivos_bench.harness.discovery import ResolvedSegmenter, resolve
from ivos_bench.harness.executors import make_executor
from ivos_bench.harness.index_cache import share_index
from ivos_bench.harness.params import build_config, config_to_json
from ivos_bench.harness.plan import coverage, unit_ids, unit_seed
from ivos_bench.harness.report import RunProgress
from ivos_bench.harness.run_state import RunState, now_utc
from ivos_bench.harness.worker import UnitTask
from ivos_bench.index.selection import Selection
from ivos_bench.storage import AnyPath, StorePath, as_path, settings
from ivos_bench.version import git_commit
from ivos_bench.vocab import EXECUTORS, PROTOCOLS

#: run.json fields that must agree for ``--resume``.
_IDENTITY = ("segmenter.class", "segmenter.params", "protocol", "selection", "seed",
             "dataset.fingerprint")


@dataclass
class RunResult:
    """The outcome of :func:`run_segmenter`. ``scores``: the per-frame table
    (``scores.parquet``); ``per_split``: ``ivos_bench.evaluate.global_table`` of it (row
    ``all``, then one per split: DAVIS statistics, the IVOS mIoU, FBMS P/R/F); ``run``:
    run.json."""

    run_dir: AnyPath
    run: dict[str, Any]
    scores: Any
    per_split: Any
    failures: list[dict[str, Any]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when every unit is done."""
        return not self.failures


@dataclass(frozen=True)
class _Request:
    """A checked request: the resolved segmenter and its validated parameters."""

    spec: str
    protocol: str
    resolved: ResolvedSegmenter
    name: str
    params: dict[str, Any]


def run_segmenter(index_path: str | AnyPath | Any, spec: str, protocol: str,
                  out_dir: str | AnyPath,
                  selection: Any = None, params: Mapping[str, Any] | None = None,
                  workers: int = 1, executor: str = "local", address: str | None = None,
                  worker_index: str | None = None, resume: bool = False, force: bool = False,
                  save_probabilities: bool = False, save_pseudo_labels: bool = False,
                  seed: int = 0, progress: bool | None = None,
                  log: Callable[[str], None] | None = None,
                  units: Sequence[Any] | None = None) -> RunResult:
    """Run segmenter ``spec`` under ``protocol`` on ``selection`` of the index at
    ``index_path`` and write ``out_dir`` (docs/runs.md). Both may be local folders or URIs
    (``s3://bucket/ivos.index``, ``memory://...``), opened with the storage options of
    :func:`ivos_bench.storage.configure`, which the workers get too.

    ``params``: Config values (text or Python values); ``executor``: ``local`` (``workers``
    processes; 1 = in this process) or ``dask`` (``address`` of a scheduler, or a
    LocalCluster of ``workers`` processes); ``worker_index``: the index path as workers
    see it; ``index_path`` may also be an open index. ``units``: run these ``TeachUnit``s
    instead of the protocol's plan (custom plans, tests).
    ``progress``: None = a bar on a terminal, log lines otherwise. A unit that fails
    is recorded and the run goes on: check ``RunResult.ok``. Bad arguments, an unsupported
    protocol or a refused ``out_dir`` raise :class:`IvosError`.
    """
    t_start = time.perf_counter()
    request = _check_request(spec, protocol, params)
    _check_executor_args(executor, workers, address)
    idx, index = _open(index_path)
    sel = Selection.coerce(selection)
    planned = _plan(idx, index, protocol, sel, units)
    uids = unit_ids(planned)
    run_dir = as_path(out_dir, cached=False)  # its files change: never from a cache
    task_index = str(worker_index) if worker_index else str(index)
    if executor == "dask" or workers > 1:
        _check_shareable(task_index)
    new = _new_record(request, idx, index, sel, seed, uids, planned,
                      {"executor": executor, "workers": workers, "address": address,
                       "worker_index": worker_index, "save_probabilities": save_probabilities,
                       "save_pseudo_labels": save_pseudo_labels})
    if resume and force:
        raise IvosError("--resume and --force exclude each other")
    old = _prepare_dir(run_dir, resume, force)
    if old is not None:
        _check_resumable(old, new, run_dir)
    executor_obj = make_executor(executor, workers, address, idx)
    try:
        if old is not None:
            _carry_over(old, new)
        if isinstance(run_dir, Path):  # in a store, folders exist by the objects in them
            run_dir.mkdir(parents=True, exist_ok=True)
        state = RunState(run_dir, new, planned, coverage(planned))
        state.load_parts()
        state.save()
        tasks = _tasks(state, request, uids, task_index, executor)
        scores = _dispatch(state, tasks, executor_obj, uids, progress, log,
                           live=executor == "local" and workers == 1, t_start=t_start)
    finally:
        executor_obj.close()
    from ivos_bench.evaluate import global_table

    public = state.public()
    return RunResult(run_dir, public, scores, global_table(scores), list(public["failures"]))


# ------------------------------------------------------------------------------ check


def _check_request(spec: str, protocol: str, params: Mapping[str, Any] | None) -> _Request:
    if protocol not in PROTOCOLS:
        raise IvosError(f"unknown protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    resolved = resolve(spec)
    cls = resolved.cls
    name = cls.name or spec
    if protocol not in cls.protocols:
        raise IvosError(f"segmenter {name} does not support the {protocol} protocol "
                        f"(it supports: {', '.join(cls.protocols) or 'none'})")
    config = build_config(cls.Config, params, name)
    return _Request(spec, protocol, resolved, name, config_to_json(config))


def _check_executor_args(executor: str, workers: int, address: str | None) -> None:
    if executor not in EXECUTORS:
        raise IvosError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if workers < 1:
        raise IvosError(f"--workers must be at least 1, got {workers}")
    if address and executor != "dask":
        raise IvosError("--address is for --executor dask")


def _open(index_path: str | AnyPath | Any) -> tuple[Any, AnyPath]:
    """The open index and its absolute path or URI (an already open index is shared with
    this process's workers)."""
    if isinstance(index_path, (str, Path, StorePath)):
        from ivos_bench import open_index

        path = _absolute(as_path(index_path))
        return open_index(path), path
    share_index(index_path)
    return index_path, _absolute(as_path(index_path.path))


def _absolute(path: AnyPath) -> AnyPath:
    return path.resolve() if isinstance(path, Path) else path


def _check_shareable(task_index: str) -> None:
    """Refuse an index other processes cannot open (``memory://``) for worker processes."""
    where = as_path(task_index)
    if isinstance(where, StorePath) and where.process_local:
        raise IvosError("this index lives in the memory of this process; worker processes "
                        "cannot open it: use the in-process executor (--workers 1) or an "
                        "index they can read (a folder, s3://...)", file=where)


# ------------------------------------------------------------------------------- plan


def _plan(idx: Any, index: AnyPath, protocol: str, sel: Selection,
          units: Sequence[Any] | None) -> list[Any]:
    if units is None:
        from ivos_bench.index.protocols import plan

        units = plan(idx, protocol, sel)
    planned = list(units)
    if not planned:
        raise IvosError(f"the {protocol} protocol has nothing to run on selection "
                        f"{sel.describe()}", file=index)
    return planned


def _environment() -> dict[str, Any]:
    torch = sys.modules.get("torch")
    return {"python": platform.python_version(), "implementation": platform.python_implementation(),
            "platform": platform.platform(), "machine": platform.machine(),
            "cpu_count": os.cpu_count(), "numpy": np.__version__,
            "torch": getattr(torch, "__version__", None) if torch is not None else None}


def _unit_entry(ordinal: int, uid: str, unit: Any, seed: int) -> dict[str, Any]:
    return {"ordinal": ordinal, "id": uid, "instance": unit.instance,
            "teach_sequence_id": unit.teach_sequence_id,
            "teach_frames": [int(i) for i in unit.teach_frames],
            "masks_given": bool(unit.masks_given), "seed": seed,
            "evaluations": [{"sequence_id": e.sequence_id, "split": e.split,
                             "object_ids": sorted(int(o) for o in e.object_ids),
                             "frames": len(e.frame_indices)} for e in unit.evaluations],
            "status": "pending", "error": None, "worker": None, "timings": None,
            "peak_rss_mib": None, "sequences_done": []}


def _new_record(request: _Request, idx: Any, index: AnyPath, sel: Selection, seed: int,
                uids: list[str], units: list[Any], options: dict[str, Any]) -> dict[str, Any]:
    """run.json of a fresh run (docs/runs.md), every unit pending."""
    info = idx.info
    resolved, cls = request.resolved, request.resolved.cls
    return {
        "schema": rf.RUN_SCHEMA, "schema_version": rf.RUN_SCHEMA_VERSION, "status": "running",
        "created_utc": now_utc(), "updated_utc": now_utc(), "ivos_bench_version": __version__,
        "ivos_bench_commit": git_commit(),
        "segmenter": {"spec": request.spec, "name": request.name, "class": resolved.class_path,
                      "description": cls.description, "is_oracle": bool(cls.is_oracle),
                      "source": resolved.source, "source_sha256": resolved.source_sha256,
                      "params": request.params},
        "protocol": request.protocol, "selection": sel.as_dict(), "seed": int(seed),
        "dataset": {"name": info.name, "fingerprint": info.fingerprint,
                    "layout": getattr(info, "layout", None),
                    "schema_version": getattr(info, "schema_version", None),
                    "index_path": str(index)},
        "options": options,
        "environment": _environment(),
        "units": [_unit_entry(i, uid, u, unit_seed(seed, uid))
                  for i, (uid, u) in enumerate(zip(uids, units, strict=True))],
    }


# ------------------------------------------------------------------- prepare / resume


def _prepare_dir(run_dir: AnyPath, resume: bool, force: bool) -> dict[str, Any] | None:
    """Check/clear ``run_dir``; return the old run.json for ``resume`` (None: fresh run)."""
    if run_dir.exists() and not run_dir.is_dir():
        raise IvosError("exists and is not a folder", file=run_dir)
    if not run_dir.is_dir() or not any(run_dir.iterdir()):
        return None
    run_json = run_dir / rf.RUN_JSON
    if resume:
        if not run_json.is_file():
            raise IvosError("cannot resume: the folder holds no run.json", file=run_dir)
        try:
            return rf.read_run_json(run_dir)
        except IvosError as exc:
            raise type(exc)(f"cannot resume: {exc.message}", exc.location) from exc
    if force:
        if not run_json.is_file():
            raise IvosError("refusing to delete a non-empty folder that is not a run "
                            "(no run.json)", file=run_dir)
        if isinstance(run_dir, StorePath):
            run_json.unlink()  # first: no reader takes the folder for a run from here on
            run_dir.remove_tree()
        else:
            shutil.rmtree(run_dir)
        return None
    raise IvosError("exists and is not empty: use --resume to finish it or --force to replace it",
                    file=run_dir)


def _get(d: Mapping[str, Any], dotted: str) -> Any:
    for part in dotted.split("."):
        d = d.get(part) if isinstance(d, Mapping) else None  # type: ignore[assignment]
    return d


def _check_resumable(old: Mapping[str, Any], new: Mapping[str, Any], run_dir: AnyPath
                     ) -> None:
    for key in _IDENTITY:
        if _get(old, key) != _get(new, key):
            raise IvosError(f"cannot resume: {key} differs (run has {_get(old, key)!r}, "
                            f"now {_get(new, key)!r}); use --force to start afresh",
                            file=run_dir / rf.RUN_JSON)
    old_ids = [u.get("id") for u in old.get("units", [])]
    new_ids = [u["id"] for u in new["units"]]
    if old_ids != new_ids:
        raise IvosError("cannot resume: the protocol plan differs from the run's units; "
                        "use --force to start afresh", file=run_dir / rf.RUN_JSON)


def _carry_over(old: Mapping[str, Any], new: dict[str, Any]) -> None:
    """Take the finished units and the finished sequences of the others, the creation
    time, the wall time so far and the save options of the run being resumed."""
    for entry, prev in zip(new["units"], old["units"], strict=True):
        if prev.get("status") == "done":
            entry.update({k: prev.get(k) for k in ("status", "worker", "timings",
                                                   "peak_rss_mib")})
        entry["sequences_done"] = [d for d in prev.get("sequences_done") or []
                                   if isinstance(d, dict) and {"object", "sequence_id",
                                                               "part"} <= set(d)]
    new["created_utc"] = old.get("created_utc", new["created_utc"])
    new["_wall"] = float((old.get("summary") or {}).get("wall_s") or 0.0)
    for key in ("save_probabilities", "save_pseudo_labels"):
        new["options"][key] = bool(old.get("options", {}).get(key, new["options"][key]))


# --------------------------------------------------------------------------- dispatch


def _tasks(state: RunState, request: _Request, uids: list[str], task_index: str,
           executor: str) -> list[UnitTask]:
    """A task for every unit not done yet."""
    run, units = state.run, state.units
    storage = settings()  # the workers' copy of --storage-option (never in run.json)
    merge = frozenset(s for s, c in state.coverage.items() if len(c) > 1)
    return [UnitTask(ordinal=i, unit_id=uids[i], unit=units[i], protocol=request.protocol,
                     index_path=task_index, spec=request.resolved.portable_spec,
                     params=request.params, seed=run["units"][i]["seed"],
                     source_text=request.resolved.source_text if executor == "dask" else None,
                     merge_sequences=merge,
                     save_probabilities=run["options"]["save_probabilities"],
                     save_pseudo_labels=run["options"]["save_pseudo_labels"],
                     done=state.done_sequences(i), storage=storage)
            for i, e in enumerate(run["units"]) if e["status"] != "done"]


def _dispatch(state: RunState, tasks: list[UnitTask], executor_obj: Any, uids: list[str],
              progress: bool | None, log: Callable[[str], None] | None, *, live: bool,
              t_start: float) -> Any:
    """Run ``tasks`` and record each result; then finalise. Returns the scores table."""
    from concurrent.futures import Future, ThreadPoolExecutor

    total_frames = sum(len(ev.frame_indices) for t in tasks for ev in t.unit.evaluations)
    bar = RunProgress(total_frames, len(tasks), progress, log)
    run = state.run
    # A unit is published (files written and fsynced, scores, run.json) on this thread
    # while the next unit runs; one at a time, in order. A publishing error is raised when
    # the next result arrives or at the end; an interruption waits for the unit being
    # published, so nothing finished is lost.
    publisher = ThreadPoolExecutor(1, thread_name_prefix="ivos-publish")
    published: Future[None] | None = None
    try:
        for result in executor_obj.run(tasks, bar.frames if live else None,
                                       state.accept_part):
            if published is not None:
                published.result()
            published = publisher.submit(state.accept, result)
            bar.unit(uids[result.ordinal], result, live)
        if published is not None:
            published.result()
        _finalise(state)
    except KeyboardInterrupt:
        run["status"] = "interrupted"
        raise
    finally:
        publisher.shutdown(wait=True)
        bar.close()
        run["environment"] = _environment()
        run["_wall"] = float(run.get("_wall", 0.0)) + time.perf_counter() - t_start
        scores = state.write_scores()
        state.save()
    return scores


# --------------------------------------------------------------------------- finalise


def _finalise(state: RunState) -> None:
    """Merge sequences whose units were all done before a resume; set the status; drop
    the staged probabilities of a run with no failure."""
    run = state.run
    for seq, cover in state.coverage.items():
        if len(cover) > 1:
            state.maybe_merge(seq)
    failed = any(e["status"] == "failed" for e in run["units"])
    run["status"] = "failed" if failed else "complete"
    if not failed:
        _drop_staging(state)


def _drop_staging(state: RunState) -> None:
    """Remove the staged probabilities of every unit (in a store: one listing says which
    units have any)."""
    run_dir = state.dir
    if isinstance(run_dir, Path):
        for i in range(len(state.units)):
            shutil.rmtree(run_dir / rf.staging_folder(i), ignore_errors=True)
        return
    units = run_dir / rf.UNITS
    if not units.is_dir():
        return
    listed = units.listed().parent
    for i in range(len(state.units)):
        if (listed / rf.staging_folder(i)).is_dir():
            (run_dir / rf.staging_folder(i)).remove_tree()
