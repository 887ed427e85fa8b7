"""The per-sequence lookups of ``Index`` (ivos_bench.index.lookup) give exactly what the
straightforward path (boolean filters over whole tables per call: index_reference.py)
gives: on every frame of the layout builders' indexes and of a tiny synthetic raw world,
for ``mask``, ``instance_mask``, ``image``, frame look-ups by index and by name, the
per-sequence table getters and the errors; and after pickling the index."""

from __future__ import annotations

import pickle
import re
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from index_reference import (
    reference_frame,
    reference_image,
    reference_instance_mask,
    reference_mask,
    reference_rows,
)

from ivos_bench.errors import IvosError
from ivos_bench.index.api import Index, open_index
from ivos_bench.index.build import build_index


@pytest.fixture(scope="module")
def synth_index(tmp_path_factory: pytest.TempPathFactory) -> Index:
    from ivos_bench.synth import generate

    d = tmp_path_factory.mktemp("synth-raw")
    generate(d / "world", "tiny", 0, "raw", progress=False)
    build_index(d / "world", d / "idx")
    return open_index(d / "idx")


def _outcome(fn: Any, *args: Any) -> Any:
    """The result of ``fn(*args)``, or ("error", type, message) when it raises."""
    try:
        return fn(*args)
    except IvosError as exc:
        return ("error", type(exc).__name__, str(exc))


def _same(a: Any, b: Any) -> None:
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray)
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


def _check_every_frame(idx: Index, images: int = 3) -> int:
    frames = idx.table("frames")
    objects = idx.table("objects")
    checked = 0
    for seq in idx.sequence_ids():
        named = objects.loc[objects["sequence_id"] == seq, "instance"]
        instances = [*sorted({str(i) for i in named if i is not None}), "no-such-instance"]
        sub = frames[frames["sequence_id"] == seq]
        for n, (fi, name) in enumerate(zip(sub["frame_index"], sub["name"], strict=True)):
            keys: list[Any] = [int(fi), str(name), np.int64(fi)]
            for key in keys:  # the row the fast look-up finds (what image/mask read)
                fast = frames.iloc[idx._frame_position(seq, key)].to_dict()
                assert fast == reference_frame(idx, seq, key), (seq, key)
            _same(_outcome(idx.mask, seq, int(fi)), _outcome(reference_mask, idx, seq, int(fi)))
            _same(_outcome(idx.mask, seq, str(name)), _outcome(reference_mask, idx, seq, str(name)))
            for inst in instances:
                _same(_outcome(idx.instance_mask, seq, int(fi), inst),
                      _outcome(reference_instance_mask, idx, seq, int(fi), inst))
            if n < images:
                _same(idx.image(seq, int(fi)), reference_image(idx, seq, int(fi)))
            checked += 1
        # unknown frames, by index and by name
        for bad in (len(sub) + 5, -1, "nope"):
            for fn, ref_fn in ((idx.mask, reference_mask), (idx.image, reference_image)):
                got = _outcome(fn, seq, bad)
                assert got[0] == "error"
                assert got == _outcome(ref_fn, idx, seq, bad)
        for name in ("frames", "objects", "regions", "masks", "trajectories", "sequences"):
            pd.testing.assert_frame_equal(getattr(idx, name)(sequence=seq),
                                          reference_rows(idx, name, seq))
    assert _outcome(idx.mask, "no/such/sequence", 0) == _outcome(
        reference_mask, idx, "no/such/sequence", 0)
    assert _outcome(idx.image, "no/such/sequence", "000000")[0] == "error"
    return checked


@pytest.mark.parametrize("fixture", ["raw_index", "release_index", "davis_index", "synth_index"])
def test_fast_path_equals_filtering_on_every_frame(fixture: str,
                                                   request: pytest.FixtureRequest) -> None:
    idx: Index = request.getfixturevalue(fixture)
    assert _check_every_frame(idx) == len(idx.table("frames"))


def test_several_sequence_getters_equal_filtering(synth_index: Index) -> None:
    ids = synth_index.sequence_ids()
    pick = [ids[3], ids[0], "no/such", ids[3]]
    for name in ("frames", "objects", "regions", "trajectories", "sequences"):
        df = synth_index.table(name)
        want = df[df["sequence_id"].isin(set(ids) & set(pick))].reset_index(drop=True)
        pd.testing.assert_frame_equal(getattr(synth_index, name)(sequence=pick), want)
        assert len(getattr(synth_index, name)(sequence="no/such")) == 0
    # a prefix and any other key still take the general path, with the same rows
    prefix = ids[0].rsplit("/", 1)[0] + "/"
    assert set(synth_index.frames(sequence=prefix)["sequence_id"]) == {
        i for i in ids if i.startswith(prefix)}


