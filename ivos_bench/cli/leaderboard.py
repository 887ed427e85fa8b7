"""``ivos-bench leaderboard add|show|render``: keep and publish the leaderboard."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from ivos_bench.vocab import LEADERBOARD_ENTRIES, SCORE_KEYS

_DIR_HELP = ("Your leaderboard folder (one JSON file per entry). Default: "
             "$IVOS_BENCH_LEADERBOARD, else the platform's user data folder "
             "(~/.local/share/ivos-bench/leaderboard on Linux; `ivos-bench info --paths`).")
_ENTRIES_HELP = ("Which entries: the shipped ones merged with your folder's (all; your "
                 "entry wins where an id is in both), only the shipped ones, only your folder's.")


def _dir_option(func: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--dir", "board", default=None,
                        type=click.Path(file_okay=False, path_type=Path), help=_DIR_HELP)(func)


def _entries_option(func: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--entries", type=click.Choice(LEADERBOARD_ENTRIES), default="all",
                        show_default=True, help=_ENTRIES_HELP)(func)


def _board(board: Path | None, entries: str) -> tuple[list[Any], str]:
    """The entries show/render use and where they were read (for messages); replaced
    shipped ids are noted on stderr."""
    from ivos_bench.leaderboard.folders import load_board, resolve_folder

    merged = load_board(board, entries)
    folder = resolve_folder(board)[0]
    if merged.replaced:
        click.echo(f"note: {folder} replaces the shipped entries "
                   f"{', '.join(merged.replaced)}", err=True)
    where = {"all": f"the shipped entries and {folder}", "shipped": "the shipped entries",
             "folder": str(folder)}[entries]
    return merged.entries, where


def _values(values: tuple[str, ...]) -> list[str] | None:
    out = [v for value in values for v in value.split(",") if v]
    return out or None


@click.group("leaderboard")
def leaderboard() -> None:
    """Add checked runs to the leaderboard, show the rankings, render the pages.

    One ranking per dataset, protocol and split (docs/leaderboard.md); `reported` entries
    come from publications, `measured` ones from runs scored by ivos-bench. `show` and
    `render` read the entries shipped with ivos-bench merged with your folder's (an entry
    id in both: yours wins); `add` writes to your folder, never into the package.
    """


@leaderboard.command("add")
@click.argument("run_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--name", default=None, help="Method name (default: the segmenter's name).")
@click.option("--description", default=None, help="One line (default: the segmenter's).")
@click.option("--link", default=None, help="Paper or code URL (http/https).")
@_dir_option
@click.option("--index", "index", default=None,
              type=click.Path(exists=True, file_okay=False, path_type=Path),
              help="Re-check the run against this index (default: the one run.json names).")
@click.option("--require-index", is_flag=True,
              help="Refuse when no index is at hand to re-check the run.")
@click.option("--replace", is_flag=True, help="Replace an entry of the same name.")
def add(run_dir: Path, name: str | None, description: str | None, link: str | None,
        board: Path | None, index: Path | None, require_index: bool, replace: bool) -> None:
    """Check RUN_DIR (complete, not an oracle, whole splits, same dataset and protocol plan
    as its index) and add it as a measured entry to your leaderboard folder."""
    from ivos_bench.leaderboard.folders import shipped_leaderboard_dir, writable_folder
    from ivos_bench.leaderboard.from_run import add_run

    folder = writable_folder(board)
    path = add_run(run_dir, folder, name, description=description, link=link, index=index,
                   require_index=require_index, replace=replace,
                   warn=lambda m: click.echo(f"warning: {m}", err=True))
    click.echo(f"added {path}")
    shipped = shipped_leaderboard_dir()
    if (shipped / path.name).is_file() and path.parent.resolve() != shipped.resolve():
        click.echo(f"note: it replaces the shipped entry {path.stem} in show and render",
                   err=True)


@leaderboard.command("show")
@_dir_option
@_entries_option
@click.option("--dataset", multiple=True, help="Dataset name(s) to show (repeatable).")
@click.option("--protocol", multiple=True, help="Protocol(s) to show (repeatable).")
@click.option("--split", multiple=True, help="Split(s) to show (repeatable).")
@click.option("--metric", type=click.Choice(SCORE_KEYS), default=None,
              help="Rank by this score instead of the protocol's default.")
def show(board: Path | None, entries: str, dataset: tuple[str, ...], protocol: tuple[str, ...],
         split: tuple[str, ...], metric: str | None) -> None:
    """Print the ranked tables, one per dataset, protocol and split."""
    from ivos_bench.leaderboard.ranking import rank
    from ivos_bench.leaderboard.render import format_terminal

    items, where = _board(board, entries)
    tables = rank(items, dataset=_values(dataset), protocol=_values(protocol),
                  split=_values(split), metric=metric)
    if not tables:
        raise click.ClickException(f"no entries in {where} match the filters")
    click.echo(format_terminal(tables), nl=False)


@leaderboard.command("render")
@_dir_option
@_entries_option
@click.option("-o", "--output", "out", required=True,
              type=click.Path(file_okay=False, path_type=Path),
              help="Folder for leaderboard.md and index.html.")
def render_cmd(board: Path | None, entries: str, out: Path) -> None:
    """Write a Markdown table and a self-contained HTML page (sortable tables, bar charts)."""
    from ivos_bench.leaderboard.render import render_entries

    for path in render_entries(_board(board, entries)[0], out):
        click.echo(f"wrote {path}")
