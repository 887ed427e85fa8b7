"""Whole recordings: the sequences of a selection of an index, with runs, to an .rrd file,
a spawned viewer or a gRPC server."""

from __future__ import annotations

import contextlib
import os
import re
import socket
import sys
import uuid
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import rerun as rr

from ivos_bench.atomic import atomic_path
from ivos_bench.errors import IvosError
from ivos_bench.index.selection import Selection
from ivos_bench.progress import progress_bar
from ivos_bench.storage import StorePath
from ivos_bench.trajectory.kinematics import DEFAULT_MODEL, RobotModel
from ivos_bench.trajectory.kinematics import robot_model as resolve_model
from ivos_bench.viz.blueprint import SequenceLayout, make_blueprint
from ivos_bench.viz.log import DEFAULT_BATCH
from ivos_bench.viz.runs import Run
from ivos_bench.viz.screenshot import rerun_executable
from ivos_bench.viz.sequence import as_runs, log_sequence

APPLICATION_ID = "ivos-bench"


def selection_slug(selection: Any, run_names: Iterable[str] = ()) -> str:
    """A file-name-safe name of a selection: ``split-scale_instance-bottle2``, ``all``;
    ``runs-<names>`` is added for a recording of the runs' sequences."""
    sel = Selection.coerce(selection)
    parts = [f"{k}-{'+'.join(v)}" for k, v in sel.as_dict().items() if k != "splits_files"]
    names = list(run_names)
    if names:
        parts.append("runs-" + "+".join(names))
    slug = re.sub(r"[^A-Za-z0-9._+=-]+", "-", "_".join(parts)).strip("-")
    return (slug or "all")[:120]


def default_rrd_name(selection: Any, run_names: Iterable[str] = ()) -> str:
    """``ivos-view-<selection slug>.rrd``."""
    return f"ivos-view-{selection_slug(selection, run_names)}.rrd"


def select_sequences(idx: Any, selection: Any, runs: Iterable[Run] = (),
                     run_sequences: bool = False) -> list[str]:
    """Sequence ids of the selection, in the index's order; with ``run_sequences`` only
    those the runs cover (predicted or taught on, :meth:`Run.covered_sequences`)."""
    sel = Selection.coerce(selection)
    df = idx.sequences(selection=sel)
    ids = [str(s) for s in df["sequence_id"]]
    what = f"the selection ({sel.describe()})"
    if run_sequences:
        covered = set().union(*(r.covered_sequences() for r in runs))
        ids = [s for s in ids if s in covered]
        what += " and the runs' sequences"
    if not ids:
        raise IvosError(f"no sequence in {what}")
    return ids


def recording_id_for(idx: Any, sequence_ids: list[str], runs: list[Run]) -> str:
    """A recording id derived from the dataset, sequences and runs: the same inputs give the
    same id, so re-written files replace each other in the viewer."""
    fingerprint = getattr(getattr(idx, "info", None), "fingerprint", "") or ""
    key = "\n".join([str(fingerprint), *sequence_ids, *(str(r.path.resolve()) for r in runs)])
    return str(uuid.uuid5(uuid.NAMESPACE_URL, "ivos-bench:" + key))


def log_recording(rec: rr.RecordingStream, idx: Any, sequence_ids: Iterable[str],
                  runs: Iterable[Run | str | Path] = (), *, polygons: bool = True,
                  batch: int = DEFAULT_BATCH, blueprint: bool = True,
                  robot_model: str | RobotModel = DEFAULT_MODEL) -> list[SequenceLayout]:
    """Log several sequences (and runs) to ``rec``, then send the blueprint; robot task
    sequences draw the arm of ``robot_model`` (a name or alias of
    :data:`ivos_bench.trajectory.kinematics.MODELS`)."""
    resolve_model(robot_model)  # an unknown name fails before anything is logged
    run_list = as_runs(runs)
    ids = list(sequence_ids)
    bar = progress_bar(ids, desc="view", unit="seq", show=None if len(ids) >= 2 else False)
    layouts = [log_sequence(rec, idx, s, run_list, polygons=polygons, batch=batch,
                            robot_model=robot_model) for s in bar]
    if blueprint:
        rec.send_blueprint(make_blueprint(layouts))
    return layouts


def _open(index: Any) -> Any:
    if isinstance(index, (str, os.PathLike, StorePath)):
        from ivos_bench import open_index

        return open_index(index)
    return index


