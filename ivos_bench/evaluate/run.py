"""``evaluate_results``: score a results folder against an index under a protocol.

The index and the results folder may be in a store (``ivos_bench.storage``): the results
folder is listed once and each prediction PNG read on its own; worker processes get the
index and the folder pickled with their filesystems (fsspec's are not fork-safe, so they
are spawned), and a process-local store (``memory://``) is scored in
this process.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.evaluate.matching import SequenceMatch, match_proposals
from ivos_bench.evaluate.result import EvaluationResult
from ivos_bench.evaluate.results import (
    ResultsLayout,
    fetch_files,
    read_prediction,
    results_layout,
)
from ivos_bench.evaluate.scoring import (
    PAIR_COLUMNS,
    SCORE_COLUMNS,
    frame_names,
    score_rows,
    sort_scores,
)
from ivos_bench.index.protocols import FRAME_RULES, Evaluation
from ivos_bench.index.selection import Selection
from ivos_bench.progress import progress_bar
from ivos_bench.storage import AnyPath, StorePath, as_path, relative
from ivos_bench.vocab import PROTOCOLS

#: Frames per unit of parallel work (a sequence is split into chunks of this many frames).
CHUNK_FRAMES = 32


@dataclass(frozen=True)
class _Job:
    sequence_id: str
    evaluations: tuple[Evaluation, ...]
    names: tuple[tuple[int, str], ...]


_worker: dict[str, Any] = {}


def _init_worker(idx: Any, layout: ResultsLayout, allow_missing: bool, bound_th: float,
                 matching: bool, missing: frozenset[str] = frozenset()) -> None:
    if isinstance(idx, str):  # spawned worker: reopen the index by its path
        from ivos_bench import open_index

        idx = open_index(idx)
    _worker.update(idx=idx, layout=layout, allow_missing=allow_missing,
                   bound_th=bound_th, matching=matching, missing=missing)


def _run_job(job: _Job) -> dict[str, list[Any]]:
    """The score rows (column -> values, :func:`score_rows`) of one chunk: plain lists,
    cheap to send back from a worker; the caller builds one table of all chunks."""
    w = _worker
    layout: ResultsLayout = w["layout"]
    preds: dict[int, NDArray[np.generic] | None] = {}
    sources: dict[int, str] = {}
    missing: frozenset[str] = w["missing"]
    paths = [(fi, layout.path(job.sequence_id, name)) for fi, name in job.names]
    # a store's files of the chunk in one concurrent request; presence known from the
    # caller's one listing
    fetched = fetch_files([p for _, p in paths
                           if isinstance(p, StorePath) and str(p) not in missing])
    for fi, path in paths:
        sources[fi] = str(path)
        if isinstance(path, StorePath):
            blob = fetched.get(path)
            preds[fi] = None if blob is None else read_prediction(path, blob)
        else:
            preds[fi] = read_prediction(path) if path.is_file() else None
    rows: dict[str, list[Any]] = {c: [] for c in (PAIR_COLUMNS if w["matching"]
                                                  else SCORE_COLUMNS)}
    for ev in job.evaluations:
        part = score_rows(w["idx"], ev, preds, allow_missing=w["allow_missing"],
                          sources=sources, bound_th=w["bound_th"], proposals=w["matching"])
        for c, values in part.items():
            rows[c].extend(values)
    return rows


def _table(parts: Sequence[dict[str, list[Any]]], columns: Sequence[str]) -> pd.DataFrame:
    """One table of the rows of every chunk, in chunk order (untyped, unsorted)."""
    return pd.DataFrame({c: [v for part in parts for v in part[c]] for c in columns})


def _jobs(idx: Any, evaluations: Iterable[Any]) -> list[_Job]:
    by_seq: dict[str, list[Evaluation]] = {}
    for ev in evaluations:
        e = Evaluation(str(ev.sequence_id), tuple(int(i) for i in ev.frame_indices),
                  tuple(int(k) for k in ev.object_ids), None if ev.split is None else str(ev.split))
        by_seq.setdefault(e.sequence_id, []).append(e)
    jobs = []
    for seq in sorted(by_seq):
        names = frame_names(idx, seq)
        wanted = sorted({i for e in by_seq[seq] for i in e.frame_indices})
        lost = [i for i in wanted if i not in names]
        if lost:
            raise IvosError(f"the protocol plan scores frame(s) {lost[:5]} that sequence {seq!r} "
                            "does not have in the index")
        # chunks of frames, so that one long video still spreads over the workers
        for start in range(0, len(wanted), CHUNK_FRAMES):
            part = set(wanted[start:start + CHUNK_FRAMES])
            evs = tuple(Evaluation(e.sequence_id, tuple(i for i in e.frame_indices if i in part),
                              e.object_ids, e.split) for e in by_seq[seq])
            jobs.append(_Job(seq, tuple(e for e in evs if e.frame_indices),
                             tuple((i, names[i]) for i in sorted(part))))
    return jobs


def _missing_paths(layout: ResultsLayout, jobs: Sequence[_Job]) -> list[AnyPath]:
    return [p for j in jobs for _, name in j.names
            if not (p := layout.path(j.sequence_id, name)).is_file()]


def _pool_context(store: bool = False) -> Any:
    # fork shares the opened index with the workers; elsewhere they reopen it by path.
    # A store's filesystem is not fork-safe: its workers are spawned (with this process's
    # environment now, where credentials may come from) and get it pickled.
    if store:
        return mp.get_context("spawn")
    return mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")


def evaluate_results(idx: Any, results_dir: str | AnyPath, protocol: str,
                     selection: Any = None,
                     workers: int = 1, allow_missing: bool = False, *, bound_th: float = 0.008,
                     progress: bool | None = None, names: str = "auto",
                     matching: bool | None = None) -> EvaluationResult:
    """Score the results folder ``results_dir`` (``<sequence_id>/<name>.png``) against ``idx``.

    ``idx``: an ``Index`` or its path; ``protocol``: one of :data:`PROTOCOLS`, whose plan
    (``ivos_bench.index.protocols.plan``) decides the scored sequences, frames and
    objects; ``selection``: a ``Selection``, a mapping of selection keywords, or None.
    Missing predictions raise an IvosError listing them unless ``allow_missing`` (then
    they score as empty and are listed in ``result.missing``). ``workers`` > 1 scores
    sequences in that many processes; the numbers do not depend on it. ``names``: how the
    folder names sequence folders (``ivos_bench.evaluate.results``; ``auto`` detects nested
    ids or the flat names of a DAVIS export). ``matching``: assign predicted ids to
    ground-truth objects per sequence (docs/metrics.md, "Id matching"; the assignments in
    ``result.matching``); None: the protocol's default (on in ``unsupervised``); False:
    predicted ids must be the ground truth's. ``idx`` and ``results_dir`` may be URIs
    (``s3://...``; module docstring); the numbers are those of the same files on disk.
    """
    from ivos_bench.index.protocols import matches_ids, plan

    if protocol not in PROTOCOLS:
        raise IvosError(f"unknown protocol {protocol!r}; choose one of {', '.join(PROTOCOLS)}")
    if workers < 1:
        raise IvosError(f"workers must be at least 1, got {workers}")
    if isinstance(idx, (str, Path, StorePath)):
        from ivos_bench import open_index

        idx = open_index(idx)
    results = as_path(results_dir)
    try:
        found = results.is_dir()
    except OSError as exc:
        raise InputUnreadable(f"cannot read the results folder: {exc}", file=results) from exc
    if not found:
        raise InputUnreadable("results folder not found", file=results)
    if isinstance(results, StorePath):
        results = results.listed()  # one listing answers every check below
    sel = Selection.coerce(selection)
    units = plan(idx, protocol, sel)
    jobs = _jobs(idx, (ev for unit in units for ev in unit.evaluations))
    if not jobs:
        raise IvosError(f"the {protocol} protocol scores nothing in the selection "
                        f"({sel.describe()})")
    layout = results_layout(results, (j.sequence_id for j in jobs), names,
                            strict=not allow_missing)
    absent = _missing_paths(layout, jobs)
    missing = [relative(p, layout.root) for p in absent]
    if missing and not allow_missing:
        shown = ", ".join(missing[:10])
        more = f" and {len(missing) - 10} more" if len(missing) > 10 else ""
        raise IvosError(f"{len(missing)} prediction(s) missing: {shown}{more} (use "
                        "--allow-missing to score them as empty)", file=results)
    match = matches_ids(protocol) if matching is None else bool(matching)
    store = any(isinstance(p, StorePath) for p in (getattr(idx, "path", None),
                                                   getattr(idx, "root", None), results))
    if any(isinstance(p, StorePath) and p.process_local
           for p in (getattr(idx, "path", None), getattr(idx, "root", None), results)):
        workers = 1  # memory://: other processes cannot open these files
    init: tuple[Any, ...] = (idx, layout, allow_missing, bound_th, match,
                             frozenset(str(p) for p in absent if isinstance(p, StorePath)))
    parts: list[dict[str, list[Any]]] = []
    with progress_bar(total=len(jobs), desc="evaluate", unit="chunk", show=progress) as bar:
        if workers == 1 or len(jobs) == 1:
            _init_worker(*init)
            for job in jobs:
                parts.append(_run_job(job))
                bar.update(1)
        else:
            ctx = _pool_context(store)
            import ivos_bench.masks  # noqa: F401  (imported once here, shared by forked workers)

            if ctx.get_start_method() != "fork" and not store:
                init = (str(idx.path), *init[1:])
            with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=ctx,
                                     initializer=_init_worker, initargs=init) as pool:
                for part in pool.map(_run_job, jobs, chunksize=1):
                    parts.append(part)
                    bar.update(1)
    _worker.clear()
    matches: tuple[SequenceMatch, ...] | None = None
    if match:  # parts hold every (object, predicted id) pair; assign per whole sequence
        scores, matches = match_proposals(_table(parts, PAIR_COLUMNS))
    else:
        scores = sort_scores(_table(parts, SCORE_COLUMNS))
    return EvaluationResult(scores, protocol=protocol, frame_rule=FRAME_RULES[protocol],
                            selection=sel.describe(), results_dir=str(results),
                            index=str(getattr(idx, "path", "")) or None, missing=tuple(missing),
                            matching=matches)
