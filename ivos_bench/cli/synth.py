"""``ivos-bench synth``: write a synthetic IVOS world in the real on-disk formats."""

from __future__ import annotations

import click

from ivos_bench.vocab import LAYOUTS, SYNTH_PRESETS, SYNTH_STYLES, VIA_FORMATS, VIA_VERSIONS


@click.command("synth")
@click.argument("out", type=click.Path(file_okay=False, path_type=str))
@click.option("--preset", type=click.Choice(SYNTH_PRESETS), default="small",
              show_default=True,
              help="World size: tiny (tests), small (demo), medium (twice small's taught "
                   "instances and tasks), train (small with 4x its DAVIS videos: MotAdapt's "
                   "training world), full (paper counts).")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Random seed; same seed -> same bytes.")
@click.option("--layout", type=click.Choice(LAYOUTS), default="raw",
              show_default=True,
              help="raw: IVOS curator layout; release: IVOS release; davis: DAVIS training videos; "
                   "fbms: the same videos in the FBMS-59 layout.")
@click.option("--via-version", type=click.Choice([str(v) for v in VIA_VERSIONS]), default="2",
              show_default=True,
              help="VIA version of the raw layout's annotation files.")
@click.option("--via-format", type=click.Choice(VIA_FORMATS), default="json",
              show_default=True, help="VIA file format of the raw layout's annotations.")
@click.option("--style", type=click.Choice(SYNTH_STYLES), default="standard",
              show_default=True,
              help="Appearance (docs/data-layout.md, World styles): standard (the generator "
                   "as always, same bytes); varied (the training distribution: room and "
                   "natural backgrounds, wide light, noise, blur, JPEG, material, clutter, "
                   "hand and camera-shake ranges); heldout-tiles and heldout-dim (HELD OUT: "
                   "never train or tune on them; tiled walls, green fluorescent light, JPEG "
                   "40-54, shake 4.5-7 px / dim, smooth natural backgrounds, noise 9.5-12, "
                   "blur 1.3-1.8, strong highlights, more clutter).")
@click.option("--force", is_flag=True, help="Replace OUT if it exists and is not empty.")
def synth(out: str, preset: str, seed: int, layout: str, via_version: str, via_format: str,
          style: str, force: bool) -> None:
    """Write the synthetic world of PRESET and SEED to folder OUT (docs/data-layout.md)."""
    from ivos_bench.synth import generate

    result = generate(out, preset, seed, layout, int(via_version), via_format, force,
                      style=style)
    styled = "" if result.style == "standard" else f", style {result.style}"
    click.echo(f"wrote {result.path} ({result.layout} layout, preset {result.preset}, "
               f"seed {result.seed}{styled}): {result.sequences} sequences, "
               f"{result.frames} frames, "
               f"{result.annotated_frames} annotated, {result.regions} regions "
               f"in {result.seconds:.1f} s")
