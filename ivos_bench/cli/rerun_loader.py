"""``rerun-importer-ivos-bench``: a rerun external data loader for index folders and RUN_DIRs.

rerun runs every executable on ``$PATH`` whose name starts with ``rerun-importer-`` on each
path it opens, with the path as first argument and options (:data:`RERUN_OPTIONS`); the
loader writes a recording to stdout, or exits :data:`INCOMPATIBLE_EXIT_CODE` for what it
does not load. Given a folder, rerun runs the loaders on the folder and then on each file
inside it, all into one recording. This loader answers to the folder's record file, so
that a folder is logged once, whether rerun opens the folder or the file:

- ``INDEX/meta/info.json`` of an ivos-bench index: the index's sequences, as
  ``ivos-bench view INDEX`` shows them (``rerun INDEX`` or ``rerun INDEX/meta/info.json``);
- ``RUN_DIR/run.json``: the run with the index run.json names, its sequences only
  (``ivos-bench view INDEX --run RUN_DIR --run-sequences``).

Anything else (the folders themselves, other files, missing paths) exits 66 at once: the
decision reads the path with :mod:`pathlib` and :mod:`json` only, before rerun or pandas
is imported. At most ``$IVOS_BENCH_LOADER_MAX_SEQUENCES`` sequences (default
:data:`DEFAULT_MAX_SEQUENCES`; ``0``: all) are logged, the rest named on stderr. An error
is one stderr line and exit 1. stdout carries nothing but rerun's stream. See
docs/viewer.md.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

# light modules (no numpy, pandas or rerun), so that deciding is cheap
from ivos_bench.errors import IvosError
from ivos_bench.run_folder import RUN_JSON, RUN_SCHEMA

#: rerun's "incompatible" exit code (``rr.EXTERNAL_IMPORTER_INCOMPATIBLE_EXIT_CODE``).
INCOMPATIBLE_EXIT_CODE = 66
#: The environment variable capping the sequences logged.
MAX_SEQUENCES_ENV = "IVOS_BENCH_LOADER_MAX_SEQUENCES"
DEFAULT_MAX_SEQUENCES = 50
#: Options rerun 0.41 passes to external loaders (flag -> takes a value). Unknown ones are
#: ignored too. The loader uses the ids; the data has its own timelines and entity paths,
#: so the prefix and the time options are accepted and not applied.
RERUN_OPTIONS: dict[str, bool] = {
    "--application-id": True, "--opened-application-id": True,
    "--recording-id": True, "--opened-recording-id": True,
    "--entity-path-prefix": True,
    "--static": False, "--timeless": False,
    "--time_sequence": True, "--sequence": True,
    "--time_duration_nanos": True, "--time": True, "--time_timestamp_nanos": True,
}
PROG = "rerun-importer-ivos-bench"


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """The path and rerun's options; unknown options are dropped, never an error."""
    parser = argparse.ArgumentParser(prog=PROG, add_help=True, allow_abbrev=False)
    parser.add_argument("path", nargs="?", default=None)
    for flag, takes_value in RERUN_OPTIONS.items():
        if takes_value:
            parser.add_argument(flag, action="append", default=[])
        else:
            parser.add_argument(flag, action="store_true")
    args, _unknown = parser.parse_known_args(list(argv))
    return args


def _json_object(path: Path, limit: int = 1 << 24) -> dict[str, Any] | None:
    """``path``'s JSON object, or None when it is not one (or larger than ``limit``)."""
    try:
        if path.stat().st_size > limit:
            return None
        data = json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def kind_of(path: str | None) -> tuple[str, Path] | None:
    """``("index", INDEX)`` for an ivos-bench index's ``meta/info.json`` (its
    ``created_by`` names ivos-bench), ``("run", RUN_DIR)`` for an ivos-bench ``run.json``
    (its ``schema``), None for anything else. Reads that one small file only."""
    if not path:
        return None
    p = Path(path)
    if p.name == "info.json" and p.parent.name == "meta" and p.is_file():
        data = _json_object(p)
        if data is not None and str(data.get("created_by", "")).startswith("ivos-bench"):
            return "index", p.parent.parent
    elif p.name == RUN_JSON and p.is_file():
        data = _json_object(p)
        if data is not None and data.get("schema") == RUN_SCHEMA:
            return "run", p.parent
    return None


def max_sequences(environ: Mapping[str, str]) -> int | None:
    """The cap from :data:`MAX_SEQUENCES_ENV` (None: no cap). IvosError when it is not
    a whole number >= 0."""
    raw = environ.get(MAX_SEQUENCES_ENV, "").strip()
    if not raw:
        return DEFAULT_MAX_SEQUENCES
    if not raw.isdigit():
        raise IvosError(f"{MAX_SEQUENCES_ENV}={raw!r}: expected a whole number (0: all)")
    return int(raw) or None


def _last(values: list[str]) -> str | None:
    return values[-1] if values else None


def application_id(folder: Path, args: argparse.Namespace) -> str:
    """The viewer's opened application, else the one rerun proposes when it opens
    ``folder`` (the folder's stem; for the record file it would propose ``info``/``run``)."""
    return _last(args.opened_application_id) or Path(os.path.abspath(folder)).stem


def load(kind: str, folder: Path, args: argparse.Namespace, cap: int | None) -> list[str]:
    """Log ``folder`` (an index or a RUN_DIR, by ``kind``) to stdout; returns the sequence
    ids left out by ``cap``. The recording is the one the viewer has open
    (``--opened-recording-id``), else the one rerun proposes (``--recording-id``)."""
    from ivos_bench.viz.loader import log_to_stdout, run_index_path

    app = application_id(folder, args)
    rec = _last(args.opened_recording_id) or _last(args.recording_id)
    if kind == "run":
        logged = log_to_stdout(run_index_path(folder), [folder], application_id=app,
                               recording_id=rec, max_sequences=cap)
    else:
        logged = log_to_stdout(folder, application_id=app, recording_id=rec,
                               max_sequences=cap)
    return logged.left_out


def main(argv: Sequence[str] | None = None) -> int:
    """Console-script entry point; returns the exit status (0, 66 or 1)."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    found = kind_of(args.path)
    if found is None:
        return INCOMPATIBLE_EXIT_CODE
    try:
        cap = max_sequences(os.environ)
        left_out = load(*found, args, cap)
    except Exception as exc:  # one line for rerun's log, never a traceback on stdout
        text = str(exc) if isinstance(exc, IvosError) else f"{type(exc).__name__}: {exc}"
        message = " ".join(text.split())
        sys.stderr.write(f"{PROG}: {args.path}: {message}\n")
        return 1
    if left_out:
        sys.stderr.write(f"{PROG}: {args.path}: logged the first {cap} sequences; "
                         f"{len(left_out)} left out ({', '.join(left_out[:5])}"
                         f"{', ...' if len(left_out) > 5 else ''}); set {MAX_SEQUENCES_ENV} "
                         "to log more (0: all)\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