def write_recording(index_path: str | Path | Any, out_rrd: str | Path, selection: Any = None,
                    runs: Iterable[Run | str | Path] = (), *, run_sequences: bool = False,
                    polygons: bool = True, batch: int = DEFAULT_BATCH,
                    robot_model: str | RobotModel = DEFAULT_MODEL,
                    layouts: list[SequenceLayout] | None = None) -> Path:
    """Write one .rrd of the selected sequences with ground truth and the runs' layers.

    ``index_path`` is an index folder (or an opened index); ``selection`` a
    :class:`~ivos_bench.index.selection.Selection` or a mapping of selection keywords
    (``{"instance": "bottle2"}``); ``runs`` are RUN_DIRs; ``run_sequences`` keeps only the
    selected sequences the runs cover (for an ``hri`` run of one taught instance: its
    teaching video with the pseudo-labels and every video it was evaluated on, tasks
    included); ``robot_model`` names the arm drawn in 3D for robot task sequences
    (default the LBR iiwa 14 R820 of IVOS). The file is written atomically
    (a temporary sibling renamed into place). Returns the path written; ``layouts``, when
    given, gets what was logged of each sequence appended (its ``comparisons`` carry the
    runs' comparison summaries).
    """
    out = Path(out_rrd)
    resolve_model(robot_model)
    idx = _open(index_path)
    run_list = as_runs(runs)
    ids = select_sequences(idx, selection, run_list, run_sequences)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id_for(idx, ids, run_list),
                             send_properties=False)
    with contextlib.ExitStack() as stack:
        try:  # renamed onto ``out`` when the block completes, removed when it fails
            tmp = stack.enter_context(atomic_path(out))
        except OSError as exc:
            raise IvosError(f"cannot write the recording here: {exc.strerror or exc}",
                            file=out) from exc
        try:
            rec.save(str(tmp))
            logged = log_recording(rec, idx, ids, run_list, polygons=polygons, batch=batch,
                                   robot_model=robot_model)
            rec.flush()
            rec.disconnect()
            if tmp.stat().st_size == 0:  # the file sink reports its failures only in its log
                raise IvosError("rerun wrote nothing (is the disk full?)", file=out)
        except BaseException:
            with contextlib.suppress(Exception):
                rec.disconnect()
            raise
    if layouts is not None:
        layouts.extend(logged)
    return out


def can_spawn_viewer() -> bool:
    """Whether a native viewer can be started here: a display and the ``rerun`` executable."""
    has_display = sys.platform in ("darwin", "win32") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return has_display and rerun_executable() is not None


#: Where a viewer started with ``rerun`` listens for SDKs.
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"


def check_listening(url: str, timeout: float = 2.0) -> None:
    """IvosError unless something accepts TCP connections at ``url``'s host and port
    (rerun's gRPC client would buffer silently instead of failing)."""
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(url)
        host, port = parts.hostname, parts.port
    except ValueError as exc:
        raise IvosError(f"not a rerun viewer URL: {url} ({exc})") from exc
    if parts.scheme not in ("rerun", "rerun+http", "rerun+https") or not host:
        raise IvosError(f"not a rerun viewer URL: {url} (expected e.g. {DEFAULT_CONNECT_URL})")
    if port is None:
        port = 80 if parts.scheme == "rerun+http" else 443
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except OSError as exc:
        raise IvosError(f"no rerun viewer listens at {url} ({exc.strerror or exc}): start "
                        "one with `rerun`, or use --spawn or --save") from exc


def stream_recording(index_path: str | Path | Any, mode: str, selection: Any = None,
                     runs: Iterable[Run | str | Path] = (), *, run_sequences: bool = False,
                     polygons: bool = True, batch: int = DEFAULT_BATCH,
                     robot_model: str | RobotModel = DEFAULT_MODEL, url: str | None = None,
                     layouts: list[SequenceLayout] | None = None
                     ) -> tuple[rr.RecordingStream, str | None]:
    """Log to a live viewer: ``mode`` ``spawn`` (start a native viewer), ``serve`` (a
    gRPC server in this process; returns its URL) or ``connect`` (to the viewer at
    ``url``, default :data:`DEFAULT_CONNECT_URL`; IvosError when none listens there; the
    data is sent when this returns). The caller keeps the process alive while serving.
    ``layouts`` as in :func:`write_recording`."""
    resolve_model(robot_model)
    if mode == "connect":
        check_listening(url or DEFAULT_CONNECT_URL)
    idx = _open(index_path)
    run_list = as_runs(runs)
    ids = select_sequences(idx, selection, run_list, run_sequences)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id_for(idx, ids, run_list),
                             send_properties=False)
    served: str | None = None
    if mode == "spawn":
        if not can_spawn_viewer():
            raise IvosError("no rerun viewer can be started here (no display, or no `rerun` "
                            "executable): use --save FILE.rrd or --serve")
        rec.spawn()
    elif mode == "serve":
        # the server keeps the whole recording for viewers that connect later
        served = rec.serve_grpc(server_memory_limit="25%")
    elif mode == "connect":
        rec.connect_grpc(url or DEFAULT_CONNECT_URL)
    else:
        raise IvosError(f"unknown viewer mode {mode!r} (spawn, serve or connect)")
    logged = log_recording(rec, idx, ids, run_list, polygons=polygons, batch=batch,
                           robot_model=robot_model)
    rec.flush()
    if mode == "connect":
        rec.disconnect()  # the data is sent (flushed); the viewer keeps the recording
    if layouts is not None:
        layouts.extend(logged)
    return rec, served
