"""Mask codecs: label PNGs (DAVIS palette), binary PNGs and COCO RLE.

One module for every mask encoding the project reads or writes. Label maps are uint8
(H, W): 0 background, 1..N object ids, 255 void. Written PNGs are deterministic (same
array -> same bytes: the compact encoding of :mod:`ivos_bench.png`) and written atomically.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from ivos_bench.atomic import write_bytes
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.png import davis_palette as davis_palette  # part of this module's API
from ivos_bench.png import encode_grey_png, encode_label_png, fast_decode
from ivos_bench.storage import AnyPath, as_path


def read_label_png(path: str | AnyPath, data: bytes | None = None) -> np.ndarray:
    """uint8 (H, W) from a PNG: palette ("P") PNGs give their indices, grayscale ("L",
    e.g. 0/255 masks) their values, 1-bit PNGs 0/255. RGB(A) or 16-bit images raise
    IvosError: colours are not labels. Unreadable files raise InputUnreadable. 8-bit PNGs
    are decoded by :func:`ivos_bench.png.fast_decode` (the same values as Pillow's).
    ``path``: a local path or a file in a store (a URI or StorePath: one read); ``data``:
    its bytes when the caller has read them already (then ``path`` names it in errors)."""
    path = as_path(path)
    try:
        if data is None:
            data = path.read_bytes()
        fast = fast_decode(data)  # 8-bit grey/palette: no Pillow
        if fast is not None:
            return fast
        with Image.open(path if isinstance(path, Path) else io.BytesIO(data)) as im:
            im.load()
            mode = im.mode
            if mode in ("P", "L"):
                arr = np.array(im, dtype=np.uint8)
            elif mode == "1":
                arr = np.array(im, dtype=bool).astype(np.uint8) * 255
            elif mode == "LA":
                arr = np.array(im.getchannel("L"), dtype=np.uint8)
            else:
                raise IvosError(f"a label PNG must be palette or grayscale, not {mode} "
                                "(colour images are not label maps)", file=path)
    except FileNotFoundError:
        raise InputUnreadable("no such file", file=path) from None
    except IvosError:
        raise
    except (OSError, ValueError, SyntaxError) as exc:
        raise InputUnreadable(f"cannot read image: {exc}", file=path) from None
    return arr


def _as_2d(arr: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(arr)
    if a.ndim != 2:
        raise IvosError(f"{what} must be 2-D (H, W), got shape {a.shape}")
    return a


def encode_palette_png(label_map: np.ndarray) -> bytes:
    """PNG bytes of a uint8 label map as an indexed PNG with the DAVIS palette."""
    a = _as_2d(label_map, "label map")
    if a.dtype != np.uint8:
        if a.size and (a.min() < 0 or a.max() > 255):
            raise IvosError("label map values must lie in 0..255")
        a = a.astype(np.uint8)
    return encode_label_png(a, compact=True)


def write_palette_png(path: str | Path, label_map: np.ndarray) -> None:
    """Write a uint8 (H, W) label map as an indexed DAVIS-palette PNG (atomic, same array
    -> same bytes)."""
    write_bytes(path, encode_palette_png(label_map))


def write_binary_png(path: str | Path, mask: np.ndarray) -> None:
    """Write a boolean (or 0/non-zero) mask as a grayscale 0/255 PNG (atomic, deterministic)."""
    a = _as_2d(mask, "mask")
    data = np.where(a.astype(bool), np.uint8(255), np.uint8(0))
    write_bytes(path, encode_grey_png(data, compact=True))


def rle_encode(mask: np.ndarray) -> dict[str, Any]:
    """COCO RLE of a boolean (H, W) mask: ``{"size": [H, W], "counts": str}`` (the
    compressed string form pycocotools writes; column-major runs starting with 0s)."""
    from pycocotools import mask as cocomask

    a = _as_2d(mask, "mask").astype(bool)
    rle = cocomask.encode(np.asfortranarray(a.astype(np.uint8)))
    counts = rle["counts"]
    return {"size": [int(a.shape[0]), int(a.shape[1])],
            "counts": counts.decode("ascii") if isinstance(counts, bytes) else counts}


def rle_decode(rle: dict[str, Any], h: int, w: int) -> np.ndarray:
    """bool (h, w) mask from a COCO RLE (compressed string or uncompressed list counts).
    Raises IvosError when the RLE is malformed or its size is not (h, w)."""
    from pycocotools import mask as cocomask

    if not isinstance(rle, dict) or "counts" not in rle:
        raise IvosError("an RLE must be an object with 'counts'")
    size = rle.get("size", [h, w])
    if list(size) != [h, w]:
        raise IvosError(f"RLE size {list(size)} does not match {h}x{w}")
    counts = rle["counts"]
    if isinstance(counts, list):
        runs = np.asarray(counts, dtype=np.int64)
        if runs.size and (runs.min() < 0 or runs.sum() != h * w):
            raise IvosError(f"RLE runs sum to {int(runs.sum())}, expected {h * w}")
        values = np.zeros(len(runs), dtype=bool)
        values[1::2] = True
        flat = np.repeat(values, runs)
        return flat.reshape((w, h)).T.copy() if flat.size else np.zeros((h, w), dtype=bool)
    if isinstance(counts, str):
        counts = counts.encode("ascii")
    if not isinstance(counts, bytes):
        raise IvosError("RLE counts must be a string or a list of run lengths")
    try:
        with warnings.catch_warnings():  # pycocotools' numpy-2 copy= deprecation noise
            warnings.simplefilter("ignore", DeprecationWarning)
            out = cocomask.decode({"size": [h, w], "counts": counts})
    except Exception as exc:  # pycocotools raises bare exceptions on garbage
        raise IvosError(f"malformed RLE counts: {exc}") from None
    return np.asarray(out, dtype=bool)


def read_region_values(path: str | AnyPath) -> np.ndarray:
    """int64 (H, W) region codes of a ground-truth image with one grey value or colour per
    region (FBMS ``GroundTruth/*.pgm|*.ppm``, any image Pillow reads): a greyscale image
    gives its values (8 or 16 bit), a colour image ``red * 65536 + green * 256 + blue``
    (the code FBMS's ``Def.dat`` names regions by). Unreadable files raise InputUnreadable,
    other modes (palette, alpha) IvosError."""
    path = as_path(path)
    try:
        with Image.open(path if isinstance(path, Path) else path.open("rb")) as im:
            im.load()
            mode = im.mode
            if mode in ("L", "I", "I;16", "I;16B", "I;16L"):
                return np.asarray(im).astype(np.int64)
            if mode == "1":
                return np.asarray(im, dtype=bool).astype(np.int64) * 255
            if mode != "RGB":
                raise IvosError(f"ground truth must be a greyscale (PGM) or RGB (PPM) image, "
                                f"not mode {mode}", file=path)
            rgb = np.asarray(im).astype(np.int64)
    except FileNotFoundError:
        raise InputUnreadable("no such file", file=path) from None
    except IvosError:
        raise
    except (OSError, ValueError, SyntaxError) as exc:
        raise InputUnreadable(f"cannot read image: {exc}", file=path) from None
    return (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]


def encode_netpbm(image: np.ndarray) -> bytes:
    """Binary Netpbm bytes of a uint8 image: (H, W) -> PGM (``P5``), (H, W, 3) -> PPM
    (``P6``), maxval 255; same array -> same bytes."""
    a = np.asarray(image)
    if a.dtype != np.uint8 or not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] == 3)):
        raise IvosError(f"a PGM/PPM image must be uint8 (H, W) or (H, W, 3), got {a.dtype} "
                        f"{a.shape}")
    magic = b"P5" if a.ndim == 2 else b"P6"
    header = magic + f"\n{a.shape[1]} {a.shape[0]}\n255\n".encode("ascii")
    return header + np.ascontiguousarray(a).tobytes()


def region_colour(code: int) -> tuple[int, int, int]:
    """(red, green, blue) of a colour region code (``red * 65536 + green * 256 + blue``)."""
    if not 0 <= code <= 0xFFFFFF:
        raise IvosError(f"colour code {code} is outside 0..16777215")
    return (code >> 16) & 255, (code >> 8) & 255, code & 255
