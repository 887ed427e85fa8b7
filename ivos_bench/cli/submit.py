"""``ivos-bench submit RUN_DIR -o submission.zip``: check a run's predictions and pack them."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("submit")
@click.argument("run_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("-o", "--output", "out", required=True,
              type=click.Path(dir_okay=False, path_type=Path), help="The zip to write.")
@click.option("--index", "index", default=None,
              type=click.Path(exists=True, file_okay=False, path_type=Path),
              help="The run's index (default: the one run.json names).")
@click.option("--force", is_flag=True, help="Replace an existing zip.")
def submit(run_dir: Path, out: Path, index: Path | None, force: bool) -> None:
    """Check that RUN_DIR predicts every scored frame of its protocol plan (right sizes,
    valid object ids, names of the index) and pack predictions, run.json and a SHA256SUMS
    manifest into a deterministic zip."""
    from ivos_bench.submission import pack_submission

    if out.exists() and not force:
        raise click.ClickException(f"{out} exists (use --force to replace it)")
    summary = pack_submission(run_dir, out, index=index)
    click.echo(f"wrote {out}: {summary.files} prediction(s) of {summary.sequences} "
               f"sequence(s), sha256 {summary.sha256[:16]}...")
