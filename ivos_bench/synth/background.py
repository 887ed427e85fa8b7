"""Cluttered, textured backgrounds (never annotated) and the illumination/sensor model."""

from __future__ import annotations

import cv2
import numpy as np

from ivos_bench.synth.raster import fill_polygons
from ivos_bench.synth.shapes import ellipse, rounded_rect


def _lowfreq(rng: np.random.Generator, h: int, w: int, cells: int, amp: float) -> np.ndarray:
    g = rng.normal(0, amp, (cells, max(2, cells * w // max(h, 1)), 3)).astype(np.float32)
    return cv2.resize(g, (w, h), interpolation=cv2.INTER_CUBIC)


def room(rng: np.random.Generator, h: int, w: int, table_top: float = 0.62,
         clutter: int = 14) -> np.ndarray:
    """A wall above row ``table_top * h`` and a wooden table below it, both textured, with
    ``clutter`` static shapes (frames, books, boxes, pots) on them. float32 RGB 0-255."""
    img = np.empty((h, w, 3), np.float32)
    wall = rng.uniform(90, 200, 3).astype(np.float32)
    img[:] = wall
    img += _lowfreq(rng, h, w, 4, 18)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    if rng.random() < 0.6:  # wallpaper stripes
        period = rng.uniform(0.03, 0.08) * w
        img += (8 * np.sign(np.sin(2 * np.pi * xx / period)))[..., None]
    ty = int(table_top * h)
    wood = rng.uniform([110, 70, 35], [190, 140, 90]).astype(np.float32)
    warp = _lowfreq(rng, h - ty, w, 3, 1)[..., 0] * 8
    grain = np.sin(2 * np.pi * (yy[ty:] * 0.6 + warp) / rng.uniform(3, 7))
    img[ty:] = wood + (14 * grain)[..., None]
    img[ty:ty + max(1, h // 80)] *= 0.6  # the table's front edge
    for _ in range(clutter):
        colour = rng.uniform(15, 240, 3).astype(np.float32)
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        sx, sy = rng.uniform(0.03, 0.16) * w, rng.uniform(0.03, 0.2) * h
        kind = int(rng.integers(4))
        if kind == 0:
            poly = rounded_rect(cx - sx, cy - sy, cx + sx, cy + sy, 0.1 * min(sx, sy))
        elif kind == 1:
            poly = ellipse(cx, cy, sx, sy, 24)
        elif kind == 2:  # a shelf board
            poly = rounded_rect(cx - 2 * sx, cy - 0.06 * sy, cx + 2 * sx, cy + 0.06 * sy, 1)
        else:
            t = np.sort(rng.uniform(0, 2 * np.pi, 7))
            r = rng.uniform(0.5, 1.0, 7)
            poly = np.stack([cx + sx * r * np.cos(t), cy + sy * r * np.sin(t)], axis=1)
        m = fill_polygons([poly], h, w)
        pattern = 1.0 + 0.15 * np.sign(np.sin(2 * np.pi * (xx + yy * rng.uniform(-1, 1))
                                              / rng.uniform(4, 14)))
        img[m] = colour * pattern[m][:, None]
    img += rng.normal(0, 5, (h, w, 1)).astype(np.float32)
    return img


#: Illuminations: per-channel gain (colour temperature and brightness), light direction.
ILLUMINATIONS: dict[str, tuple[tuple[float, float, float], str, float]] = {
    "daylight": ((1.02, 1.04, 1.12), "left", 3.0),   # bright, cool, window on the left
    "indoor": ((0.98, 0.80, 0.55), "top", 5.5),      # dimmer, warm lamp from above
}


def expose(img: np.ndarray, illumination: str, rng: np.random.Generator) -> np.ndarray:
    """Apply ``illumination``'s light (gain, falloff) and sensor noise; uint8 RGB."""
    gain, direction, sigma = ILLUMINATIONS.get(illumination, ILLUMINATIONS["daylight"])
    h, w = img.shape[:2]
    if direction == "left":
        fall = np.linspace(1.12, 0.85, w, dtype=np.float32)[None, :, None]
    else:
        fall = np.linspace(1.15, 0.8, h, dtype=np.float32)[:, None, None]
    out = img * (np.asarray(gain, np.float32) * fall)
    # zero-mean triangular noise from two uniform bytes (std 255 / sqrt(6)): a fraction of
    # the cost of Gaussian samples, and as good a sensor-noise model here
    noise = rng.integers(0, 256, (h, w, 3), dtype=np.uint8).astype(np.float32)
    noise -= rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    noise *= np.float32(sigma * np.sqrt(6.0) / 255.0)
    out += noise
    out += 0.5
    np.clip(out, 0, 255, out=out)
    return out.astype(np.uint8)


def encode_jpeg(rgb: np.ndarray, quality: int = 90) -> bytes:
    """JPEG bytes of an RGB uint8 image (libjpeg via OpenCV: deterministic)."""
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()
