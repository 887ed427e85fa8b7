"""Mask codecs: palette/binary PNGs and COCO RLE round-trip exactly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from PIL import Image

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.masks import (
    davis_palette,
    read_label_png,
    rle_decode,
    rle_encode,
    write_binary_png,
    write_palette_png,
)


def test_palette_png_keeps_indices_and_uses_davis_colours(tmp_path):
    lab = np.zeros((5, 7), np.uint8)
    lab[1:3, 2:5] = 1
    lab[4, :] = 2
    lab[0, 6] = 255
    write_palette_png(tmp_path / "a.png", lab)
    with Image.open(tmp_path / "a.png") as im:
        assert im.mode == "P"
        pal = im.getpalette()
        assert pal is not None and pal[3:6] == [128, 0, 0] and pal[6:9] == [0, 128, 0]
        assert pal[765:768] == [224, 224, 192]
    np.testing.assert_array_equal(read_label_png(tmp_path / "a.png"), lab)
    write_palette_png(tmp_path / "b.png", lab.copy())
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_binary_png_is_0_255_and_reads_back_as_values(tmp_path):
    m = np.zeros((4, 6), bool)
    m[1:3, 1:4] = True
    write_binary_png(tmp_path / "m.png", m)
    got = read_label_png(tmp_path / "m.png")
    assert got.dtype == np.uint8 and set(np.unique(got)) == {0, 255}
    np.testing.assert_array_equal(got == 255, m)


def test_rgb_png_is_refused_and_garbage_is_unreadable(tmp_path):
    Image.new("RGB", (3, 3)).save(tmp_path / "rgb.png")
    with pytest.raises(IvosError, match=r"rgb\.png.*not RGB"):
        read_label_png(tmp_path / "rgb.png")
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(InputUnreadable, match=r"bad\.png"):
        read_label_png(tmp_path / "bad.png")
    with pytest.raises(InputUnreadable):
        read_label_png(tmp_path / "missing.png")


def test_davis_palette_has_256_entries():
    pal = davis_palette()
    assert len(pal) == 768 and pal[:3] == [0, 0, 0]


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_rle_round_trip(mask):
    rle = rle_encode(mask)
    assert rle["size"] == list(mask.shape) and isinstance(rle["counts"], str)
    np.testing.assert_array_equal(rle_decode(rle, *mask.shape), mask)


@settings(max_examples=40, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 9), st.integers(1, 9))))
def test_uncompressed_rle_counts_decode(mask):
    flat = mask.T.reshape(-1)  # column-major, runs start with background
    runs, cur, n = [], False, 0
    for v in flat:
        if v != cur:
            runs.append(n)
            cur, n = v, 0
        n += 1
    runs.append(n)
    np.testing.assert_array_equal(rle_decode({"size": list(mask.shape), "counts": runs},
                                             *mask.shape), mask)


def test_rle_size_mismatch_is_an_error():
    rle = rle_encode(np.ones((3, 4), bool))
    with pytest.raises(IvosError, match="does not match"):
        rle_decode(rle, 4, 3)
