"""``ivos-bench submit RUN_DIR -o submission.zip``: check a run's predictions and pack them."""

from __future__ import annotations

from pathlib import Path

import click

from ivos_bench.cli.options import PathOrURI, storage_options


@click.command("submit")
@click.argument("run_dir", type=PathOrURI(exists=True, file_okay=False))
@click.option("-o", "--output", "out", required=True,
              type=click.Path(dir_okay=False, path_type=Path), help="The zip to write.")
@click.option("--index", "index", default=None,
              type=PathOrURI(exists=True, file_okay=False),
              help="The run's index (default: the one run.json names).")
@click.option("--force", is_flag=True, help="Replace an existing zip.")
@storage_options
def submit(run_dir: Path | str, out: Path, index: Path | str | None, force: bool) -> None:
    """Check that RUN_DIR predicts every scored frame of its protocol plan (right sizes,
    valid object ids, names of the index) and pack predictions, run.json and a SHA256SUMS
    manifest into a deterministic zip. RUN_DIR and --index may be URIs (s3://...)."""
    from ivos_bench.submission import pack_submission

    if out.exists() and not force:
        raise click.ClickException(f"{out} exists (use --force to replace it)")
    summary = pack_submission(run_dir, out, index=index)
    click.echo(f"wrote {out}: {summary.files} prediction(s) of {summary.sequences} "
               f"sequence(s), sha256 {summary.sha256[:16]}...")
