"""``ivos-bench index ROOT -o INDEX``: build the unified Parquet index of a dataset."""

from __future__ import annotations

import time

import click

from ivos_bench.cli.options import storage_options
from ivos_bench.vocab import LAYOUTS


@click.command("index")
@click.argument("root", type=click.Path(file_okay=False))
@click.option("-o", "--output", "output", required=True, type=click.Path(),
              help="Index folder to write (atomically).")
@click.option("--layout", type=click.Choice(LAYOUTS), default=None,
              help="Layout of ROOT (default: detected).")
@click.option("--strict", is_flag=True, help="Turn warnings into errors.")
@click.option("--force", is_flag=True, help="Replace an existing index folder.")
@click.option("--splits-file", "splits_files", multiple=True,
              type=click.Path(exists=True), help="Split file or folder to apply instead of "
              "the built-in ones for the layout (repeatable).")
@click.option("--attribute-map", "attribute_map", metavar="FIELD=ATTR,...", default=None,
              help="Read the IVOS fields from other region attributes, e.g. "
              "category=class,instance=object_id,role=kind (wins over dataset.json's "
              "attribute_map field by field).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes parsing the annotation files (default: the CPU count, up to "
              "4, when they total more than 32 MB, else 1). The index does not depend on it.")
@storage_options
def index(root: str, output: str, layout: str | None, strict: bool, force: bool,
          splits_files: tuple[str, ...], attribute_map: str | None,
          workers: int | None) -> None:
    """Index the dataset at ROOT (IVOS raw, IVOS release, DAVIS or FBMS) into INDEX.

    ROOT and INDEX are folders or URIs (s3://bucket/ivos, gs://..., az://...;
    docs/distributed.md): files are read one by one as needed, never the whole dataset.

    Writes meta/info.json and the Parquet tables of docs/index-schema.md. Warnings go
    to stderr; re-indexing an unchanged dataset gives byte-identical files.
    """
    from ivos_bench.annotations.schema import parse_attribute_map
    from ivos_bench.index.build import build_index
    from ivos_bench.index.splits import load_split_paths

    amap = parse_attribute_map(attribute_map)
    sets = load_split_paths(splits_files) if splits_files else None
    start = time.perf_counter()
    info = build_index(root, output, layout=layout, strict=strict, force=force,
                       split_sets=sets, attribute_map=amap,
                       workers=workers)  # warnings: logged, shown by the CLI
    took = time.perf_counter() - start
    c = info.counts
    click.echo(f"{output}: {info.layout} dataset {info.name!r}: {c['sequences']} sequences, "
               f"{c['frames']} frames ({c['annotated_frames']} annotated), {c['objects']} "
               f"objects, {c['regions']} regions, {c['masks']} mask files, "
               f"{c['trajectories']} trajectory rows; fingerprint {info.fingerprint[:16]}; "
               f"{took:.1f} s ({c['annotated_frames'] / max(took, 1e-9):,.0f} annotated frames/s)")
