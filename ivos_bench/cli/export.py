"""``ivos-bench export INDEX --to davis|coco|youtube-vis -o OUT``: the index in other tools'
layouts."""

from __future__ import annotations

from typing import Any

import click

from ivos_bench.cli.options import selection_from_kwargs, selection_options, storage_options
from ivos_bench.vocab import DAVIS_FRAMES, EXPORT_FORMATS


@click.command("export")
@click.argument("index_path", metavar="INDEX", type=click.Path(file_okay=False))
@click.option("--to", "to", required=True, type=click.Choice(EXPORT_FORMATS),
              help="Target layout.")
@click.option("-o", "--output", "output", required=True, type=click.Path(),
              help="Folder to write (atomically), or a URI (one object per file).")
@click.option("--symlink", is_flag=True, help="Symlink frames instead of copying them.")
@click.option("--force", is_flag=True, help="Replace an existing output folder.")
@click.option("--davis-train", "davis_train", multiple=True, metavar="SPLIT",
              help="davis: an index split listed in ImageSets/2017/train.txt (repeatable; "
                   "default: train, training and translation, where present).")
@click.option("--davis-val", "davis_val", multiple=True, metavar="SPLIT",
              help="davis: an index split listed in ImageSets/2017/val.txt (repeatable; "
                   "default: every split not in train).")
@click.option("--davis-frames", "davis_frames", type=click.Choice(DAVIS_FRAMES),
              default="annotated", show_default=True,
              help="davis: frames written to JPEGImages; the official evaluators read only "
                   "sequences whose every frame has a mask.")
@selection_options
@storage_options
def export(index_path: str, to: str, output: str, symlink: bool, force: bool,
           davis_train: tuple[str, ...], davis_val: tuple[str, ...], davis_frames: str,
           **kwargs: Any) -> None:
    """Export the selected sequences of INDEX as a DAVIS folder that the official DAVIS
    tools read (palette PNGs, JPEG frames, ImageSets/2017 and 2016), as COCO instances
    (one image per annotated frame) or as YouTube-VIS video instances (one video per
    sequence, one RLE or null per frame), with the fixed category ids of docs/interop.md.

    INDEX (and the dataset it indexes) and OUT may be URIs (s3://..., gs://...): frames
    are copied from the store one by one; --symlink needs a local dataset and OUT."""
    from ivos_bench.index.api import open_index
    from ivos_bench.index.export import EXPORTERS
    from ivos_bench.index.export import export as run_export

    selection = selection_from_kwargs(kwargs)
    if to != "davis" and (davis_train or davis_val or davis_frames != "annotated"):
        raise click.UsageError("--davis-train/--davis-val/--davis-frames apply to --to davis "
                               "only")
    n = run_export(open_index(index_path), to, output, selection, symlink=symlink, force=force,
                   davis_train=davis_train or None, davis_val=davis_val or None,
                   davis_frames=davis_frames)
    click.echo(f"{output}: {n} {EXPORTERS[to].counts} exported as {to}")
