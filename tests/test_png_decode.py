"""ivos_bench.png.fast_decode: the label maps Pillow reads, bit for bit, on every PNG it
takes (8-bit grey and palette, None/Sub/Up rows, split IDAT chunks), and None (Pillow's
turn) on everything else; the readers built on it keep Pillow's values and refusals."""

from __future__ import annotations

import io
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from PIL import Image

from ivos_bench.errors import IvosError
from ivos_bench.masks import read_label_png
from ivos_bench.png import decode_png, encode_grey_png, encode_label_png, fast_decode

shapes = st.tuples(st.integers(1, 30), st.integers(1, 30))


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    return a if pa <= pb and pa <= pc else (b if pb <= pc else c)


def _filtered(arr: np.ndarray, filters: list[int]) -> bytes:
    """The PNG scanlines of an 8-bit one-sample image, row y filtered with ``filters[y]``
    (0 None, 1 Sub, 2 Up, 3 Average, 4 Paeth; the PNG specification, written plainly)."""
    out = bytearray()
    h, w = arr.shape
    for y in range(h):
        out.append(filters[y])
        for x in range(w):
            a = int(arr[y, x - 1]) if x else 0
            b = int(arr[y - 1, x]) if y else 0
            c = int(arr[y - 1, x - 1]) if x and y else 0
            pred = (0, a, b, (a + b) // 2, _paeth(a, b, c))[filters[y]]
            out.append((int(arr[y, x]) - pred) % 256)
    return bytes(out)


def _png(arr: np.ndarray, colour: int, filters: list[int], pieces: int, depth: int = 8) -> bytes:
    """A PNG of ``arr`` (colour type 0 or 3; ``depth`` 8, or 1 for a 0/1 palette map, 8
    pixels per byte) with the given row filters and its zlib stream cut into ``pieces``
    IDAT chunks."""
    h, w = arr.shape
    samples = np.packbits(arr, axis=1) if depth == 1 else arr
    data = zlib.compress(_filtered(samples, filters), 6)
    step = max(1, -(-len(data) // pieces))
    idat = b"".join(_chunk(b"IDAT", data[i:i + step]) for i in range(0, len(data), step))
    entries = 2 if depth == 1 else 256
    plte = _chunk(b"PLTE", bytes(range(entries)) * 3) if colour == 3 else b""
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour,
                                                              0, 0, 0))
            + plte + idat + _chunk(b"IEND", b""))


def _pillow(data: bytes) -> np.ndarray:
    with Image.open(io.BytesIO(data)) as im:
        return np.asarray(im)


@settings(max_examples=80, deadline=None)
@given(st.data(), arrays(np.uint8, shapes), st.sampled_from([0, 3]), st.integers(1, 4))
def test_fast_decode_equals_pillow_on_any_filter(data: st.DataObject, arr: np.ndarray,
                                                 colour: int, pieces: int) -> None:
    filters = data.draw(st.lists(st.integers(0, 4), min_size=arr.shape[0],
                                 max_size=arr.shape[0]))
    png = _png(arr, colour, filters, pieces)
    ref = _pillow(png)
    np.testing.assert_array_equal(ref, arr)
    got = fast_decode(png)
    if max(filters) <= 2:  # None/Sub/Up rows: decoded here
        assert got is not None and got.dtype == np.uint8 and got.flags.writeable
        np.testing.assert_array_equal(got, ref)
    else:  # Average/Paeth rows are Pillow's
        assert got is None
    np.testing.assert_array_equal(decode_png(png), ref)


@settings(max_examples=60, deadline=None)
@given(st.data(), arrays(np.uint8, shapes, elements=st.integers(0, 1)), st.integers(1, 3))
def test_one_bit_palette_maps_equal_pillow(data: st.DataObject, arr: np.ndarray,
                                           pieces: int) -> None:
    """1-bit palette PNGs (the run outputs of one object) decode here to Pillow's indices,
    whatever the row filters; Average/Paeth rows are still left to Pillow."""
    filters = data.draw(st.lists(st.integers(0, 4), min_size=arr.shape[0],
                                 max_size=arr.shape[0]))
    png = _png(arr, 3, filters, pieces, depth=1)
    ref = _pillow(png)
    np.testing.assert_array_equal(ref, arr)
    got = fast_decode(png)
    if max(filters) <= 2:
        assert got is not None and got.dtype == np.uint8 and got.shape == arr.shape
        np.testing.assert_array_equal(got, ref)
    else:
        assert got is None
    np.testing.assert_array_equal(decode_png(png), ref)
    grey = _png(arr, 0, [0] * arr.shape[0], 1, depth=1)  # Pillow's mode "1": not ours
    assert fast_decode(grey) is None


