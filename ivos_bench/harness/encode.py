"""PNG codecs of run outputs: palette label maps (DAVIS results) and 8-bit grey maps.

The encoder writes the PNG chunks itself (filter 0 on every row, zlib level 1): the bytes
depend only on the array (not on the Pillow version), and zlib releases the GIL, so
encoding on a helper thread runs beside the segmenter. Decoding uses Pillow.
"""

from __future__ import annotations

import io
import struct
import zlib

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from ivos_bench.masks import davis_palette

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PLTE = bytes(davis_palette())


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def _png(values: NDArray[np.uint8], colour_type: int, palette: bytes | None) -> bytes:
    arr = np.ascontiguousarray(values, dtype=np.uint8)
    if arr.ndim != 2:
        raise ValueError(f"expected a 2-D array, got shape {arr.shape}")
    h, w = arr.shape
    rows = np.zeros((h, w + 1), np.uint8)  # a leading 0 per row: filter type "None"
    rows[:, 1:] = arr
    out = [_SIGNATURE, _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour_type, 0, 0, 0))]
    if palette is not None:
        out.append(_chunk(b"PLTE", palette))
    out.append(_chunk(b"IDAT", zlib.compress(rows.tobytes(), 1)))
    out.append(_chunk(b"IEND", b""))
    return b"".join(out)


def encode_label_png(labels: NDArray[np.uint8]) -> bytes:
    """An indexed PNG with the DAVIS palette of a uint8 (H, W) label map (value = object id)."""
    return _png(labels, 3, _PLTE)


def encode_grey_png(values: NDArray[np.uint8]) -> bytes:
    """An 8-bit greyscale PNG of a uint8 (H, W) array (probabilities, pseudo-labels)."""
    return _png(values, 0, None)


def decode_png(data: bytes | str) -> NDArray[np.uint8]:
    """The raw values of a grey or palette PNG (palette indices, not colours)."""
    source = io.BytesIO(data) if isinstance(data, bytes) else data
    with Image.open(source) as image:
        if image.mode not in ("L", "P"):
            raise ValueError(f"expected a grey or palette PNG, got mode {image.mode}")
        return np.asarray(image, dtype=np.uint8).copy()
