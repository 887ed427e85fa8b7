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
    from ivos_bench.index.summary import GROUPS, summarize

    selection = selection_from_kwargs(kwargs)
    s = summarize(open_index(index_path), selection)
    if as_json:
        click.echo(json.dumps(s, indent=2, sort_keys=True))
        return
    t = s["totals"]
    click.echo(f"{s['index']}: {s['layout']} dataset {s['name']!r} "
               f"(fingerprint {s['fingerprint'][:16]}), selection: {s['selection']}")
    click.echo(f"  {t['sequences']} sequences, {t['frames']} frames, "
               f"{t['annotated_frames']} annotated")
    width = max([len(v) for key in GROUPS for v in s.get(key, {})] or [1])
    for key in GROUPS:
        if key not in s:
            continue
        click.echo(f"{key}:")
        for value, c in s[key].items():
            click.echo(f"  {value:<{width}}  {c['sequences']:>5} seq  {c['frames']:>7} frames"
                       f"  {c['annotated_frames']:>7} annotated")
    click.echo("objects: " + (", ".join(f"{n} {r}" for r, n in s["objects"].items()) or "none"))
    tr = s["trajectories"]
    click.echo(f"trajectories: {tr['sequences']} sequences, {tr['waypoint']} way-points, "
               f"{tr['sample']} spline samples, {tr['recorded']} recorded rows")