def test_pickled_index_rebuilds_its_lookups(synth_index: Index, tmp_path: Path) -> None:
    seq = synth_index.sequence_ids()[0]
    fi = int(synth_index.frames(sequence=seq).query("annotated")["frame_index"].iloc[0])
    before = synth_index.mask(seq, fi)  # lookups built
    blob = pickle.dumps(synth_index)
    clone = pickle.loads(blob)
    assert clone._fast == {}  # derived lookups are not pickled
    np.testing.assert_array_equal(clone.mask(seq, fi), before)
    assert _check_every_frame(clone, images=1) == len(clone.table("frames"))


def test_int_frames_read_the_cached_local_paths_with_the_same_errors(
        tmp_path: Path) -> None:
    """An int frame of a local dataset reads its files through the per-sequence path
    strings (no Path per call); a missing or broken file gives the error, naming the same
    path, that the general path (a frame name) gives."""
    import sys

    sys.path.insert(0, str(Path(__file__).parents[1] / "layouts"))
    from ivos_layout_builders import make_davis

    from ivos_bench.errors import InputUnreadable

    build_index(make_davis(tmp_path / "ds"), tmp_path / "idx")
    idx = open_index(tmp_path / "idx")
    seq = idx.sequence_ids()[0]
    frames = idx.frames(sequence=seq)
    fi, name, file = (int(frames["frame_index"].iloc[0]), str(frames["name"].iloc[0]),
                      str(frames["file"].iloc[0]))
    _same(idx.mask(seq, fi), idx.mask(seq, name))
    _same(idx.image(seq, fi), idx.image(seq, name))
    local = idx._fast[("files", seq)]
    assert local.images[fi] == str(idx.root / file)
    full, mask_file, _, h, w = local.masks[fi]
    assert full == str(idx.root / mask_file) and (h, w) == idx.mask(seq, fi).shape
    Path(full).write_bytes(b"not a png")
    Path(local.images[fi]).unlink()
    for fn in (idx.mask, idx.image):
        with pytest.raises(InputUnreadable) as by_index:
            fn(seq, fi)
        with pytest.raises(InputUnreadable) as by_name:
            fn(seq, name)
        # (Pillow's message names its buffer object by its address)
        assert (re.sub("0x[0-9a-f]+", "", str(by_index.value))
                == re.sub("0x[0-9a-f]+", "", str(by_name.value)))
        assert str(by_index.value).startswith(str(Path(full) if fn == idx.mask
                                                  else idx.root / file))
    Path(full).unlink()
    with pytest.raises(InputUnreadable) as missing:
        idx.mask(seq, fi)
    assert "cannot read the mask" in str(missing.value)
    with pytest.raises(InputUnreadable) as missing_named:
        idx.mask(seq, name)
    assert str(missing.value) == str(missing_named.value)


def test_a_frame_without_a_file_or_size_fails_alone_as_before(tmp_path: Path) -> None:
    """A row the per-sequence paths cannot hold (no file, no size) is left to the general
    path, which raises what it raised; the sequence's other frames still read."""
    import sys

    sys.path.insert(0, str(Path(__file__).parents[1] / "layouts"))
    from ivos_layout_builders import make_davis

    build_index(make_davis(tmp_path / "ds"), tmp_path / "idx")
    for broken in ("file", "height"):
        idx = open_index(tmp_path / "idx")
        frames = idx.table("frames")
        seq = str(frames["sequence_id"].iloc[0])
        mine = frames.index[(frames["sequence_id"] == seq) & frames["annotated"]]
        bad, good = int(mine[0]), int(mine[1])
        frames.loc[bad, broken] = None
        names = frames["name"]
        fi_bad, fi_good = int(frames["frame_index"][bad]), int(frames["frame_index"][good])
        for fn in (idx.mask, idx.image):
            _same(fn(seq, fi_good), fn(seq, str(names[good])))
            errors: list[tuple[str, str] | None] = []
            for key in (fi_bad, str(names[bad])):
                try:
                    fn(seq, key)
                    errors.append(None)
                except Exception as exc:  # what the general path raises for this row
                    errors.append((type(exc).__name__, str(exc)))
            assert errors[0] == errors[1], (broken, fn)