@settings(max_examples=40, deadline=None)
@given(arrays(np.uint8, shapes), st.booleans())
def test_every_png_the_project_writes_takes_the_fast_path(arr: np.ndarray,
                                                          compact: bool) -> None:
    label = encode_label_png(arr, compact=compact)
    got = fast_decode(label)
    assert got is not None
    np.testing.assert_array_equal(got, _pillow(label))
    grey = encode_grey_png(arr, compact=compact)
    got = fast_decode(grey)
    if got is not None:  # Pillow's grey rows may use Paeth
        np.testing.assert_array_equal(got, _pillow(grey))


@pytest.mark.parametrize("mode", ["I;16", "1", "RGB", "LA"])
def test_other_modes_are_left_to_pillow(mode: str, tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    im = Image.fromarray(rng.integers(0, 255, (5, 7), dtype=np.uint8)).convert(mode)
    if mode == "I;16":
        im = Image.fromarray(rng.integers(0, 65535, (5, 7)).astype(np.uint16))
    buf = io.BytesIO()
    im.save(buf, format="PNG")
    assert fast_decode(buf.getvalue()) is None
    path = tmp_path / "m.png"
    path.write_bytes(buf.getvalue())
    if mode in ("1", "LA"):  # the readers still give Pillow's values
        expect = (np.asarray(im, dtype=bool).astype(np.uint8) * 255 if mode == "1"
                  else np.asarray(im.getchannel("L")))
        np.testing.assert_array_equal(read_label_png(path), expect)
    else:
        with pytest.raises(IvosError, match="palette or grayscale"):
            read_label_png(path)


def test_damaged_data_is_left_to_pillow() -> None:
    arr = np.arange(60, dtype=np.uint8).reshape(6, 10)
    good = _png(arr, 3, [0, 1, 2, 0, 1, 2], 2)
    idat = good.index(b"IDAT")
    bad_crc = good[:idat + 6] + bytes([good[idat + 6] ^ 1]) + good[idat + 7:]
    assert fast_decode(bad_crc) is None
    assert fast_decode(good[:-12]) is None  # no IEND
    assert fast_decode(b"not a png") is None
    interlaced = good[:28] + b"\x01" + good[29:]
    assert fast_decode(interlaced) is None


@pytest.mark.parametrize("inflater", ["zlib", "zlib_ng"])
@settings(max_examples=30, deadline=None)
@given(arrays(np.uint8, shapes), st.sampled_from([0, 3]))
def test_both_inflaters_give_the_same_label_maps(inflater: str, arr: np.ndarray,
                                                 colour: int) -> None:
    import zlib as stdlib_zlib

    chosen = (pytest.importorskip("zlib_ng.zlib_ng") if inflater == "zlib_ng"  # the "fast" extra
              else stdlib_zlib)
    png = _png(arr, colour, [y % 3 for y in range(arr.shape[0])], 2)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("ivos_bench.png.INFLATER", chosen)
        got = fast_decode(png)
        broken = fast_decode(_with_idat(png, b"\x78\x9c\xff\xff" + bytes(8)))
        # one byte short of the image's rows (a filter byte and a byte per pixel each)
        needed = arr.shape[0] * (1 + arr.shape[1])
        cut = fast_decode(_with_idat(png, stdlib_zlib.compress(bytes(needed - 1))))
    assert got is not None
    np.testing.assert_array_equal(got, arr)
    assert broken is None and cut is None


def _with_idat(png: bytes, stream: bytes) -> bytes:
    """``png`` with its IDAT chunks replaced by one holding ``stream`` (a valid CRC)."""
    first = png.index(b"IDAT") - 4
    return png[:first] + _chunk(b"IDAT", stream) + _chunk(b"IEND", b"")
