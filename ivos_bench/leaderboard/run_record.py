"""Reading a RUN_DIR (docs/runs.md) for the leaderboard and submissions, and the checks
both apply before they trust a run: not an oracle, complete, whole splits only, and,
when the index is at hand, the same dataset and the same protocol plan."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ivos_bench import run_folder as rf
from ivos_bench.errors import IvosError
from ivos_bench.storage import AnyPath, as_path

#: Selection keys a run may restrict and still stand for the benchmark: whole splits only.
WHOLE_SPLIT_KEYS = frozenset({"split"})


@dataclass(frozen=True)
class RunRecord:
    """The parts of ``run.json`` the leaderboard uses (``raw`` is all of it)."""

    path: AnyPath
    raw: Mapping[str, Any]
    status: str
    protocol: str
    segmenter: Mapping[str, Any]
    selection: Mapping[str, Any]
    dataset_name: str
    fingerprint: str
    index_path: str | None
    units: list[Mapping[str, Any]]

    @property
    def run_dir(self) -> AnyPath:
        return self.path.parent


def _field(data: Mapping[str, Any], dotted: str, kind: type | tuple[type, ...],
           path: AnyPath) -> Any:
    value: Any = data
    for part in dotted.split("."):
        if not isinstance(value, Mapping) or part not in value:
            raise IvosError(f"field '{dotted}' is missing (not a run.json of docs/runs.md?)",
                            file=path)
        value = value[part]
    ok = isinstance(value, bool) if kind is bool else (
        isinstance(value, kind) and not isinstance(value, bool))
    if not ok:
        raise IvosError(f"field '{dotted}' has the wrong type ({type(value).__name__})",
                        file=path)
    return value


def read_run(run_dir: str | AnyPath) -> RunRecord:
    """Read ``run_dir/run.json`` (``ivos_bench.run_folder.read_run_json``; ``run_dir`` a
    folder or a URI); IvosError naming the field when a field the leaderboard needs is
    missing or mistyped."""
    path = as_path(run_dir) / rf.RUN_JSON
    data = rf.read_run_json(run_dir)
    units = _field(data, "units", list, path)
    if not all(isinstance(u, Mapping) for u in units):
        raise IvosError("field 'units' must be a list of objects", file=path)
    index_path = data.get("dataset", {}).get("index_path")
    return RunRecord(
        path=path, raw=data, status=_field(data, "status", str, path),
        protocol=_field(data, "protocol", str, path),
        segmenter=_field(data, "segmenter", Mapping, path),
        selection=_field(data, "selection", Mapping, path),
        dataset_name=_field(data, "dataset.name", str, path),
        fingerprint=_field(data, "dataset.fingerprint", str, path),
        index_path=index_path if isinstance(index_path, str) else None, units=list(units))


def check_not_oracle(run: RunRecord) -> None:
    """Refuse a run of a segmenter that reads the ground truth."""
    is_oracle = _field(run.raw, "segmenter.is_oracle", bool, run.path)
    if is_oracle:
        raise IvosError(f"segmenter {run.segmenter.get('spec')!r} is an oracle (it reads the "
                        "ground truth); oracle runs are not accepted", file=run.path)


def check_complete(run: RunRecord) -> None:
    """Refuse a run that is not ``complete``: any failed, pending or missing unit."""
    if run.status != "complete":
        raise IvosError(f"the run's status is {run.status!r}, not 'complete' (finish it with "
                        "`ivos-bench run ... --resume`)", file=run.path)
    if not run.units:
        raise IvosError("the run has no units", file=run.path)
    bad = [str(u.get("id", u.get("ordinal"))) for u in run.units if u.get("status") != "done"]
    if bad:
        raise IvosError(f"{len(bad)} unit(s) not done: {', '.join(bad[:5])}", file=run.path)
    failures = run.raw.get("failures") or []
    if failures:
        raise IvosError(f"the run records {len(failures)} failure(s)", file=run.path)
    summary = run.raw.get("summary") or {}
    if summary.get("failed", 0) or summary.get("pending", 0) \
            or summary.get("units", len(run.units)) != len(run.units):
        raise IvosError("the run's summary counts failed, pending or missing units",
                        file=run.path)


def check_whole_splits(run: RunRecord) -> None:
    """Refuse a run restricted by anything but whole splits (an instance, a category...):
    its numbers would not stand for the split they are filed under."""
    extra = sorted(k for k, v in run.selection.items() if v and k not in WHOLE_SPLIT_KEYS)
    if extra:
        raise IvosError(f"the run was restricted by {', '.join(extra)}; leaderboard entries "
                        "and submissions must cover whole splits (select with --split only)",
                        file=run.path)


def open_run_index(run: RunRecord, index: str | AnyPath | None) -> Any | None:
    """The index to re-check the run against: ``index`` if given, else the one run.json
    names when it still exists, else None (either may be a URI). Refuses an index whose
    dataset fingerprint (or name) differs from what the run claims."""
    from ivos_bench import open_index

    path = as_path(index) if index is not None else _existing_index(run.index_path)
    if path is None:
        return None
    idx = open_index(path)
    if idx.info.fingerprint != run.fingerprint:
        raise IvosError(f"the run claims dataset fingerprint {run.fingerprint[:16]}... but the "
                        f"index at {path} has {idx.info.fingerprint[:16]}... (another dataset "
                        "or another version of it)", file=run.path)
    if idx.info.name != run.dataset_name:
        raise IvosError(f"the run claims dataset {run.dataset_name!r} but the index at {path} "
                        f"is {idx.info.name!r}", file=run.path)
    return idx


def plan_of(run: RunRecord, idx: Any) -> list[Any]:
    """The protocol plan the run claims to have followed, recomputed on ``idx``."""
    from ivos_bench.index.protocols import plan
    from ivos_bench.index.selection import Selection

    selection = Selection.from_mapping({k: v for k, v in run.selection.items()
                                        if k != "splits_files"})
    return plan(idx, run.protocol, selection)


def check_plan(run: RunRecord, units: list[Any]) -> None:
    """Refuse a run whose units differ from the protocol plan (another protocol, other
    teaching frames, missing or extra evaluations)."""
    if len(units) != len(run.units):
        raise IvosError(f"the {run.protocol} plan on this index has {len(units)} unit(s), the "
                        f"run has {len(run.units)}", file=run.path)
    for planned, recorded in zip(units, run.units, strict=True):
        where = f"unit {recorded.get('id', recorded.get('ordinal'))!r}"
        want = (planned.teach_sequence_id, list(planned.teach_frames), planned.masks_given)
        got = (recorded.get("teach_sequence_id"), recorded.get("teach_frames"),
               recorded.get("masks_given"))
        if want != got:
            raise IvosError(f"{where} teaches {got}, the {run.protocol} protocol plans {want}",
                            file=run.path)
        want_ev = sorted((e.sequence_id, e.split, list(e.object_ids), len(e.frame_indices))
                         for e in planned.evaluations)
        got_ev = sorted((e.get("sequence_id"), e.get("split"), e.get("object_ids"),
                         e.get("frames")) for e in recorded.get("evaluations", []))
        if want_ev != got_ev:
            raise IvosError(f"{where} evaluates other sequences, objects or frames than the "
                            f"{run.protocol} protocol plans", file=run.path)


def read_scores(run: RunRecord) -> Any:
    """The run's per-frame scores table (pandas DataFrame)."""
    return rf.read_scores(run.run_dir)


