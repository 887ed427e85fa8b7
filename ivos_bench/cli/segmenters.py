"""``ivos-bench segmenters``: list the registered segmenters."""

from __future__ import annotations

import click


@click.command("segmenters")
@click.option("-v", "--verbose", is_flag=True, help="Also show protocols and parameters.")
def segmenters(verbose: bool) -> None:
    """List the segmenters of the ivos_bench.segmenters entry-point group: name and one-line
    description (--verbose: protocols, oracle flag, --param keys with types and defaults)."""
    from ivos_bench.harness.discovery import list_segmenters
    from ivos_bench.harness.params import describe

    rows = list_segmenters()
    if not rows:
        click.echo("no segmenters are installed")
        return
    width = max(len(r.name) for r in rows)
    for r in rows:
        if r.cls is None:
            click.echo(f"{r.name:<{width}}  (cannot load: {r.error})")
            continue
        click.echo(f"{r.name:<{width}}  {r.cls.description}")
        if verbose:
            oracle = "  [oracle: refused by the leaderboard]" if r.cls.is_oracle else ""
            click.echo(f"{'':<{width}}  class {r.value}; protocols {', '.join(r.cls.protocols)}"
                       f"{oracle}")
            for name, type_, default, help_ in describe(r.cls.Config):
                text = f"  {help_}" if help_ else ""
                click.echo(f"{'':<{width}}    --param {name}=<{type_}> (default {default}){text}")
