"""Tiny datasets in the documented on-disk layouts (IVOS release, DAVIS), for harness tests.

Objects are textured rectangles that move one pixel per frame over a fixed noise
background, so the motion baseline has something to see. Everything is seeded.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from ivos_bench.masks import davis_palette

H, W = 40, 56


def _frame(background: np.ndarray, boxes: list[tuple[int, int, int, int, np.ndarray]]
           ) -> np.ndarray:
    """``background`` with each box's texture pasted at (y, x); later boxes in front."""
    img = background.copy()
    for y, x, h, w, texture in boxes:
        img[y:y + h, x:x + w] = texture[:h, :w]
    return img


def _texture(rng: np.random.Generator, colour: tuple[int, int, int], h: int, w: int
             ) -> np.ndarray:
    return (np.array(colour, np.int16) + rng.integers(-40, 40, size=(h, w, 3))).clip(
        0, 255).astype(np.uint8)


def _background(rng: np.random.Generator) -> np.ndarray:
    return rng.integers(0, 60, size=(H, W, 3), dtype=np.uint8)


def _jpg(path: Path, rgb: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))


def _png(path: Path, arr: np.ndarray, palette: bool = False) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    im = Image.fromarray(arr)
    if palette:
        im.putpalette(davis_palette())
    im.save(path)


def release_dataset(root: Path, frames: int = 6, seed: int = 0) -> Path:
    """IVOS release layout: bottle1 and mug1 with Translation/Scale videos, and one task
    video (Tasks/pouring) showing both, with semantic ids (bottle1 = 3, mug1 = 12)."""
    rng = np.random.default_rng(seed)
    colours = {"bottle1": (180, 40, 40), "mug1": (40, 180, 40)}
    textures = {k: _texture(rng, c, 16, 14) for k, c in colours.items()}
    for split in ("Translation", "Scale"):
        for k, inst in enumerate(colours):
            background = _background(rng)
            for i in range(frames):
                y, x = 8 + 4 * k, 6 + i + 10 * k
                img = _frame(background, [(y, x, 14, 12, textures[inst])])
                mask = np.zeros((H, W), np.uint8)
                mask[y:y + 14, x:x + 12] = 255
                _jpg(root / split / "Images" / inst / f"{i:05d}.jpg", img)
                _png(root / split / "Masks" / inst / f"{i:05d}.png", mask)
    background = _background(rng)
    for i in range(frames):
        boxes = [(6, 4 + i, 14, 12, textures["bottle1"]), (14, 12 + i, 16, 14, textures["mug1"])]
        img = _frame(background, boxes)
        sem = np.zeros((H, W), np.uint8)
        sem[6:20, 4 + i:16 + i] = 3
        sem[14:30, 12 + i:26 + i] = 12  # mug1 overlaps bottle1 and is in front
        _jpg(root / "Tasks" / "pouring" / "Images" / "task1" / f"{i:05d}.jpg", img)
        _png(root / "Tasks" / "pouring" / "Masks_Semantic" / "task1" / f"{i:05d}.png", sem)
    return root


def davis_dataset(root: Path, frames: int = 6, seed: int = 1) -> Path:
    """DAVIS layout: ``blobs`` with two objects and ``single`` with one, all frames annotated."""
    rng = np.random.default_rng(seed)
    for seq, n_obj in (("blobs", 2), ("single", 1)):
        background = _background(rng)
        textures = [_texture(rng, (200, 60 + 80 * k, 40), 10, 12) for k in range(n_obj)]
        for i in range(frames):
            boxes = [(4 + 12 * k, 4 + i + 20 * k, 10, 12, textures[k]) for k in range(n_obj)]
            img = _frame(background, boxes)
            lab = np.zeros((H, W), np.uint8)
            for k, (y, x, h, w, _) in enumerate(boxes):
                lab[y:y + h, x:x + w] = k + 1
            _jpg(root / "JPEGImages" / "480p" / seq / f"{i:05d}.jpg", img)
            _png(root / "Annotations" / "480p" / seq / f"{i:05d}.png", lab, palette=True)
    sets = root / "ImageSets" / "2017"
    sets.mkdir(parents=True, exist_ok=True)
    (sets / "train.txt").write_text("single\n")
    (sets / "val.txt").write_text("blobs\n")
    return root


PLUGINS = Path(__file__).resolve().parent / "plugin_fixtures.py"


def plugin(name: str) -> str:
    """The file spec (``/abs/path/plugin_fixtures.py:Name``) of a test segmenter."""
    return f"{PLUGINS}:{name}"
