"""A tiny synthetic world on disk for the object-storage tests: the dataset (``synth
--preset tiny --seed 0``), its index, a results folder of shifted ground truth and a
run folder, each also copied to a store so that the same command can run on both."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ivos_bench import open_index
from ivos_bench.index.build import build_index
from ivos_bench.masks import encode_palette_png
from ivos_bench.synth import generate

VIZ_PLUGIN = Path(__file__).resolve().parents[1] / "viz" / "viz_plugin.py"


@dataclass(frozen=True)
class World:
    """The local folders: ``root`` the dataset, ``index``, ``results`` (predictions of
    every annotated frame), ``run`` (a RUN_DIR with predictions, probabilities,
    pseudo-labels and scores; None when not made)."""

    root: Path
    index: Path
    results: Path
    run: Path | None = None


def write_predictions(index: Path, out: Path) -> int:
    """The ground truth of every annotated frame shifted by a pixel (palette PNGs,
    nested results layout); the number of files."""
    idx = open_index(index)
    n = 0
    for seq in idx.sequence_ids():
        frames = idx.frames(sequence=seq)
        for fi, name, ann in zip(frames["frame_index"], frames["name"], frames["annotated"],
                                 strict=True):
            if not ann:
                continue
            labels = np.roll(idx.mask(seq, int(fi)), int(fi) % 3 - 1, axis=int(fi) % 2)
            path = out.joinpath(*seq.split("/"), f"{name}.png")
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(encode_palette_png(labels))
            n += 1
    return n


def make_world(base: Path, *, run: bool = False) -> World:
    """The tiny world under ``base`` (module docstring); ``run``: also a RUN_DIR of the
    viewer's test segmenter (hri, probabilities and pseudo-labels saved)."""
    generate(base / "world", preset="tiny", seed=0, progress=False)
    build_index(base / "world", base / "world.index", progress=False)
    write_predictions(base / "world.index", base / "results")
    run_dir = None
    if run:
        from ivos_bench.harness.runner import run_segmenter

        run_dir = base / "run"
        result = run_segmenter(base / "world.index", f"{VIZ_PLUGIN}:Blob", "hri", run_dir,
                               save_probabilities=True, save_pseudo_labels=True,
                               progress=False)
        assert result.ok
    return World(base / "world", base / "world.index", base / "results", run_dir)


def tree(folder: Path) -> dict[str, bytes]:
    """Relative POSIX path -> bytes of every file below a local folder."""
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def store_tree(fs: object, prefix: str) -> dict[str, bytes]:
    """Relative key -> bytes of every object below ``prefix`` (``bucket/key``) of an fsspec
    filesystem."""
    names = fs.find(prefix)  # type: ignore[attr-defined]
    base = prefix.rstrip("/") + "/"
    return {n[len(base):]: fs.cat_file(n) for n in sorted(names)}  # type: ignore[attr-defined]


def copy_to_memory(folder: Path, uri: str) -> None:
    """Every file below ``folder`` into fsspec's in-memory store at ``memory://...``."""
    import fsspec

    fs = fsspec.filesystem("memory")
    base = uri.removeprefix("memory://").rstrip("/")
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            fs.pipe_file(f"{base}/{p.relative_to(folder).as_posix()}", p.read_bytes())



def upload_world(s3: Any, world: World, stem: str, **extra: Path) -> str:
    """A new bucket holding ``world/`` (the dataset), each of ``extra`` (name -> local
    folder, e.g. ``results=world.results``) under its name, and ``world.index`` built from
    the bucket; ``s3://<bucket>``."""
    bucket = f"s3://{s3.bucket(stem)}"
    s3.upload(world.root, f"{bucket}/world")
    for name, folder in extra.items():
        s3.upload(folder, f"{bucket}/{name}")
    build_index(f"{bucket}/world", f"{bucket}/world.index", progress=False)
    return bucket
