"""``ivos-bench info INDEX``: what an index holds, per setting, split, category, ...;
``ivos-bench info --paths``: where this ivos-bench reads and writes its own things."""

from __future__ import annotations

import json
import os
from typing import Any

import click

from ivos_bench.cli.options import selection_from_kwargs, selection_options, storage_options


def _paths() -> dict[str, dict[str, Any]]:
    """name -> {path, source, exists}: the package, its data, the user's folders."""
    import ivos_bench
    from ivos_bench.demo import default_demo_dir
    from ivos_bench.leaderboard.folders import user_leaderboard_dir
    from ivos_bench.resources import data_dir, data_files, user_cache_dir
    from ivos_bench.version import __version__, git_commit

    def row(path: object, source: str) -> dict[str, Any]:
        return {"path": str(path), "source": source, "exists": os.path.exists(str(path))}

    commit = git_commit()
    board, board_source = user_leaderboard_dir()
    demo_source = "$IVOS_BENCH_CACHE" if os.environ.get("IVOS_BENCH_CACHE") else "default"
    out: dict[str, dict[str, Any]] = {
        "version": {"path": __version__, "source": "package", "exists": True},
        "commit": {"path": commit, "source": "git checkout" if commit else
                   "installed package (no git checkout)", "exists": commit is not None},
        "package": row(os.path.dirname(ivos_bench.__file__), "import"),
    }
    for name in ("splits", "leaderboard"):
        files = data_files(name)
        kind = "package data" if str(files) == str(data_dir(name)) else \
            f"package data extracted from {files}"
        out[f"shipped {name}"] = row(data_dir(name), kind)
    out["user leaderboard"] = row(board, board_source)
    out["demo folder"] = row(default_demo_dir(), demo_source)
    out["cache"] = row(user_cache_dir(), "default")
    return out


@click.command("info")
@click.argument("index_path", metavar="INDEX", required=False, type=click.Path(file_okay=False))
@selection_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.option("--paths", is_flag=True,
              help="Instead of an index: show where ivos-bench reads each thing from (version, "
                   "git commit, package, shipped splits and leaderboard, your leaderboard "
                   "folder, demo folder, cache).")
@storage_options
def info(index_path: str | None, as_json: bool, paths: bool, **kwargs: Any) -> None:
    """Counts of sequences, frames and annotated frames of INDEX (or of a selection), per
    setting / split / transformation / illumination / category / task / actor, objects per
    role, and robot trajectories; INDEX may be a URI (s3://..., gs://...). With --paths
    (no INDEX): where this ivos-bench reads its shipped data and keeps yours."""
    if paths:
        if index_path is not None:
            raise click.UsageError("give INDEX or --paths, not both")
        found = _paths()
        if as_json:
            click.echo(json.dumps(found, indent=2, sort_keys=True))
            return
        for name, row in found.items():
            note = "" if row["exists"] or name == "commit" else ", not created yet"
            click.echo(f"{name:<20} {row['path'] or '-'}  ({row['source']}{note})")
        return
    if index_path is None:
        raise click.UsageError("Missing argument 'INDEX' (or give --paths).")
    from ivos_bench.index.api import open_index
    from ivos_bench.index.summary import format_summary, summarize

    selection = selection_from_kwargs(kwargs)
    s = summarize(open_index(index_path), selection)
    if as_json:
        click.echo(json.dumps(s, indent=2, sort_keys=True))
        return
    click.echo(format_summary(s))
