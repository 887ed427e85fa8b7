"""``ivos-bench info INDEX``: what an index holds, per setting, split, category, ..."""

from __future__ import annotations

import json
from typing import Any

import click

from ivos_bench.cli.options import selection_from_kwargs, selection_options


@click.command("info")
@click.argument("index_path", metavar="INDEX", type=click.Path(file_okay=False))
@selection_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def info(index_path: str, as_json: bool, **kwargs: Any) -> None:
    """Counts of sequences, frames and annotated frames of INDEX (or of a selection), per
    setting / split / transformation / illumination / category / task / actor, objects per
    role, and robot trajectories."""
    from ivos_bench.index.api import open_index
    from ivos_bench.index.summary import format_summary, summarize

    selection = selection_from_kwargs(kwargs)
    s = summarize(open_index(index_path), selection)
    if as_json:
        click.echo(json.dumps(s, indent=2, sort_keys=True))
        return
    click.echo(format_summary(s))
