"""``ivos-bench evaluate``: score a results folder (or a submission zip) against an index."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

import click

from ivos_bench.cli.options import (
    PathOrURI,
    selection_from_kwargs,
    selection_options,
    storage_options,
)
from ivos_bench.vocab import PROTOCOLS, RESULT_NAMES


@click.command("evaluate")
@click.argument("index", type=PathOrURI(exists=True, file_okay=False))
@click.option("--results", "results", type=PathOrURI(file_okay=False),
              default=None, help="Results folder: <sequence_id>/<name>.png label maps, or "
                                 "flat DAVIS names (<seq>__<...>/<name>.png).")
@click.option("--names", type=click.Choice(RESULT_NAMES), default="auto", show_default=True,
              help="How --results names sequence folders: detected (a sequences.json there, "
                   "else nested ids or flat DAVIS names), nested ids, or flat DAVIS names.")
@click.option("--submission", "submission", type=PathOrURI(dir_okay=False),
              default=None, help="A submission zip to extract safely and score instead.")
@click.option("--protocol", type=click.Choice(PROTOCOLS), required=True,
              help="Which frames and objects are scored (docs/metrics.md).")
@selection_options
@click.option("-o", "--output", "output", type=PathOrURI(file_okay=False),
              default=None, help="Write global/per-sequence CSVs, scores.parquet and "
                                 "evaluation.json into this new folder.")
@click.option("--set", "davis_set", default="val", show_default=True, metavar="NAME",
              help="<set> in the official DAVIS files -o also writes: "
                   "global_results-<set>.csv, per-sequence_results-<set>.csv.")
@click.option("--force", is_flag=True, help="Replace a non-empty --output folder.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON instead.")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Processes scoring sequences in parallel (same numbers for any count).")
@click.option("--allow-missing", is_flag=True,
              help="Score missing predictions as empty masks instead of failing.")
@click.option("--matching/--no-matching", "matching", default=None,
              help="Match predicted ids to ground-truth objects per sequence, as DAVIS "
                   "unsupervised (default: on under unsupervised; off: ids must be equal).")
@storage_options
def evaluate(index: Path | str, results: Path | str | None, submission: Path | str | None,
             protocol: str, output: Path | str | None, force: bool, as_json: bool, workers: int,
             allow_missing: bool, names: str, davis_set: str, matching: bool | None,
             **kwargs: Any) -> None:
    """Score predicted masks against INDEX with DAVIS J/F, the IVOS mIoU and FBMS P/R/F.

    Prints the rule that chose the scored frames and a table (row `all`, then one row per
    split); -o writes the tables and the per-frame scores.

    INDEX, --results, --submission and -o may be URIs (s3://bucket/run/predictions,
    gs://..., az://...; docs/distributed.md): predictions are read one file at a time,
    each output file is one object.
    """
    selection = selection_from_kwargs(kwargs)
    if (results is None) == (submission is None):
        raise click.UsageError("give exactly one of --results DIR and --submission ZIP")
    from ivos_bench.evaluate import evaluate_results
    from ivos_bench.evaluate.davis_csv import official_names

    official_names(davis_set)  # a bad --set fails before the scoring

    tmp: Path | None = None
    try:
        if submission is not None:
            from ivos_bench.submission import extract_submission

            tmp = Path(tempfile.mkdtemp(prefix="ivos-submission-"))
            results = extract_submission(_local_zip(submission, tmp), tmp / "extracted")
        assert results is not None
        res = evaluate_results(index, results, protocol, selection, workers=workers,
                               allow_missing=allow_missing, names=names,
                               matching=matching)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    if output is not None:
        res.write(output, force=force, davis_set=davis_set)
    where = str(submission) if submission is not None else str(results)
    click.echo(f"frames scored: {res.frame_rule}", err=True)
    click.echo(f"{len(res.scores)} object-frames of {res.scores['sequence_id'].nunique()} "
               f"sequence(s) from {where}", err=True)
    if res.missing:
        click.echo(f"warning: {len(res.missing)} missing prediction(s) scored as empty",
                   err=True)
    if res.matching is not None:
        click.echo(f"ids matched per sequence: {res.extra_predicted_objects} extra predicted "
                   "object(s) ignored", err=True)
    if as_json:
        click.echo(res.to_json(), nl=False)
    else:
        click.echo(res.format_table())
    if output is not None:
        click.echo(f"wrote {output}", err=True)


def _local_zip(submission: Path | str, tmp: Path) -> Path:
    """The submission zip as a local file: a zip in a store is downloaded into ``tmp``
    (one read of one object)."""
    from ivos_bench.errors import InputUnreadable
    from ivos_bench.storage import as_path

    src = as_path(submission)
    if isinstance(src, Path):
        return src
    try:
        data = src.read_bytes()
    except FileNotFoundError:
        raise InputUnreadable("no such file", file=src) from None
    except OSError as exc:
        raise InputUnreadable(f"cannot read the submission: {exc}", file=src) from exc
    local = tmp / src.name
    local.write_bytes(data)
    return local
