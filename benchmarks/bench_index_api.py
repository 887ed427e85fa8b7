"""Per-frame access speed of the index API: ``Index.mask``, ``instance_mask``, ``image``
and the frame look-ups, against the straightforward path that filters the whole tables on
every call (``reference_*`` of tests/index/index_reference.py, what the API did before its
per-sequence lookups), measured in the same process, interleaved. The frame look-up rows
time ``Index._frame_position`` (the row position that ``image``/``mask`` read) against the
reference's row.

Runnable script (``.venv/bin/python benchmarks/bench_index_api.py``): generates (outside
the timing, cached in ``--cache``) the synthetic world of ``--preset`` (default ``small``)
in the raw layout (label maps rasterized from VIA regions) and the DAVIS layout (label maps
from palette PNG files), indexes both, and prints a markdown table per layout of the median
milliseconds per call and the speed-up. "Look-up overhead" is the call minus the work the
call cannot avoid (decoding the file, painting the shapes), measured alone on the same
frames. Ratios compare like with like on a loaded machine; absolute numbers are noisy.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "index"))
from index_reference import (
    reference_frame,
    reference_image,
    reference_instance_mask,
    reference_mask,
)

from ivos_bench import open_index
from ivos_bench.index.build import build_index


def world(cache: Path, preset: str, layout: str) -> Path:
    """The index of the synthetic ``preset`` world in ``layout`` (built once into ``cache``)."""
    from ivos_bench.synth import generate

    root, index = cache / f"{preset}-{layout}", cache / f"{preset}-{layout}-index"
    if not (index / "meta" / "info.json").is_file():
        generate(root, preset, 0, layout, progress=False, force=True)
        build_index(root, index, force=True)
    return index


def scaled(index: Path, k: int) -> Path:
    """A copy of ``index`` whose every table holds its rows ``k`` times, sequence ids
    suffixed ``~0..~k-1`` (same files): an index ``k`` times larger, to show how the per-call
    cost grows with the tables. ``k`` = 1 is ``index`` itself."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    from ivos_bench.index.schema import TABLES

    if k == 1:
        return index
    out = index.with_name(f"{index.name}-x{k}")
    if (out / "meta" / "info.json").is_file():
        return out
    tmp = out.with_name(out.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(index / "meta", tmp / "meta")
    for name in TABLES:
        t = pq.read_table(index / f"{name}.parquet")
        ids = t["sequence_id"].to_pylist()
        col = t.schema.get_field_index("sequence_id")
        parts = [t.set_column(col, t.schema.field(col),
                              pa.array([f"{s}~{i}" for s in ids], pa.string()))
                 for i in range(k)]
        pq.write_table(pa.concat_tables(parts), tmp / f"{name}.parquet")
    tmp.rename(out)
    return out


def per_call_ms(fn: Callable[[Any], object], items: list[Any]) -> float:
    """Mean ms per call of ``fn`` over ``items``."""
    t = time.perf_counter()
    for it in items:
        fn(it)
    return (time.perf_counter() - t) * 1e3 / len(items)


def interleaved(fns: dict[str, Callable[[Any], object]], items: list[Any],
                repeat: int) -> dict[str, float]:
    """Median over ``repeat`` rounds of each function's ms per call, timed in turn."""
    for fn in fns.values():
        fn(items[0])
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            times[k].append(per_call_ms(fn, items))
    return {k: statistics.median(v) for k, v in times.items()}


def bench(index_path: Path, frames: int, repeat: int) -> list[tuple[str, float, float]]:
    """(what, fast ms, reference ms) rows for one index."""
    idx = open_index(index_path)
    t0 = time.perf_counter()
    for name in ("sequences", "frames", "objects", "regions", "masks"):
        idx.table(name)
    t_tables = time.perf_counter() - t0
    f = idx.table("frames")
    ann = f[f["annotated"]]
    step = max(1, len(ann) // frames)
    pick = ann.iloc[::step][:frames]
    items = [(str(s), int(i)) for s, i in zip(pick["sequence_id"], pick["frame_index"],
                                             strict=True)]
    named = [(s, str(n)) for (s, _), n in zip(items, pick["name"], strict=True)]
    objs = idx.table("objects")
    first_inst: dict[str, str] = {}
    for s, inst in zip(objs["sequence_id"], objs["instance"], strict=True):
        if inst is not None:
            first_inst.setdefault(str(s), str(inst))
    with_inst = [(s, i, first_inst.get(s, "none")) for s, i in items]

    t0 = time.perf_counter()
    idx.mask(*items[0])  # builds the lookups this index needs (once per opened index)
    idx.image(*items[0])
    idx.instance_mask(*with_inst[0])
    t_build = time.perf_counter() - t0

    masks = idx.table("masks")
    mask_file = {(str(s), int(i)): str(p) for s, i, p in
                 zip(masks["sequence_id"], masks["frame_index"], masks["file"], strict=True)}
    files = {(s, i): str(idx.root / reference_frame(idx, s, i)["file"]) for s, i in items}

    def decode_only(it: tuple[str, int]) -> object:  # what mask() of a mask file cannot avoid
        with Image.open(idx.root / mask_file[it]) as im:
            return np.asarray(im)

    def imread_only(it: tuple[str, int]) -> object:
        img = cv2.imread(files[it], cv2.IMREAD_COLOR)
        assert img is not None
        return np.ascontiguousarray(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))

    rows: list[tuple[str, float, float]] = []
    r = interleaved({"fast": lambda it: idx._frame_position(*it),
                     "ref": lambda it: reference_frame(idx, *it)}, items, repeat)
    rows.append(("frame look-up by index", r["fast"], r["ref"]))
    r = interleaved({"fast": lambda it: idx._frame_position(*it),
                     "ref": lambda it: reference_frame(idx, *it)}, named, repeat)
    rows.append(("frame look-up by name", r["fast"], r["ref"]))
    r = interleaved({"fast": lambda it: idx.frames(sequence=it[0]),
                     "ref": lambda it: _frames_general(idx, it[0])}, items[::10], repeat)
    rows.append(("`frames(sequence=seq)`", r["fast"], r["ref"]))
    r = interleaved({"fast": lambda it: idx.mask(*it),
                     "ref": lambda it: reference_mask(idx, *it),
                     "floor": decode_only if mask_file else _paint_only(idx)}, items, repeat)
    rows.append(("`mask(seq, frame)`", r["fast"], r["ref"]))
    rows.append(("  look-up overhead of `mask`", r["fast"] - r["floor"], r["ref"] - r["floor"]))
    r = interleaved({"fast": lambda it: idx.instance_mask(*it),
                     "ref": lambda it: reference_instance_mask(idx, *it)}, with_inst, repeat)
    rows.append(("`instance_mask(seq, frame, instance)`", r["fast"], r["ref"]))
    r = interleaved({"fast": lambda it: idx.image(*it),
                     "ref": lambda it: reference_image(idx, *it),
                     "floor": imread_only}, items, repeat)
    rows.append(("`image(seq, frame)`", r["fast"], r["ref"]))
    rows.append(("  look-up overhead of `image`", r["fast"] - r["floor"], r["ref"] - r["floor"]))
    rows.append(("(once) read the tables", t_tables * 1e3, float("nan")))
    rows.append(("(once) build the lookups: first mask+image+instance_mask", t_build * 1e3,
                 float("nan")))
    return rows


def _frames_general(idx: Any, seq: str) -> object:
    df = idx.table("frames")
    ids = set(idx.sequences(sequence=seq)["sequence_id"])
    return df[df["sequence_id"].isin(ids)].reset_index(drop=True)


def _paint_only(idx: Any) -> Callable[[tuple[str, int]], object]:
    """The rasterization alone of a frame's regions (shapes prepared outside the timing)."""
    import json

    from ivos_bench.annotations.model import Shape, ShapeKind
    from ivos_bench.annotations.raster import shape_mask

    regions = idx.table("regions")
    frames = idx.table("frames")
    size = {(str(s), int(i)): (int(h), int(w)) for s, i, h, w in
            zip(frames["sequence_id"], frames["frame_index"], frames["height"], frames["width"],
                strict=True)}
    shapes: dict[tuple[str, int], list[tuple[Shape, int]]] = {}
    for s, i, k, xs, ys, p, oid in zip(regions["sequence_id"], regions["frame_index"],
                                       regions["shape_kind"], regions["points_x"],
                                       regions["points_y"], regions["params"],
                                       regions["object_id"], strict=True):
        kind = ShapeKind(k)
        if kind.has_area:
            pts = np.stack([np.asarray(xs, np.float64), np.asarray(ys, np.float64)], axis=1)
            shapes.setdefault((str(s), int(i)), []).append(
                (Shape(kind, pts.reshape(-1, 2), json.loads(str(p))), int(oid)))

    def paint(it: tuple[str, int]) -> object:
        h, w = size[it]
        out = np.zeros((h, w), np.uint8)
        for shape, oid in shapes.get(it, []):
            out[shape_mask(shape, h, w)] = oid
        return out

    return paint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--preset", default="small")
    parser.add_argument("--layouts", default="raw,davis")
    parser.add_argument("--frames", type=int, default=200, help="annotated frames timed")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--scale", type=int, default=1,
                        help="replicate every table this many times (a larger index)")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/ivos-bench-index-api"))
    args = parser.parse_args()
    for layout in args.layouts.split(","):
        index = scaled(world(args.cache, args.preset, layout), args.scale)
        idx = open_index(index)
        f = idx.table("frames")
        times = f" x{args.scale} (tables replicated)" if args.scale > 1 else ""
        print(f"\n### `{args.preset}` preset{times}, {layout} layout: "
              f"{len(idx.table('sequences'))} "
              f"sequences, {len(f)} frames ({int(f['annotated'].sum())} annotated, "
              f"{int(f['width'].iloc[0])}x{int(f['height'].iloc[0])}), "
              f"{len(idx.table('regions'))} regions, {len(idx.table('masks'))} mask files; "
              f"{args.frames} frames, median of {args.repeat}\n")
        print("| per call | fast (ms) | filtering reference (ms) | speed-up |")
        print("|---|---|---|---|")
        for what, fast, ref in bench(index, args.frames, args.repeat):
            ratio = "" if ref != ref or fast <= 0 else f"{ref / fast:.1f}x"
            shown = "" if ref != ref else f"{ref:.3f}"
            print(f"| {what} | {fast:.3f} | {shown} | {ratio} |")


if __name__ == "__main__":
    main()
