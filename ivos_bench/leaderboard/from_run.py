"""Adding a run to the leaderboard: the checks, then one ``measured`` entry.

The per-split numbers come from ``ivos_bench.evaluate`` (the metrics engineer's
aggregations of the run's ``scores.parquet``), converted to percent.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ivos_bench.leaderboard.run_record import (
    RunRecord,
    check_complete,
    check_not_oracle,
    check_plan,
    check_scores_cover,
    check_whole_splits,
    open_run_index,
    plan_of,
    read_run,
    read_scores,
)
from ivos_bench.leaderboard.schema import DatasetRef, Entry, SegmenterRef, Source, entry_from_dict
from ivos_bench.leaderboard.schema import entry_to_dict as _to_dict
from ivos_bench.leaderboard.store import save_entry
from ivos_bench.vocab import SCORES

_log = logging.getLogger(__name__)

#: Decimals kept of a percentage (far below any difference that matters).
DECIMALS = 4


def split_scores(scores: Any, protocol: str) -> dict[str, dict[str, float]]:
    """Per split: the score keys ``protocol`` records (``ivos_bench.vocab.SCORES``: mIoU
    and the DAVIS statistics, plus FBMS P/R/F in ``unsupervised``), in percent, from
    ``ivos_bench.evaluate``'s global table. NaN values (a statistic that does not apply)
    are left out; a run without named splits gives ``all``."""
    from ivos_bench.evaluate import EvaluationResult

    table = EvaluationResult.from_scores(scores).global_table()
    # global-table column -> entry score key, for the keys this protocol records
    keys = {s.column: s.key for s in SCORES if protocol in s.protocols}
    rows = {str(r["Split"]): r for r in table.to_dict(orient="records")}
    named = {k: v for k, v in rows.items() if k != "all"} or rows
    out: dict[str, dict[str, float]] = {}
    for split, row in named.items():
        values = {key: round(100.0 * float(row[col]), DECIMALS) for col, key in keys.items()
                  if col in row and row[col] is not None and not math.isnan(float(row[col]))}
        if values:
            out[split] = values
    return out


def entry_from_run(run: RunRecord, scores: dict[str, dict[str, float]], *,
                   name: str | None = None, description: str | None = None,
                   link: str | None = None) -> Entry:
    """The ``measured`` entry of a checked run (validated like any entry file)."""
    seg = run.segmenter
    created = str(run.raw.get("created_utc") or run.raw.get("updated_utc") or "")
    entry = Entry(
        name=name or str(seg.get("name") or seg.get("spec")),
        kind="measured", protocol=run.protocol,
        dataset=DatasetRef(run.dataset_name, run.fingerprint),
        scores=scores, date=created[:10],
        description=description if description is not None else str(seg.get("description") or ""),
        link=link,
        segmenter=SegmenterRef(str(seg.get("spec")), dict(seg.get("params") or {})),
        package_version=str(run.raw.get("ivos_bench_version") or ""),
        source=Source(run=f"run of {created}: {seg.get('class') or seg.get('spec')}, seed "
                          f"{run.raw.get('seed')}, selection "
                          f"{dict(run.selection) or 'everything'}"))
    return entry_from_dict(_to_dict(entry),
                           run.path if isinstance(run.path, Path) else str(run.path))


def add_run(run_dir: str | Path, leaderboard_dir: str | Path, name: str | None = None, *,
            description: str | None = None, link: str | None = None,
            index: str | Path | None = None, require_index: bool = False,
            replace: bool = False, warn: Callable[[str], None] | None = None) -> Path:
    """Check the run at ``run_dir`` and add it to ``leaderboard_dir`` as a measured entry;
    return the entry's path.

    Refused (IvosError naming the file): an oracle segmenter; a run that is not
    ``complete`` (any failed, pending or missing unit); a selection other than whole
    splits; scores that miss object-frames. Against the index (``index``, else the one
    run.json names when it exists): a different dataset fingerprint or name, units that
    differ from the claimed protocol's plan, scores that differ from the plan's frames.
    Without an index those re-checks are skipped (``warn`` is told; default: the
    ``ivos_bench.leaderboard.from_run`` logger, at WARNING) unless
    ``require_index``. An entry of the same name, dataset and protocol is refused unless
    ``replace``.
    """
    run = read_run(run_dir)
    check_not_oracle(run)
    check_complete(run)
    check_whole_splits(run)
    idx = open_run_index(run, index)
    units = None
    if idx is None:
        if require_index:
            raise_missing_index(run)
        (warn or _log.warning)(f"{run.path}: the index it names ({run.index_path}) is not "
                               "here; dataset fingerprint and protocol plan not re-checked "
                               "(give --index)")
    else:
        units = plan_of(run, idx)
        check_plan(run, units)
    scores = read_scores(run)
    check_scores_cover(run, scores, units)
    entry = entry_from_run(run, split_scores(scores, run.protocol), name=name,
                           description=description, link=link)
    return save_entry(entry, leaderboard_dir, replace=replace)


def raise_missing_index(run: RunRecord) -> None:
    """IvosError: the run's index is needed but not at hand."""
    from ivos_bench.errors import IvosError

    raise IvosError(f"the index the run names ({run.index_path}) is not here; give --index "
                    "PATH to check the run against it", file=run.path)
