"""Boundary maps and their disk matches on bit-packed masks (64 pixels per machine word).

The masks of a frame's objects (for each, prediction and ground truth cropped to the
object's box) are packed side by side into one ``uint64`` array of shape (words, rows):
in a mask's block, word ``j`` of row ``y`` holds 64 consecutive columns, bit ``i`` = column
``64 j + i``; shorter crops are padded with zero rows. Each block has ``pad`` zero words on
either side, more than ``r`` bits, so a shift never carries a pixel from one mask into
another and no bit within ``r`` of a pixel is lost: the horizontal runs of the disk are then
exact by doubling (a run of half-width a + b is a run of a shifted by -b, 0 and +b, for
b <= 2a + 1), and the disk is the or of the runs shifted by each row offset. Every step is
a whole-array shift/or/xor, and a pixel count is a popcount.

Boundary rule (``seg2bmap``): the crop is extended by a copy of its last row and its last
column, and a pixel is boundary where it differs from its right, lower or lower-right
neighbour in the extended crop. A copied neighbour never differs, so the last row compares
with the right neighbour only, the last column with the lower one only, and the
bottom-right pixel is never boundary, as the DAVIS rule at the image border; inside the
image the crop's last row and column are zero margin (the box is grown), whose true
neighbours are zero too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

_WORD = 64
_U64 = np.dtype("<u8")
_POPCOUNT8 = np.array([bin(i).count("1") for i in range(256)], np.uint8)


def _word_popcounts(a: NDArray[np.uint64]) -> NDArray[np.uint8]:
    """Set bits of each row of words: (words, rows) -> (words, rows * 8 or rows) counts
    whose sum over axis 1 is the count of each word row."""
    if hasattr(np, "bitwise_count"):  # numpy >= 2.0
        return np.bitwise_count(a)
    return _POPCOUNT8[np.ascontiguousarray(a).view(np.uint8)]


@lru_cache(maxsize=16)
def disk_half_widths(radius: int) -> tuple[int, ...]:
    """Half-width of the skimage ``disk(radius)`` in each row offset 0..radius:
    ``isqrt(r^2 - dy^2)`` (dx^2 + dy^2 <= r^2)."""
    return tuple(math.isqrt(radius * radius - dy * dy) for dy in range(radius + 1))


def _pack(crops: Sequence[tuple[NDArray[np.bool_], NDArray[np.bool_]]], radius: int
          ) -> tuple[NDArray[np.uint64], NDArray[np.uint64], NDArray[np.intp], list[int]]:
    """Pack (prediction, ground truth) crop pairs side by side, each crop extended by a copy
    of its last row and column, rows padded with zeros to the tallest crop.

    Returns (packed (words, rows + 1), mask of the bits that are crop columns (words,),
    first word of each mask's block (2 per pair, prediction first; then the end of the
    last), crop heights). A block is ``pad`` zero words, then the mask's words; ``pad`` more
    zero words close the array, so zero pads lie on either side of every mask.
    """
    pad = radius // _WORD + 1
    heights = [m.shape[0] for pair in crops for m in pair]
    widths = [m.shape[1] for pair in crops for m in pair]
    sizes = [pad + (w + _WORD) // _WORD for w in widths]  # the pad, w + 1 columns
    starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
    total = int(starts[-1]) + pad
    buf = np.zeros((max(heights) + 1, total * 8), np.uint8)
    valid = np.zeros(total, _U64)
    for m, h, w, at in zip((m for pair in crops for m in pair), heights, widths, starts[:-1],
                           strict=True):
        byte = (int(at) + pad) * 8
        buf[:h, byte:byte + (w + 7) // 8] = np.packbits(m, axis=1, bitorder="little")
        last_byte, last_bit = divmod(w, 8)
        buf[:h, byte + last_byte] |= m[:, w - 1].view(np.uint8) << np.uint8(last_bit)
        buf[h, byte:byte + last_byte + 1] = buf[h - 1, byte:byte + last_byte + 1]
        full, rest = divmod(w, _WORD)
        word = int(at) + pad
        valid[word:word + full] = np.uint64(2**_WORD - 1)
        if rest:
            valid[word + full] = np.uint64((1 << rest) - 1)
    return np.ascontiguousarray(buf.view(_U64).T), valid, starts, heights


def boundary(packed: NDArray[np.uint64], valid: NDArray[np.uint64]) -> NDArray[np.uint64]:
    """Packed DAVIS boundary maps (words, rows) of packed extended crops (words, rows + 1)."""
    right = packed >> np.uint64(1)
    right[:-1] |= packed[1:] << np.uint64(_WORD - 1)
    top = packed[:, :-1]
    b = top ^ right[:, :-1]
    b |= top ^ packed[:, 1:]
    b |= top ^ right[:, 1:]
    b &= valid[:, None]
    return b


def _widen(a: NDArray[np.uint64], s: int) -> NDArray[np.uint64]:
    """``a`` or-ed with itself shifted by -s and +s columns (0 < s < 64)."""
    out = a | (a << np.uint64(s))
    out[1:] |= a[:-1] >> np.uint64(_WORD - s)
    out |= a >> np.uint64(s)
    out[:-1] |= a[1:] << np.uint64(_WORD - s)
    return out


def dilate(b: NDArray[np.uint64], radius: int) -> NDArray[np.uint64]:
    """Packed maps dilated by the skimage ``disk(radius)`` (exact: the pads hold the
    reach; rows beyond the crop are never needed)."""
    widths = disk_half_widths(radius)
    rows: dict[int, NDArray[np.uint64]] = {0: b}
    cur, reach = b, 0
    for need in sorted(set(widths)):
        while reach < need:
            step = min(2 * reach + 1, need - reach, _WORD - 1)
            cur = _widen(cur, step)
            reach += step
        rows[need] = cur
    out = rows[widths[0]].copy()
    for dy in range(1, min(radius, b.shape[1] - 1) + 1):
        r = rows[widths[dy]]
        out[:, dy:] |= r[:, :-dy]
        out[:, :-dy] |= r[:, dy:]
    return out


def boundary_counts(crops: Sequence[tuple[NDArray[np.bool_], NDArray[np.bool_]]],
                    radius: int) -> list[tuple[int, int, int, int]]:
    """For each (prediction, ground truth) pair of boolean crops of one shape: (prediction
    boundary pixels, ground-truth boundary pixels, prediction boundary pixels within the
    disk of a ground-truth one, ground-truth ones within that of a prediction one).

    All pairs are packed into one array, so the work is a fixed number of whole-array
    operations however many objects a frame has.
    """
    if not crops:
        return []
    packed, valid, starts, heights = _pack(crops, radius)
    b = boundary(packed, valid)
    for at, stop, h in zip(starts[:-1], starts[1:], heights, strict=True):
        b[at:stop, h:] = 0  # the extension row and the zero rows below a shorter crop
    ends = starts[:-1]
    counts = _block_popcounts(b, ends)
    if ((counts[0::2] > 0) & (counts[1::2] > 0)).any():  # some pair needs the disk
        d = dilate(b, radius)
        # each block against the dilation of its partner: prediction <-> ground truth
        partner = np.concatenate([*(np.arange(starts[i ^ 1], starts[(i ^ 1) + 1])
                                    for i in range(len(starts) - 1)),
                                  np.arange(starts[-1], b.shape[0])])
        matched = _block_popcounts(b & d[partner], ends)
    else:
        matched = np.zeros_like(counts)
    return [(int(counts[2 * i]), int(counts[2 * i + 1]), int(matched[2 * i]),
             int(matched[2 * i + 1])) for i in range(len(crops))]


def _block_popcounts(a: NDArray[np.uint64], starts: NDArray[np.intp]) -> NDArray[np.int64]:
    """Set bits of each block of words (``a[starts[i]:starts[i + 1]]``, the last to the end)."""
    per_word = _word_popcounts(a).sum(axis=1, dtype=np.int64)
    return np.add.reduceat(per_word, starts)
