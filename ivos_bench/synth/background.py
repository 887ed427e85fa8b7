"""Cluttered, textured backgrounds (never annotated) and the illumination/sensor model."""

from __future__ import annotations

import cv2
import numpy as np

from ivos_bench.synth.raster import fill_polygons
from ivos_bench.synth.shapes import ellipse, rounded_rect
from ivos_bench.synth.styles import SequenceLook, natural_texture, tiles_texture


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
    _table(img, rng, int(table_top * h), yy)
    _clutter(img, rng, clutter, xx, yy)
    img += rng.normal(0, 5, (h, w, 1)).astype(np.float32)
    return img


def _table(img: np.ndarray, rng: np.random.Generator, ty: int, yy: np.ndarray) -> None:
    """A wooden table below row ``ty`` (in place)."""
    h, w = img.shape[:2]
    wood = rng.uniform([110, 70, 35], [190, 140, 90]).astype(np.float32)
    warp = _lowfreq(rng, h - ty, w, 3, 1)[..., 0] * 8
    grain = np.sin(2 * np.pi * (yy[ty:] * 0.6 + warp) / rng.uniform(3, 7))
    img[ty:] = wood + (14 * grain)[..., None]
    img[ty:ty + max(1, h // 80)] *= 0.6  # the table's front edge


def _clutter(img: np.ndarray, rng: np.random.Generator, clutter: int, xx: np.ndarray,
             yy: np.ndarray) -> None:
    """``clutter`` static shapes (frames, books, boxes, pots) drawn in place."""
    h, w = img.shape[:2]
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


#: Illuminations: per-channel gain (colour temperature and brightness), light direction.
ILLUMINATIONS: dict[str, tuple[tuple[float, float, float], str, float]] = {
    "daylight": ((1.02, 1.04, 1.12), "left", 3.0),   # bright, cool, window on the left
    "indoor": ((0.98, 0.80, 0.55), "top", 5.5),      # dimmer, warm lamp from above
}


def expose(img: np.ndarray, illumination: str, rng: np.random.Generator) -> np.ndarray:
    """Apply ``illumination``'s light (gain, falloff) and sensor noise; uint8 RGB."""
    gain, direction, sigma = ILLUMINATIONS.get(illumination, ILLUMINATIONS["daylight"])
    h, w = img.shape[:2]
    fall = _falloff(direction, h, w)
    out = img * (np.asarray(gain, np.float32) * fall)
    return _sensor(out, sigma, rng)


def _falloff(direction: str, h: int, w: int) -> np.ndarray:
    """The illumination's light falloff: a gain across the frame from the window on the
    ``left`` or the lamp at the top, broadcastable to H x W x 3."""
    if direction == "left":
        return np.linspace(1.12, 0.85, w, dtype=np.float32)[None, :, None]
    return np.linspace(1.15, 0.8, h, dtype=np.float32)[:, None, None]


def _sensor(out: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """``out`` (float32 H x W x 3, changed in place) with sensor noise of std ``sigma``,
    rounded to uint8. The noise is zero-mean triangular, from two uniform bytes (std
    255 / sqrt(6)): a fraction of the cost of Gaussian samples, and as good a model here."""
    h, w = out.shape[:2]
    noise = rng.integers(0, 256, (h, w, 3), dtype=np.uint8).astype(np.float32)
    noise -= rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    noise *= np.float32(sigma * np.sqrt(6.0) / 255.0)
    out += noise
    out += 0.5
    np.clip(out, 0, 255, out=out)
    return out.astype(np.uint8)


def styled_background(look: SequenceLook, rng: np.random.Generator, h: int, w: int,
                      table_top: float = 0.62, clutter: int = 14) -> np.ndarray:
    """A background of ``look``'s family: the :func:`room` (``clutter`` + the style's
    extra clutter shapes), a natural texture (full frame) or a tiled wall above a table,
    both with the style's extra clutter. float32 RGB 0-255."""
    if look.family == "room":
        return room(rng, h, w, table_top, clutter + look.clutter)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    if look.family == "natural":
        img = natural_texture(rng, h, w, look.natural_b, look.natural_blobs)
    else:
        img = tiles_texture(rng, h, w)
        _table(img, rng, int(table_top * h), yy)
    _clutter(img, rng, look.clutter, xx, yy)
    return img


def expose_styled(img: np.ndarray, illumination: str, rng: np.random.Generator,
                  look: SequenceLook) -> np.ndarray:
    """:func:`expose` under ``look``: the illumination's gain times the style's white
    balance and exposure, its falloff times the style's (direction ``falloff_angle``),
    Gaussian blur of the lit image, then sensor noise of the style's sigma (or the
    illumination's). uint8 RGB."""
    gain, direction, sigma = ILLUMINATIONS.get(illumination, ILLUMINATIONS["daylight"])
    h, w = img.shape[:2]
    fall = _falloff(direction, h, w)
    g = np.asarray(gain, np.float32) * np.asarray(look.white_balance, np.float32) * np.float32(
        look.exposure)
    out = img * (g * fall)
    if look.falloff > 0:
        c, s = np.cos(look.falloff_angle), np.sin(look.falloff_angle)
        u = (c * np.linspace(-1, 1, w, dtype=np.float32)[None, :]
             + s * np.linspace(-1, 1, h, dtype=np.float32)[:, None]) / np.float32(
                 abs(c) + abs(s))
        out *= (1.0 + np.float32(look.falloff) * u)[..., None]
    if look.blur > 0.05:
        out = cv2.GaussianBlur(out, (0, 0), look.blur)
    return _sensor(out, sigma if look.noise is None else look.noise, rng)


def encode_jpeg(rgb: np.ndarray, quality: int = 90) -> bytes:
    """JPEG bytes of an RGB uint8 image (libjpeg via OpenCV: deterministic)."""
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()
