"""The raw layout takes any VIA version/format as its annotation file (detected by content)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from ivos_layout_builders import make_raw

from ivos_bench.annotations import read_via, write_via
from ivos_bench.index.api import open_index
from ivos_bench.index.build import build_index

SEQ = "tasks/pouring/robot/s01"


@pytest.mark.parametrize(("version", "fmt"), [(1, "json"), (2, "csv"), (3, "json"), (3, "csv")])
def test_every_via_version_gives_the_same_index_masks(tmp_path: Path, version: int,
                                                      fmt: str) -> None:
    root = make_raw(tmp_path / "ds")
    build_index(root, tmp_path / "ref")
    ref = open_index(tmp_path / "ref")
    folder = root / SEQ
    project = read_via(folder / "annotations.json", fps=10.0)
    name = f"annotations.{fmt}"
    (folder / "annotations.json").unlink()
    write_via(project, folder / name, version=version, fmt=fmt, fps=10.0)
    meta = json.loads((folder / "session.json").read_text())
    meta["annotation"] = name
    (folder / "session.json").write_text(json.dumps(meta))
    build_index(root, tmp_path / "idx")
    idx = open_index(tmp_path / "idx")
    assert list(idx.frames(sequence=SEQ).annotated) == list(ref.frames(sequence=SEQ).annotated)
    assert idx.objects(sequence=SEQ)[["object_id", "instance", "role"]].equals(
        ref.objects(sequence=SEQ)[["object_id", "instance", "role"]])
    for fi in (0, 3, 5):
        np.testing.assert_array_equal(idx.mask(SEQ, fi), ref.mask(SEQ, fi))
