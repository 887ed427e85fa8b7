"""``ivos-bench convert FILE --to via2|via3|coco -o OUT``: VIA <-> VIA, VIA -> COCO."""

from __future__ import annotations

import click

from ivos_bench.vocab import CONVERT_TARGETS, VIA_FORMATS


@click.command("convert")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--to", "to", required=True, type=click.Choice(CONVERT_TARGETS),
              help="Target format.")
@click.option("-o", "--output", "output", required=True, type=click.Path(dir_okay=False),
              help="File to write (atomically; nothing is written on failure).")
@click.option("--format", "fmt", type=click.Choice(VIA_FORMATS), default="json",
              show_default=True, help="VIA targets: project JSON or CSV export.")
@click.option("--images", type=click.Path(file_okay=False), default=None,
              help="COCO: folder of the images, whose headers give their sizes.")
@click.option("--width", type=click.IntRange(min=1), default=None,
              help="COCO: width of every image (with --height) when there is no --images.")
@click.option("--height", type=click.IntRange(min=1), default=None,
              help="COCO: height of every image.")
@click.option("--fps", type=click.FloatRange(min=0, min_open=True), default=None,
              help="VIA 3 video: frames/s to turn region times into frame indices.")
def convert(file: str, to: str, output: str, fmt: str, images: str | None, width: int | None,
            height: int | None, fps: float | None) -> None:
    """Convert VIA FILE (any VIA version, detected from its content) to VIA 1/2/3 or COCO.

    VIA to VIA keeps every region and attribute (VIA 1/2 have no line or extreme shapes:
    they become polyline, rect and circle with the same mask). COCO gets one annotation
    per area region with an RLE mask under the pixel-centre convention.
    """
    from ivos_bench.annotations.convert import convert_file

    res = convert_file(file, to, output, fmt=fmt, images=images, width=width, height=height,
                       fps=fps)
    extra = f", {res.skipped} region(s) without area skipped" if res.skipped else ""
    click.echo(f"{output}: {res.regions} region(s) of {res.files} file(s) written as {to} "
               f"(from VIA {res.source_version} {res.source_variant}{extra})")
