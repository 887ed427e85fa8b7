"""The objects of the synthetic world: category silhouettes and instance appearances.

An object is drawn in its own local frame: y down, height 1 (y in [-0.5, 0.5]), width
``aspect`` (x in [-aspect/2, aspect/2]), centred at 0. Every category has a body polygon
and a top part (cap, lid, flap, stem) hinged on the body, which the ``non_rigid``
transformation opens. An instance's look (colours, label, stripes, texture, size, the
colour of its back side) is a pure function of (world seed, instance name), so the same
instance looks the same in every session it appears in.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import cv2
import numpy as np

#: Texture resolution (pixels per side) of an instance's front/back/top images.
TEX = 64


def stable_rng(seed: int, *names: str | int) -> np.random.Generator:
    """A generator that depends only on ``seed`` and ``names`` (not on Python's hash salt)."""
    words = [seed & 0xFFFFFFFF] + [
        n & 0xFFFFFFFF if isinstance(n, int) else zlib.crc32(n.encode()) for n in names]
    return np.random.default_rng(words)


def ellipse(cx: float, cy: float, rx: float, ry: float, n: int = 40,
            t0: float = 0.0, t1: float = 2 * np.pi) -> np.ndarray:
    """Points on an ellipse arc from angle t0 to t1 (radians), (n, 2) x/y."""
    t = np.linspace(t0, t1, n, endpoint=(t1 - t0) < 2 * np.pi - 1e-9)
    return np.stack([cx + rx * np.cos(t), cy + ry * np.sin(t)], axis=1)


def rounded_rect(x0: float, y0: float, x1: float, y1: float, r: float, n: int = 5) -> np.ndarray:
    """A rectangle with corners rounded by radius r (clockwise in image coordinates)."""
    r = min(r, (x1 - x0) / 2, (y1 - y0) / 2)
    pts = []
    for cx, cy, a0 in ((x1 - r, y0 + r, -np.pi / 2), (x1 - r, y1 - r, 0.0),
                       (x0 + r, y1 - r, np.pi / 2), (x0 + r, y0 + r, np.pi)):
        a = np.linspace(a0, a0 + np.pi / 2, n)
        pts.append(np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1))
    return np.concatenate(pts)


@dataclass(frozen=True)
class Silhouette:
    """A category's geometry in the local frame: ``body`` and ``top`` polygons, the
    ``hinge`` point the top rotates about when it opens, and the width ``aspect``."""

    aspect: float
    body: np.ndarray
    top: np.ndarray
    hinge: tuple[float, float]
    label: tuple[float, float] | None  # label band rows (local y) or None


def _bottle(a: float) -> Silhouette:
    w, n = a / 2, 0.09
    body = np.concatenate([
        [[-n, -0.42], [n, -0.42], [n, -0.34]],
        ellipse(w - 0.1, -0.16, 0.1, 0.12, 8, -np.pi / 2, 0)[1:] * [1, 1],
        [[w, 0.45]], ellipse(w - 0.05, 0.45, 0.05, 0.05, 5, 0, np.pi / 2)[1:],
        ellipse(-w + 0.05, 0.45, 0.05, 0.05, 5, np.pi / 2, np.pi)[:-1], [[-w, 0.45]],
        ellipse(-w + 0.1, -0.16, 0.1, 0.12, 8, np.pi, 1.5 * np.pi), [[-n, -0.34]]])
    top = rounded_rect(-n - 0.015, -0.5, n + 0.015, -0.42, 0.02, 3)
    return Silhouette(a, body, top, (n + 0.015, -0.42), (0.0, 0.3))


def _box(a: float, top_h: float, label: tuple[float, float] | None, r: float = 0.02,
         top_w: float = 1.0) -> Silhouette:
    w = a / 2
    body = rounded_rect(-w, -0.5 + top_h, w, 0.5, r)
    tw = w * top_w
    top = rounded_rect(-tw, -0.5, tw, -0.5 + top_h + 0.01, 0.015, 3)
    return Silhouette(a, body, top, (-tw, -0.5 + top_h), label)


def _apple(a: float) -> Silhouette:
    t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    r = 0.4 * (1 - 0.1 * np.cos(t + np.pi / 2) ** 8) * (1 + 0.04 * np.sin(2 * t))
    body = np.stack([a * 1.1 * r * np.cos(t), 0.08 + r * np.sin(t)], axis=1)
    top = np.array([[0.0, -0.3], [0.03, -0.5], [0.16, -0.47], [0.2, -0.38], [0.02, -0.3]])
    return Silhouette(a, body, top, (0.0, -0.3), None)


