"""``ivos-bench run``: run a segmenter under a benchmark protocol (docs/runs.md)."""

from __future__ import annotations

from typing import Any

import click

from ivos_bench.cli.options import (
    FolderOrUri,
    selection_from_kwargs,
    selection_options,
    storage_options,
)
from ivos_bench.vocab import EXECUTORS, PROTOCOLS


@click.command("run")
@click.argument("index", type=FolderOrUri(exists=True))
@click.option("--segmenter", "spec", required=True, metavar="SPEC",
              help="Entry-point name (see `ivos-bench segmenters`), module:Class, or "
                   "path/to/file.py:Class.")
@click.option("--protocol", required=True, type=click.Choice(PROTOCOLS),
              help="Benchmark protocol (docs/protocols.md).")
@selection_options
@click.option("-o", "--out", "out_dir", required=True, type=FolderOrUri(),
              help="RUN_DIR to write (docs/runs.md): a folder or a URI (s3://bucket/run).")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Parallel units (local processes, or LocalCluster workers for dask).")
@click.option("--executor", type=click.Choice(EXECUTORS), default="local",
              show_default=True, help="Where units run.")
@click.option("--address", metavar="URL", help="Dask scheduler, e.g. tcp://host:8786 "
              "(without it, --executor dask starts a LocalCluster).")
@click.option("--worker-index", metavar="PATH",
              help="The index path or URI as the workers see it (default: INDEX, absolute).")
@click.option("--param", "params", multiple=True, metavar="KEY=VALUE",
              help="Segmenter parameter (repeatable; `ivos-bench segmenters --verbose`).")
@click.option("--resume", is_flag=True, help="Finish an interrupted or failed run in RUN_DIR.")
@click.option("--force", is_flag=True, help="Replace an existing run in RUN_DIR.")
@click.option("--save-probabilities", is_flag=True,
              help="Also write probabilities/<seq>/<object_id>/<name>.png (0-255).")
@click.option("--save-pseudo-labels", is_flag=True,
              help="Also write the segmenter's pseudo-labels of the teaching frames.")
@click.option("--seed", type=int, default=0, show_default=True, help="Run seed.")
@storage_options
def run(index: str, spec: str, protocol: str, out_dir: str, workers: int, executor: str,
        address: str | None, worker_index: str | None, params: tuple[str, ...], resume: bool,
        force: bool, save_probabilities: bool, save_pseudo_labels: bool, seed: int,
        **kwargs: Any) -> None:
    """Run segmenter SPEC on INDEX under --protocol and write predictions, scores.parquet
    and run.json to RUN_DIR. Exit code 1 when a unit failed (the run still finishes).

    INDEX and RUN_DIR are folders or URIs (s3://bucket/ivos.index, gs://..., az://...):
    workers read the frames from the store through the index, this process writes RUN_DIR
    (docs/runs.md). --storage-option values reach the workers, never RUN_DIR."""
    from ivos_bench.errors import IvosError
    from ivos_bench.harness import parse_param_args, run_segmenter

    selection = selection_from_kwargs(kwargs)
    result = run_segmenter(index, spec, protocol, out_dir, selection=selection,
                           params=parse_param_args(params), workers=workers, executor=executor,
                           address=address, worker_index=worker_index, resume=resume,
                           force=force, save_probabilities=save_probabilities,
                           save_pseudo_labels=save_pseudo_labels, seed=seed,
                           log=lambda m: click.echo(m, err=True))
    if len(result.scores) == 0:
        click.echo("no frames scored")
    for row in result.per_split.to_dict(orient="records") if len(result.scores) else []:
        click.echo(f"{row['Split']}: mIoU {100 * row['mIoU']:.1f}  J&F {100 * row['J&F-Mean']:.1f}"
                   f"  ({row['Objects']} objects, {row['Frames']} frames)")
    click.echo(f"wrote {result.run_dir}")
    if not result.ok:
        names = ", ".join(f["unit"] for f in result.failures)
        raise IvosError(f"{len(result.failures)} unit(s) failed: {names} (tracebacks in "
                        f"{result.run_dir / 'run.json'}; --resume reruns them)")
