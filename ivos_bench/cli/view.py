"""``ivos-bench view``: browse sequences, ground truth, runs and trajectories in rerun."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ivos_bench.cli.options import (
    PathOrURI,
    selection_from_kwargs,
    selection_options,
    storage_options,
)
from ivos_bench.vocab import ROBOT_MODEL_ALIASES, ROBOT_MODELS

if TYPE_CHECKING:
    from ivos_bench.viz.blueprint import SequenceLayout


@click.command("view")
@click.argument("index", type=PathOrURI(exists=True, file_okay=False))
@selection_options
@click.option("--run", "runs", multiple=True,
              type=PathOrURI(exists=True, file_okay=False),
              help="A RUN_DIR (a folder or a URI) whose predictions, probabilities, "
                   "pseudo-labels and scores to show (repeatable).")
@click.option("--save", "save", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write an .rrd file (default when no viewer can be spawned: "
                   "ivos-view-<selection>.rrd).")
@click.option("--spawn", is_flag=True, help="Start a native rerun viewer and stream to it.")
@click.option("--serve", is_flag=True,
              help="Serve the recording over gRPC from this process until Ctrl-C.")
@click.option("--connect", "connect", metavar="URL", default=None,
              help="Stream to a running viewer at URL (a `rerun` started on this machine "
                   "listens at rerun+http://127.0.0.1:9876/proxy).")
@click.option("--run-sequences", is_flag=True,
              help="Only the selected sequences the --run folders cover (taught on or "
                   "predicted), e.g. a taught instance's teaching, scale, rotation and task "
                   "videos.")
@click.option("--no-polygons", is_flag=True, help="Leave out the VIA polygon outlines.")
@click.option("--robot-model", type=click.Choice([*ROBOT_MODELS, *ROBOT_MODEL_ALIASES]),
              default=ROBOT_MODELS[0], show_default=True,
              help="The arm drawn in 3D from the joint angles of robot task sequences (the "
                   "index does not record it; the default is the robot of IVOS, "
                   "session.json `robot.model` in docs/data-layout.md).")
@storage_options
def view(index: Path | str, runs: tuple[Path | str, ...], save: Path | None, spawn: bool,
         serve: bool, connect: str | None, run_sequences: bool, no_polygons: bool,
         robot_model: str, **kwargs: Any) -> None:
    """Show INDEX's selected sequences (and --run results) in the rerun viewer.

    Per sequence: frames, ground truth and VIA polygons, each run's predictions,
    probabilities, pseudo-labels and per-frame J/F/IoU, and robot joint trajectories
    with the arm in 3D, on a `frame` and a `time` timeline, laid out ready to read. See
    docs/viewer.md.

    INDEX (and its dataset) and --run may be URIs (s3://..., gs://...): files are read
    one by one as they are logged.
    """
    selection = selection_from_kwargs(kwargs)
    if sum((save is not None, spawn, serve, connect is not None)) > 1:
        raise click.UsageError("give at most one of --save, --spawn, --serve, --connect")
    if run_sequences and not runs:
        raise click.UsageError("--run-sequences needs at least one --run")
    from ivos_bench.viz import recording

    layouts: list[SequenceLayout] = []
    if connect is not None:
        recording.stream_recording(index, "connect", selection, runs, url=connect,
                                   run_sequences=run_sequences, polygons=not no_polygons,
                                   robot_model=robot_model, layouts=layouts)
        click.echo(f"sent to the rerun viewer at {connect}", err=True)
        _echo_comparisons(layouts, len(runs))
        return
    if spawn or serve or (save is None and recording.can_spawn_viewer()):
        mode = "serve" if serve else "spawn"
        _, url = recording.stream_recording(index, mode, selection, runs,
                                            run_sequences=run_sequences,
                                            polygons=not no_polygons, robot_model=robot_model,
                                            layouts=layouts)
        _echo_comparisons(layouts, len(runs))
        if url is None:
            click.echo("sent to the rerun viewer", err=True)
            return
        click.echo(f"serving at {url} (open it with `rerun {url}`); Ctrl-C to stop", err=True)
        while True:  # the server lives in this process
            time.sleep(3600)
    from ivos_bench.storage import as_path

    names = [as_path(r).name for r in runs] if run_sequences else []
    out = save if save is not None else Path(recording.default_rrd_name(selection, names))
    path = recording.write_recording(index, out, selection, runs, run_sequences=run_sequences,
                                     polygons=not no_polygons, robot_model=robot_model,
                                     layouts=layouts)
    size_mib = path.stat().st_size / 2**20
    click.echo(f"wrote {path} ({size_mib:.1f} MiB); open it with `rerun {path}`")
    _echo_comparisons(layouts, len(runs))


def _echo_comparisons(layouts: list[SequenceLayout], num_runs: int) -> None:
    """With two or more runs: the comparison of each later run with the first (totals and
    the top 5 frames by |dJ| over the recording), on stdout."""
    if num_runs < 2:
        return
    from ivos_bench.viz.compare import format_summaries

    summaries = [c.summary for lay in layouts for c in lay.comparisons]
    if not summaries:
        click.echo("compared runs: no sequence is scored by the first run and another")
        return
    for line in format_summaries(summaries, k=5):
        click.echo(line)
