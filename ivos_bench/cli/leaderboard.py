"""``ivos-bench leaderboard add|show|render``: keep and publish the leaderboard."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from ivos_bench.vocab import SCORE_KEYS

_DIR_HELP = "The leaderboard folder (one JSON file per entry)."


def _dir_option(exists: bool) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    return click.option("--dir", "board", default=Path("leaderboard"), show_default=True,
                        type=click.Path(file_okay=False, exists=exists, path_type=Path),
                        help=_DIR_HELP)


def _values(values: tuple[str, ...]) -> list[str] | None:
    out = [v for value in values for v in value.split(",") if v]
    return out or None


@click.group("leaderboard")
def leaderboard() -> None:
    """Add checked runs to the leaderboard, show the rankings, render the pages.

    One ranking per dataset, protocol and split (docs/leaderboard.md); `reported` entries
    come from publications, `measured` ones from runs scored by ivos-bench.
    """


@leaderboard.command("add")
@click.argument("run_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--name", default=None, help="Method name (default: the segmenter's name).")
@click.option("--description", default=None, help="One line (default: the segmenter's).")
@click.option("--link", default=None, help="Paper or code URL (http/https).")
@_dir_option(exists=False)
@click.option("--index", "index", default=None,
              type=click.Path(exists=True, file_okay=False, path_type=Path),
              help="Re-check the run against this index (default: the one run.json names).")
@click.option("--require-index", is_flag=True,
              help="Refuse when no index is at hand to re-check the run.")
@click.option("--replace", is_flag=True, help="Replace an entry of the same name.")
def add(run_dir: Path, name: str | None, description: str | None, link: str | None,
        board: Path, index: Path | None, require_index: bool, replace: bool) -> None:
    """Check RUN_DIR (complete, not an oracle, whole splits, same dataset and protocol plan
    as its index) and add it as a measured entry."""
    from ivos_bench.leaderboard.from_run import add_run

    path = add_run(run_dir, board, name, description=description, link=link, index=index,
                   require_index=require_index, replace=replace,
                   warn=lambda m: click.echo(f"warning: {m}", err=True))
    click.echo(f"added {path}")


@leaderboard.command("show")
@_dir_option(exists=True)
@click.option("--dataset", multiple=True, help="Dataset name(s) to show (repeatable).")
@click.option("--protocol", multiple=True, help="Protocol(s) to show (repeatable).")
@click.option("--split", multiple=True, help="Split(s) to show (repeatable).")
@click.option("--metric", type=click.Choice(SCORE_KEYS), default=None,
              help="Rank by this score instead of the protocol's default.")
def show(board: Path, dataset: tuple[str, ...], protocol: tuple[str, ...],
         split: tuple[str, ...], metric: str | None) -> None:
    """Print the ranked tables, one per dataset, protocol and split."""
    from ivos_bench.leaderboard.ranking import rank
    from ivos_bench.leaderboard.render import format_terminal
    from ivos_bench.leaderboard.store import load_entries

    tables = rank(load_entries(board), dataset=_values(dataset), protocol=_values(protocol),
                  split=_values(split), metric=metric)
    if not tables:
        raise click.ClickException(f"no entries in {board} match the filters")
    click.echo(format_terminal(tables), nl=False)


@leaderboard.command("render")
@_dir_option(exists=True)
@click.option("-o", "--output", "out", required=True,
              type=click.Path(file_okay=False, path_type=Path),
              help="Folder for leaderboard.md and index.html.")
def render_cmd(board: Path, out: Path) -> None:
    """Write a Markdown table and a self-contained HTML page (sortable tables, bar charts)."""
    from ivos_bench.leaderboard.render import render

    for path in render(board, out):
        click.echo(f"wrote {path}")
