"""What the rerun data loader (``rerun-importer-ivos-bench``, :mod:`ivos_bench.cli.rerun_loader`)
logs: an index folder's sequences, or a RUN_DIR's sequences with its index, to stdout, the
stream rerun reads from an external loader (docs/viewer.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import rerun as rr

from ivos_bench import run_folder as rf
from ivos_bench.errors import IvosError
from ivos_bench.storage import AnyPath, as_path
from ivos_bench.viz.blueprint import make_blueprint
from ivos_bench.viz.recording import APPLICATION_ID, log_recording, select_sequences
from ivos_bench.viz.runs import Run
from ivos_bench.viz.sequence import as_runs


@dataclass(frozen=True)
class Logged:
    """What :func:`log_to_stdout` sent: the sequence ids logged and those left out by the cap."""

    sequence_ids: list[str]
    left_out: list[str] = field(default_factory=list)


def run_index_path(run_dir: str | Path) -> AnyPath:
    """The index a RUN_DIR was made on: run.json's ``dataset.index_path`` (a folder or a
    URI). IvosError when run.json records none, or names a local folder that is gone."""
    info = rf.read_run_json(run_dir)
    dataset = info.get("dataset")
    recorded = dataset.get("index_path") if isinstance(dataset, dict) else None
    where = as_path(run_dir) / rf.RUN_JSON
    if not isinstance(recorded, str) or not recorded:
        raise IvosError("run.json records no dataset.index_path: open the run with "
                        "`ivos-bench view INDEX --run RUN_DIR`", file=where)
    index = as_path(recorded)
    if isinstance(index, Path) and not (index / "meta" / "info.json").is_file():
        raise IvosError(f"the run's index {recorded} (run.json dataset.index_path) is no "
                        "longer there: open the run with `ivos-bench view INDEX --run RUN_DIR`",
                        file=where)
    return index


def log_to_stdout(index: str | AnyPath, runs: list[str | Path] | None = None, *,
                  application_id: str | None = None, recording_id: str | None = None,
                  max_sequences: int | None = None) -> Logged:
    """Log an index's sequences (with ``runs``: only those the runs cover, with the runs'
    layers) to stdout as one recording, ``view``'s layout sent as the default blueprint.

    ``application_id`` and ``recording_id`` (rerun's, when it runs a loader; default
    ``ivos-bench`` and a random id) name the recording; ``max_sequences`` (None: all)
    keeps the first ones in the index's order. Nothing is written before the index and
    the runs are read and the sequences chosen, so a failure leaves stdout empty."""
    from ivos_bench import open_index

    idx = open_index(index)
    run_list: list[Run] = as_runs(runs or [])
    ids = select_sequences(idx, None, run_list, run_sequences=bool(run_list))
    kept, left_out = (ids, []) if max_sequences is None else \
        (ids[:max_sequences], ids[max_sequences:])
    rec = rr.RecordingStream(application_id or APPLICATION_ID, recording_id=recording_id,
                             send_properties=False)
    rec.stdout()
    layouts = log_recording(rec, idx, kept, run_list, blueprint=False)
    # active as well as default: sent as the default only, the viewer's own heuristic layout won
    rec.send_blueprint(make_blueprint(layouts), make_active=True, make_default=True)
    rec.flush()
    rec.disconnect()
    return Logged(kept, left_out)

