"""PNG codecs of run outputs: palette label maps (DAVIS results) and 8-bit grey maps.

Encoding is deterministic (same array -> same bytes) and uses zlib level 1: run outputs
are written once per frame, so speed matters more than the last bytes of size.
"""

from __future__ import annotations

import io

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from ivos_bench.masks import davis_palette

_PALETTE = davis_palette()


def encode_label_png(labels: NDArray[np.uint8]) -> bytes:
    """An indexed palette PNG of a uint8 (H, W) label map (value = object id)."""
    image = Image.fromarray(np.ascontiguousarray(labels, dtype=np.uint8))
    image.putpalette(_PALETTE)
    buf = io.BytesIO()
    image.save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def encode_grey_png(values: NDArray[np.uint8]) -> bytes:
    """An 8-bit greyscale PNG of a uint8 (H, W) array (probabilities, pseudo-labels)."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(values, dtype=np.uint8)).save(
        buf, format="PNG", compress_level=1)
    return buf.getvalue()


def decode_png(data: bytes | str) -> NDArray[np.uint8]:
    """The raw values of a grey or palette PNG (palette indices, not colours)."""
    source = io.BytesIO(data) if isinstance(data, bytes) else data
    with Image.open(source) as image:
        if image.mode not in ("L", "P"):
            raise ValueError(f"expected a grey or palette PNG, got mode {image.mode}")
        return np.asarray(image, dtype=np.uint8).copy()
