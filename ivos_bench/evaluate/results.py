"""Reading a results folder: the DAVIS results layout ``<sequence folder>/<name>.png``.

The one place that knows how a results folder names its sequence folders
(docs/interop.md): ``nested`` (the sequence id as a path, ``Scale/bowl1/00000.png``) or
``davis`` (the flat name of a DAVIS export, ``Scale__bowl1/00000.png``: the id with ``/`` ->
``__``, or what a ``sequences.json`` mapping file in the folder says). ``auto`` uses the
mapping file when the folder has one, else whichever naming finds more of the scored
sequences' folders.

A results folder is a local folder or a folder in a store (``ivos_bench.storage``: a
URI or StorePath); a store's folder is listed once and each PNG read on its own.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ivos_bench.errors import IvosError
from ivos_bench.index.davis_export import SEQUENCES_JSON, davis_name
from ivos_bench.storage import AnyPath, StorePath, as_path
from ivos_bench.vocab import RESULT_NAMES


def prediction_path(results_dir: AnyPath, sequence_id: str, name: str) -> AnyPath:
    """Where the prediction of frame ``name`` of ``sequence_id`` lies in a nested results
    folder (``<sequence_id>/<name>.png``)."""
    return results_dir.joinpath(*sequence_id.split("/"), f"{name}.png")


@dataclass(frozen=True)
class ResultsLayout:
    """A results folder and how it names sequence folders. ``root``: the folder;
    ``names``: ``nested`` or ``davis``; ``folders``: sequence id -> folder name, for
    ``davis`` (ids missing there use :func:`davis_name`)."""

    root: AnyPath
    names: str = "nested"
    folders: dict[str, str] = field(default_factory=dict)

    def path(self, sequence_id: str, name: str) -> AnyPath:
        """The prediction file of frame ``name`` of ``sequence_id``."""
        if self.names == "nested":
            return prediction_path(self.root, sequence_id, name)
        folder = self.folders.get(sequence_id, davis_name(sequence_id))
        return self.root / folder / f"{name}.png"


def _read_mapping(path: AnyPath) -> dict[str, str]:
    from ivos_bench.jsonfile import read_json_object

    data = read_json_object(path)
    bad = [k for k, v in data.items() if not isinstance(v, str) or "/" in k]
    if bad:
        raise IvosError(f"not a flat name -> sequence id mapping (entry {bad[0]!r})", file=path)
    return {str(v): k for k, v in data.items()}


def results_layout(results_dir: str | AnyPath, sequence_ids: Iterable[str],
                   names: str = "auto", *, strict: bool = True) -> ResultsLayout:
    """How ``results_dir`` names the folders of ``sequence_ids`` (module docstring).

    ``names``: one of :data:`ivos_bench.vocab.RESULT_NAMES`. With ``auto`` and ``strict``,
    a folder holding none of the sequences' folders under either naming raises IvosError
    naming it and both forms. ``results_dir`` may be a folder in a store: give it
    listed (``StorePath.listed``) so that the checks here take no request each.
    """
    root = results_dir if isinstance(results_dir, (Path, StorePath)) else as_path(results_dir)
    if names not in RESULT_NAMES:
        raise IvosError(f"unknown results naming {names!r}; choose one of "
                        f"{', '.join(RESULT_NAMES)}")
    mapping_file = root / SEQUENCES_JSON
    if names != "nested" and mapping_file.is_file():
        return ResultsLayout(root, "davis", _read_mapping(mapping_file))
    if names != "auto":
        return ResultsLayout(root, names)
    ids = sorted(set(sequence_ids))
    nested = sum(root.joinpath(*s.split("/")).is_dir() for s in ids)
    flat = sum((root / davis_name(s)).is_dir() for s in ids)
    if flat > nested:
        return ResultsLayout(root, "davis")
    if nested == 0 and strict and ids:
        raise IvosError(f"no folder of the {len(ids)} scored sequence(s) here, neither nested "
                        f"({ids[0]}/<frame>.png) nor flat DAVIS ({davis_name(ids[0])}/<frame>"
                        ".png); is it the right results folder and index?", file=root)
    return ResultsLayout(root, "nested")


def read_prediction(path: AnyPath, data: bytes | None = None) -> NDArray[np.generic]:
    """A predicted label map, uint8 (H, W): palette indices of an indexed PNG or the grey
    values (``ivos_bench.masks.read_label_png``; ``data``: the file's bytes, already
    read); colour PNGs raise IvosError."""
    from ivos_bench.masks import read_label_png

    return read_label_png(path, data)


def fetch_files(paths: Sequence[StorePath]) -> dict[StorePath, bytes]:
    """The bytes of several files of one store, requested together (fsspec's ``cat`` of a
    list: concurrent requests on S3, GCS, Azure); InputUnreadable naming the first file
    that could not be read."""
    from ivos_bench.errors import InputUnreadable

    if not paths:
        return {}
    got = paths[0].fs.cat([p.path for p in paths], on_error="return")
    out: dict[StorePath, bytes] = {}
    for p in paths:
        data = got.get(p.path) if isinstance(got, dict) else None
        if isinstance(data, FileNotFoundError) or data is None:
            raise InputUnreadable("no such file", file=p)
        if isinstance(data, BaseException):
            raise InputUnreadable(f"cannot read: {data}", file=p)
        out[p] = bytes(data)
    return out
