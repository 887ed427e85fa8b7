"""The run folder ``RUN_DIR`` (docs/runs.md): where each file lives, the ``run.json``
schema and its version check, and the one reader and writer of ``run.json`` and
``scores.parquet``.

The harness writes a run through :func:`write_run_json` and the path helpers; the
leaderboard, submissions, the viewer and the demo read it through :func:`read_run_json`
and :func:`read_scores`. Paths are RUN_DIR-relative POSIX strings.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.jsonfile import read_json_object
from ivos_bench.storage import AnyPath, arrow_filesystem, as_path, write_text

#: The record of the run: what ran, on what, its status and units.
RUN_JSON = "run.json"
#: Per-frame, per-object scores (``ivos_bench.evaluate.SCORE_COLUMNS``).
SCORES_PARQUET = "scores.parquet"
#: The results folder: ``predictions/<sequence_id>/<name>.png`` label maps.
PREDICTIONS = "predictions"
#: ``--save-probabilities``: ``probabilities/<sequence_id>/<object_id>/<name>.png``.
PROBABILITIES = "probabilities"
#: ``--save-pseudo-labels``: ``pseudo_labels/<unit folder>/<name>.png``.
PSEUDO_LABELS = "pseudo_labels"
#: Harness bookkeeping for ``--resume`` (readers ignore it).
UNITS = "units"

#: ``run.json``'s ``schema`` and the ``schema_version`` this ivos-bench reads and writes.
RUN_SCHEMA = "ivos-bench-run"
RUN_SCHEMA_VERSION = 1

#: Key-value metadata of the run's ``scores.parquet``: field -> key (docs/runs.md). Values
#: are UTF-8 text taken from run.json, so the same run gives the same bytes.
SCORES_PROVENANCE_KEYS: dict[str, str] = {
    "run_schema_version": "ivos_bench.run_schema_version",
    "table": "ivos_bench.table",
    "fingerprint": "ivos_bench.fingerprint",
    "protocol": "ivos_bench.protocol",
    "segmenter": "ivos_bench.segmenter",
}

#: Pseudo-label PNG values.
PSEUDO_NEGATIVE_VALUE, PSEUDO_POSITIVE_VALUE, PSEUDO_IGNORED_VALUE = 0, 1, 255


def prediction_file(sequence_id: str, name: str) -> str:
    """The label map of frame ``name`` of ``sequence_id``."""
    return f"{PREDICTIONS}/{sequence_id}/{name}.png"


def probability_file(sequence_id: str, object_id: int, name: str) -> str:
    """The saved foreground probability (``round(255 * p)``) of one object in one frame."""
    return f"{PROBABILITIES}/{sequence_id}/{object_id}/{name}.png"


def pseudo_label_file(unit_folder: str, name: str) -> str:
    """The pseudo-label of teaching frame ``name`` of a unit (``<unit_id>`` or, taught per
    object, ``<unit_id>/<object_id>``)."""
    return f"{PSEUDO_LABELS}/{unit_folder}/{name}.png"


def unit_scores_file(ordinal: int) -> str:
    """The score rows of one finished unit (kept for ``--resume``)."""
    return f"{UNITS}/{ordinal}/{SCORES_PARQUET}"


def unit_part_file(ordinal: int, part: int) -> str:
    """The score rows of one evaluated sequence a unit finished before it was done (kept
    so that ``--resume`` need not segment it again)."""
    return f"{UNITS}/{ordinal}/parts/{part}.parquet"


def staging_folder(ordinal: int) -> str:
    """Where a unit's probabilities wait for the merge of shared sequences."""
    return f"{UNITS}/{ordinal}/staging"


def staging_file(ordinal: int, object_id: int, sequence_id: str, name: str) -> str:
    """One staged probability of unit ``ordinal`` for object ``object_id``."""
    return f"{staging_folder(ordinal)}/{object_id}/{sequence_id}/{name}.png"


def check_run_schema(data: Mapping[str, Any], path: object) -> None:
    """Refuse a ``run.json`` of another schema or schema version (IvosError naming ``path``)."""
    if data.get("schema") != RUN_SCHEMA:
        raise IvosError(f'not an ivos-bench run record ("schema": "{RUN_SCHEMA}" expected)',
                        file=path)
    if data.get("schema_version") != RUN_SCHEMA_VERSION:
        raise IvosError(f"run.json schema_version {data.get('schema_version')!r}; this "
                        f"ivos-bench reads version {RUN_SCHEMA_VERSION}", file=path)


def read_run_json(run_dir: str | AnyPath) -> dict[str, Any]:
    """The checked ``run.json`` of ``run_dir`` (a folder or a URI). InputUnreadable when it
    is absent or not a JSON object; IvosError when it is not this schema and version
    (:func:`check_run_schema`)."""
    path = as_path(run_dir) / RUN_JSON
    if not path.is_file():
        raise InputUnreadable("no run.json here: not a RUN_DIR written by `ivos-bench run`",
                              file=as_path(run_dir))
    try:
        data = read_json_object(path)
    except IvosError as exc:
        raise type(exc)(f"cannot read run.json: {exc.message}", exc.location) from exc
    check_run_schema(data, path)
    return data


def write_run_json(run_dir: str | AnyPath, run: Mapping[str, Any]) -> None:
    """Write ``run`` as ``run_dir/run.json`` atomically (sorted keys, 2-space indent; in a
    store: one object)."""
    write_text(as_path(run_dir) / RUN_JSON, json.dumps(run, indent=2, sort_keys=True) + "\n")


def scores_provenance(run: Mapping[str, Any]) -> dict[str, str]:
    """The provenance metadata (key -> value) of the ``scores.parquet`` of the run whose
    run.json is ``run``: run schema version, table ``scores``, the dataset fingerprint, the
    protocol and the segmenter's name; a field run.json lacks is left out."""
    dataset, segmenter = run.get("dataset") or {}, run.get("segmenter") or {}
    values = {"run_schema_version": run.get("schema_version"), "table": "scores",
              "fingerprint": dataset.get("fingerprint"), "protocol": run.get("protocol"),
              "segmenter": segmenter.get("name")}
    return {SCORES_PROVENANCE_KEYS[k]: str(v) for k, v in values.items() if v is not None}


def read_scores(run_dir: str | AnyPath) -> Any:
    """The run's per-frame scores table (pandas DataFrame); InputUnreadable when absent or
    damaged."""
    import pandas as pd

    path = as_path(run_dir) / SCORES_PARQUET
    if not path.is_file():
        raise InputUnreadable("no scores.parquet in the run", file=as_path(run_dir))
    fs, where = arrow_filesystem(path)
    try:
        return pd.read_parquet(where, filesystem=fs)
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise InputUnreadable(f"cannot read the scores table: {exc}", file=path) from exc
