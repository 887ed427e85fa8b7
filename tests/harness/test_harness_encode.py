"""The run's PNG writer: what Pillow (and so every reader) reads back."""

from __future__ import annotations

import io

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from PIL import Image

from ivos_bench.harness.encode import decode_png, encode_grey_png, encode_label_png
from ivos_bench.masks import davis_palette, read_label_png

shapes = st.tuples(st.integers(1, 40), st.integers(1, 40))


@settings(max_examples=60)
@given(arrays(np.uint8, shapes))
def test_label_png_round_trips_as_an_indexed_davis_png(labels: np.ndarray) -> None:
    data = encode_label_png(labels)
    with Image.open(io.BytesIO(data)) as im:
        assert im.mode == "P" and im.size == (labels.shape[1], labels.shape[0])
        assert im.getpalette()[:768] == davis_palette()
        np.testing.assert_array_equal(np.asarray(im), labels)
    np.testing.assert_array_equal(decode_png(data), labels)
    assert encode_label_png(labels.copy()) == data  # same array, same bytes


@settings(max_examples=60)
@given(arrays(np.uint8, shapes))
def test_grey_png_round_trips(values: np.ndarray) -> None:
    data = encode_grey_png(values)
    with Image.open(io.BytesIO(data)) as im:
        assert im.mode == "L"
        np.testing.assert_array_equal(np.asarray(im), values)


def test_project_reader_reads_it(tmp_path) -> None:  # type: ignore[no-untyped-def]
    labels = np.zeros((6, 9), np.uint8)
    labels[1:3, 2:7] = 2
    (tmp_path / "a.png").write_bytes(encode_label_png(labels))
    np.testing.assert_array_equal(read_label_png(tmp_path / "a.png"), labels)