def check_scores_cover(run: RunRecord, scores: Any, units: list[Any] | None) -> None:
    """Refuse scores that miss (or add) a scored object-frame: of the plan when ``units``
    are given, else of the frame counts run.json records per evaluation."""
    where = run.run_dir / rf.SCORES_PARQUET
    needed = {"sequence_id", "frame_index", "object_id", "J", "F", "split"}
    missing_cols = sorted(needed - set(scores.columns))
    if missing_cols:
        raise IvosError(f"scores.parquet lacks column(s) {', '.join(missing_cols)}",
                        file=where)
    if scores[["J", "F"]].isna().any().any():
        raise IvosError("scores.parquet has missing J or F values", file=where)
    have = list(zip(scores["sequence_id"].astype(str), scores["frame_index"].astype(int),
                    scores["object_id"].astype(int), strict=True))
    if len(set(have)) != len(have):
        raise IvosError("scores.parquet scores some object-frame twice",
                        file=where)
    if units is not None:
        want = {(e.sequence_id, int(f), int(o)) for u in units for e in u.evaluations
                for f in e.frame_indices for o in e.object_ids}
        lost, extra = want - set(have), set(have) - want
        if lost or extra:
            example = sorted(lost or extra)[0]
            raise IvosError(f"scores.parquet {'misses' if lost else 'has unplanned'} "
                            f"{len(lost or extra)} object-frame(s), e.g. sequence {example[0]} "
                            f"frame {example[1]} object {example[2]}", file=where)
        return
    counts: dict[tuple[str, int], int] = {}
    for seq, _, obj in have:
        counts[(seq, obj)] = counts.get((seq, obj), 0) + 1
    for unit in run.units:
        for ev in unit.get("evaluations", []):
            for obj in ev.get("object_ids", []):
                if counts.get((str(ev.get("sequence_id")), int(obj)), 0) != ev.get("frames"):
                    raise IvosError(f"scores.parquet does not hold {ev.get('frames')} scored "
                                    f"frames of object {obj} in {ev.get('sequence_id')}",
                                    file=where)


def _existing_index(index_path: str | None) -> AnyPath | None:
    """The index folder run.json names, when it is there (None when it is not, or its
    store cannot be reached)."""
    if not index_path:
        return None
    try:
        path = as_path(index_path)
        return path if path.is_dir() else None
    except (OSError, IvosError):
        return None