def _banana(a: float) -> Silhouette:
    t = np.linspace(-0.9, 0.9, 24)
    outer = np.stack([0.5 * a * np.sin(t), 0.38 - 0.75 * np.cos(t) + 0.75 * np.cos(0.9)], 1)
    inner = np.stack([0.45 * a * np.sin(t[::-1]), 0.12 - 0.5 * np.cos(t[::-1])
                      + 0.5 * np.cos(0.9)], 1)
    body = np.concatenate([outer, inner])
    x, y = inner[0]
    top = np.array([[x, y], [x + 0.14, y - 0.18], [x + 0.2, y - 0.12], [x + 0.08, y + 0.05]])
    return Silhouette(a, body, top, (float(x), float(y)), None)


def _bowl(a: float) -> Silhouette:
    w = a / 2
    body = np.concatenate([ellipse(0, -0.1, w, 0.08, 20, np.pi, 2 * np.pi),
                           ellipse(0, -0.1, w, 0.6, 28, 0, np.pi)[1:-1]])
    top = ellipse(0, -0.1, w * 0.8, 0.4, 24, np.pi, 2 * np.pi)
    return Silhouette(a, body, top, (w * 0.8, -0.1), (0.05, 0.2))


def _mug(a: float) -> Silhouette:
    w = a / 2
    bx = w - 0.22
    body = np.concatenate([
        [[-w, -0.4], [bx, -0.4], [bx, -0.28]],
        ellipse(bx, 0.02, 0.24, 0.24, 14, -np.pi / 2, np.pi / 2)[1:-1],
        [[bx, 0.26], [bx, 0.45]], ellipse(bx - 0.05, 0.45, 0.05, 0.05, 5, 0, np.pi / 2)[1:],
        ellipse(-w + 0.05, 0.45, 0.05, 0.05, 5, np.pi / 2, np.pi)[:-1], [[-w, 0.45]]])
    top = rounded_rect(-w - 0.02, -0.5, bx + 0.02, -0.4, 0.02, 3)
    return Silhouette(a, body, top, (-w - 0.02, -0.4), (-0.1, 0.2))


def _milk(a: float) -> Silhouette:
    w = a / 2
    body = np.array([[-w, -0.2], [-w * 0.55, -0.42], [w * 0.55, -0.42], [w, -0.2],
                     [w, 0.5], [-w, 0.5]])
    top = rounded_rect(0.02, -0.5, 0.2, -0.41, 0.02, 3)
    return Silhouette(a, body, top, (0.2, -0.41), (0.0, 0.35))


def _yogurt(a: float) -> Silhouette:
    w = a / 2
    body = np.array([[-w, -0.42], [w, -0.42], [w * 0.72, 0.5], [-w * 0.72, 0.5]])
    top = np.array([[-w - 0.03, -0.5], [w + 0.08, -0.5], [w + 0.08, -0.46], [w + 0.03, -0.41],
                    [-w - 0.03, -0.41]])
    return Silhouette(a, body, top, (-w - 0.03, -0.41), (-0.2, 0.2))


def _plate(a: float) -> Silhouette:
    w = a / 2
    body = ellipse(0, 0.15, w, 0.35, 44)
    top = np.array([[-0.2, -0.15], [0.15, -0.5], [0.32, -0.42], [0.1, -0.1]])
    return Silhouette(a, body, top, (0.1, -0.12), None)


def silhouette(category: str) -> Silhouette:
    """The geometry of ``category`` (one of the 12 IVOS categories, or ``blob``-like
    generic categories are not handled here)."""
    makers = {
        "apple": lambda: _apple(0.9), "banana": lambda: _banana(1.6),
        "bottle": lambda: _bottle(0.4), "bowl": lambda: _bowl(1.7),
        "cereal": lambda: _box(0.72, 0.08, (-0.2, 0.25)),
        "coffee": lambda: _box(0.6, 0.12, (-0.1, 0.3), 0.06, 1.06),
        "jar": lambda: _box(0.78, 0.18, (-0.05, 0.3), 0.12, 0.9),
        "medicine": lambda: _box(0.5, 0.25, (0.0, 0.3), 0.05, 1.04),
        "milk": lambda: _milk(0.55), "mug": lambda: _mug(1.1),
        "plate": lambda: _plate(2.2), "yogurt": lambda: _yogurt(0.85),
    }
    if category not in makers:
        raise KeyError(category)
    return makers[category]()


