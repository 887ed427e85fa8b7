from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from ivos_layout_builders import make_davis, make_raw, make_release
from PIL import Image

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.layouts import detect_layout, load_layout
from ivos_bench.layouts.base import category_of, natural_key
from ivos_bench.layouts.release import semantic_id_map


def test_detection(tmp_path: Path) -> None:
    assert detect_layout(make_raw(tmp_path / "r")) == "raw"
    assert detect_layout(make_release(tmp_path / "rel")) == "release"
    assert detect_layout(make_davis(tmp_path / "d")) == "davis"
    (tmp_path / "x").mkdir()
    with pytest.raises(InputUnreadable, match="unknown layout"):
        detect_layout(tmp_path / "x")
    with pytest.raises(InputUnreadable, match="no such folder"):
        detect_layout(tmp_path / "missing")


def test_release_sequences_and_masks(tmp_path: Path) -> None:
    data = load_layout(make_release(tmp_path / "rel"))
    by_id = {s.sequence_id: s for s in data.sequences}
    assert sorted(by_id) == sorted([f"{f}/{i}" for f in ("Translation", "Scale", "Rotation")
                                    for i in ("bottle1", "bottle2", "mug1")]
                                   + ["Tasks/group1/pour"])
    s = by_id["Rotation/bottle2"]
    assert (s.setting, s.transformation, s.category, s.instance) == (
        "teaching", "rotation", "bottle", "bottle2")
    assert sorted(s.mask_files) == [0, 2, 3] and s.mask_kind == "binary"
    t = by_id["Tasks/group1/pour"]
    assert (t.setting, t.task, t.group, t.mask_kind) == ("task", "pour", "group1", "semantic")
    assert data.semantic_ids[3] == ("bottle", "bottle1")
    assert data.semantic_ids[4] == ("bottle", "bottle2")
    assert data.semantic_ids[5] == ("bottle", None)
    assert data.semantic_ids[12] == ("mug", "mug1")
    assert data.semantic_ids[7] == ("bowl", None)


def test_semantic_ids_use_natural_order() -> None:
    m = semantic_id_map(["bottle10", "bottle2", "mug1"])
    assert m[3] == ("bottle", "bottle2") and m[4] == ("bottle", "bottle10")
    assert category_of("bottle10") == "bottle"
    assert sorted(["a10", "a9"], key=natural_key) == ["a9", "a10"]


def test_release_masks_folder_without_images(tmp_path: Path) -> None:
    root = make_release(tmp_path / "rel")
    shutil.copytree(root / "Scale/Masks/mug1", root / "Scale/Masks/mug9")
    with pytest.raises(IvosError, match="masks without frames") as err:
        load_layout(root)
    assert "mug9" in str(err.value)


def test_davis_imagesets_and_resolution(tmp_path: Path) -> None:
    root = make_davis(tmp_path / "d")
    (root / "ImageSets/2017/val.txt").write_text("dogs\nghost\n")
    data = load_layout(root)
    by_id = {s.sequence_id: s for s in data.sequences}
    assert by_id["bear"].imagesets == ["2016/train", "2017/train"]
    assert by_id["cows"].extra["split"] == "val"
    assert any("ghost" in w for w in data.warnings)
    assert by_id["dogs"].fps == 24.0 and by_id["dogs"].mask_kind == "palette"
    (root / "JPEGImages/1080p").mkdir()
    assert load_layout(root).sequences[0].frames[0].parent.parent.name == "480p"


def test_davis_2016_grayscale_masks_are_one_object(tmp_path: Path) -> None:
    from ivos_bench.index.api import open_index
    from ivos_bench.index.build import build_index

    root = make_davis(tmp_path / "d")
    for p in (root / "Annotations/480p/cows").iterdir():
        lab = np.asarray(Image.open(p))
        Image.fromarray(np.where(lab > 0, 255, 0).astype(np.uint8), mode="L").save(p)
    build_index(root, tmp_path / "idx")
    idx = open_index(tmp_path / "idx")
    objs = idx.objects(sequence="cows")
    assert list(objs.object_id) == [1] and list(objs.source_value) == [255]
    assert set(np.unique(idx.mask("cows", 0))) == {0, 1}
    assert set(idx.masks(sequence="cows").kind) == {"binary"}


def test_every_layout_name_has_a_detector_and_a_loader() -> None:
    from ivos_bench.layouts import LAYOUT_MODULES
    from ivos_bench.vocab import LAYOUTS

    assert tuple(LAYOUT_MODULES) == LAYOUTS
