"""A test clip for the live tests: a textured object moved in front of a static, cluttered,
textured background, written with ``cv2.VideoWriter`` (MJPG in .avi) or as a folder of PNGs,
with the ground-truth masks kept in memory.

Shared by the ``live`` tests (tests/live/) and the recorder tests of branch live-d.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Clip:
    """A written clip: ``path`` (the .avi or the frame folder), ``frames`` (N, H, W, 3) RGB
    uint8 as rendered (the file's frames differ by JPEG loss), ``masks`` (N, H, W) bool
    ground truth of the object, ``fps``."""

    path: Path
    frames: np.ndarray
    masks: np.ndarray
    fps: float

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return int(self.frames.shape[2]), int(self.frames.shape[1])


def _background(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """Clutter: dim rectangles and stripes of many colours over low-amplitude noise."""
    bg = rng.integers(60, 110, size=(h, w, 3)).astype(np.float32)
    for _ in range(40):
        y0, x0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        hh, ww = int(rng.integers(8, max(h // 3, 9))), int(rng.integers(8, max(w // 3, 9)))
        bg[y0:y0 + hh, x0:x0 + ww] = rng.integers(30, 150, size=3)
    yy, xx = np.mgrid[0:h, 0:w]
    bg += 12 * np.sin(xx / 5.0)[..., None] * np.cos(yy / 7.0)[..., None]
    return np.clip(bg, 0, 255)


def _object_texture(size: int) -> np.ndarray:
    """A bright red/yellow checkerboard (size x size x 3)."""
    yy, xx = np.mgrid[0:size, 0:size]
    check = ((yy // 6 + xx // 6) % 2).astype(bool)
    tex = np.empty((size, size, 3), np.float32)
    tex[check] = (230, 40, 30)
    tex[~check] = (250, 210, 40)
    return tex


def render(num_frames: int = 90, width: int = 320, height: int = 240,
           seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Frames (N, H, W, 3) uint8 and masks (N, H, W) bool: an ellipse of radius ~ H/6 that
    moves along a Lissajous path over the whole image (a few pixels per frame)."""
    rng = np.random.default_rng(seed)
    bg = _background(rng, height, width)
    ry, rx = height // 6, height // 5
    tex = _object_texture(2 * max(ry, rx) + 1)
    yy, xx = np.mgrid[0:height, 0:width]
    frames = np.empty((num_frames, height, width, 3), np.uint8)
    masks = np.empty((num_frames, height, width), bool)
    for i in range(num_frames):
        t = 2 * np.pi * i / max(num_frames, 1)
        cx = width / 2 + (width / 2 - rx - 8) * np.sin(t)
        cy = height / 2 + (height / 2 - ry - 8) * np.sin(2 * t)
        m = ((xx - cx) / rx) ** 2 + ((yy - cy) / ry) ** 2 <= 1.0
        img = bg.copy()
        ys, xs = np.nonzero(m)
        ty = np.clip(ys - round(cy) + tex.shape[0] // 2, 0, tex.shape[0] - 1)
        tx = np.clip(xs - round(cx) + tex.shape[1] // 2, 0, tex.shape[1] - 1)
        img[ys, xs] = tex[ty, tx]
        frames[i] = img.astype(np.uint8)
        masks[i] = m
    return frames, masks


def make_clip(path: Path, num_frames: int = 90, width: int = 320, height: int = 240,
              fps: float = 15.0, seed: int = 0) -> Clip:
    """Write the clip to ``path``: a ``.avi`` file (MJPG) or, for any other name, a folder
    of ``frame_<i>.png`` (unpadded numbers, so natural order differs from text order)."""
    import cv2

    frames, masks = render(num_frames, width, height, seed)
    path = Path(path)
    if path.suffix.lower() == ".avi":
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps,
                                 (width, height))
        if not writer.isOpened():
            raise RuntimeError(f"cannot write {path}")
        try:
            for f in frames:
                writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
        finally:
            writer.release()
    else:
        path.mkdir(parents=True, exist_ok=True)
        for i, f in enumerate(frames):
            cv2.imwrite(str(path / f"frame_{i}.png"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    return Clip(path, frames, masks, fps)