# Base colours (RGB 0-255) an instance of each category draws from.
_PALETTES: dict[str, list[tuple[int, int, int]]] = {
    "apple": [(200, 30, 35), (120, 190, 50), (230, 200, 60)],
    "banana": [(240, 210, 50), (200, 215, 60)],
    "bottle": [(40, 120, 200), (30, 150, 70), (140, 80, 30), (220, 220, 230), (200, 40, 60)],
    "bowl": [(240, 240, 235), (60, 90, 170), (200, 80, 40), (60, 150, 120), (230, 190, 60)],
    "cereal": [(230, 160, 30), (200, 40, 40), (60, 100, 200)],
    "coffee": [(80, 50, 30), (30, 30, 30), (160, 30, 40)],
    "jar": [(190, 90, 40), (230, 200, 120), (120, 40, 60)],
    "medicine": [(245, 245, 245), (250, 180, 40), (90, 160, 220)],
    "milk": [(245, 245, 250), (200, 225, 250), (250, 235, 200)],
    "mug": [(220, 50, 50), (40, 60, 140), (240, 240, 240), (30, 30, 30), (70, 160, 90),
            (240, 200, 30), (160, 90, 200)],
    "plate": [(245, 245, 245), (210, 230, 240), (240, 220, 190)],
    "yogurt": [(250, 250, 250), (250, 200, 210), (210, 230, 250)],
}


@dataclass(frozen=True)
class Appearance:
    """One instance's look: ``front``/``back``/``top`` textures (TEX x TEX x 3, uint8 RGB)
    and ``size`` (relative height factor, about 0.85-1.15)."""

    category: str
    instance: str
    front: np.ndarray
    back: np.ndarray
    top: np.ndarray
    size: float


def _jitter(rng: np.random.Generator, rgb: tuple[int, int, int], amount: float) -> np.ndarray:
    return np.clip(np.asarray(rgb, np.float32) + rng.normal(0, amount, 3), 10, 250)


def face_texture(rng: np.random.Generator, base: np.ndarray,
                 label: tuple[float, float] | None, cylinder: bool) -> np.ndarray:
    """A ``TEX`` x ``TEX`` uint8 RGB texture of colour ``base`` drawn from ``rng``: a
    patterned label band between heights ``label`` (-0.5..0.5) or, without one, soft spots;
    fine grain; shaded towards the sides for a ``cylinder``."""
    v, u = np.mgrid[0:TEX, 0:TEX].astype(np.float32) / (TEX - 1) - 0.5
    img = np.broadcast_to(base, (TEX, TEX, 3)).astype(np.float32).copy()
    if label is not None:
        lab = rng.uniform(20, 235, 3).astype(np.float32)
        band = (v >= label[0]) & (v <= label[1])
        freq = rng.uniform(3, 9)
        kind = int(rng.integers(3))
        if kind == 0:
            pat = np.sin(2 * np.pi * freq * u) > 0
        elif kind == 1:
            pat = np.sin(2 * np.pi * freq * v) > 0
        else:
            pat = ((u - rng.uniform(-0.2, 0.2)) ** 2 + (v - (label[0] + label[1]) / 2) ** 2) < 0.03
        other = rng.uniform(20, 235, 3).astype(np.float32)
        img[band] = lab
        img[band & pat] = other
    else:
        spots = cv2.resize(rng.normal(0, 1, (6, 6)).astype(np.float32), (TEX, TEX),
                           interpolation=cv2.INTER_CUBIC)
        img *= (1 + 0.12 * spots)[..., None]
    img += rng.normal(0, 6, (TEX, TEX, 1)).astype(np.float32)  # fine grain, shared channels
    if cylinder:
        img *= (1.05 - 0.9 * u**2)[..., None]
    return np.clip(img, 0, 255).astype(np.uint8)


def appearance(seed: int, category: str, instance: str) -> Appearance:
    """The look of ``instance`` (of ``category``) in the world of ``seed``."""
    rng = stable_rng(seed, "appearance", instance)
    sil = silhouette(category)
    palette = _PALETTES.get(category, [(128, 128, 128)])
    digits = "".join(ch for ch in instance if ch.isdigit())
    k = int(digits) - 1 if digits else int(rng.integers(len(palette)))
    base = _jitter(rng, palette[k % len(palette)], 12)
    cyl = category not in ("cereal", "milk", "plate", "banana")
    front = face_texture(rng, base, sil.label, cyl)
    back_base = _jitter(rng, palette[(k + 1) % len(palette)], 20) * 0.5 + rng.uniform(
        20, 235, 3).astype(np.float32) * 0.5
    back = face_texture(rng, back_base,
                        None if sil.label is None else (sil.label[0] - 0.1, sil.label[1]), cyl)
    top_base = rng.uniform(20, 235, 3).astype(np.float32)
    top = face_texture(rng, top_base, None, False)
    size = float(rng.uniform(0.85, 1.15))
    return Appearance(category, instance, front, back, top, size)
