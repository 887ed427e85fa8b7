"""Compositing: textured polygon parts drawn back to front, exact visible masks.

Every drawn thing is an :class:`Entity` made of :class:`Part` s. A part's pixels are the
pixel-centre rasterization of its polygon (``raster.fill_polygons``), coloured by sampling
its texture through an affine map from image to texture coordinates. Drawing an entity
after another occludes it; :func:`compose` returns each entity's visible mask.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ivos_bench.synth.raster import fill_polygons
from ivos_bench.synth.shapes import TEX, Appearance, Silhouette


def affine(tx: float, ty: float, angle: float, sx: float, sy: float) -> np.ndarray:
    """3x3 matrix mapping local x/y to image x/y: scale (sx, sy), rotate by ``angle``
    (radians, x towards y), then translate to (tx, ty)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c * sx, -s * sy, tx], [s * sx, c * sy, ty], [0.0, 0.0, 1.0]])


def apply(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Apply a 3x3 affine matrix to (N, 2) points."""
    return pts @ m[:2, :2].T + m[:2, 2]


@dataclass
class Part:
    """A polygon (image x/y) filled with ``texture`` (T x T x 3 uint8) sampled at
    ``tex_from_img @ (x, y, 1)`` -> (column, row); ``gain`` scales the colour."""

    polygon: np.ndarray
    texture: np.ndarray
    tex_from_img: np.ndarray
    gain: float = 1.0


@dataclass
class Entity:
    """Something drawn: parts plus what it is. ``role`` None means unannotated (clutter,
    robot); otherwise ``object``, ``human`` or ``distractor``."""

    key: str
    parts: list[Part] = field(default_factory=list)
    category: str = ""
    instance: str = ""
    role: str | None = None


@dataclass(frozen=True)
class Pose:
    """Where an object is in the image: centre (px), height (px), in-plane angle (radians),
    horizontal foreshortening ``squash`` in (0, 1], ``back`` side facing the camera, and
    the opening angle of its top part (radians)."""

    cx: float
    cy: float
    height: float
    angle: float = 0.0
    squash: float = 1.0
    back: bool = False
    lid: float = 0.0


def _tex_from_local(aspect: float, mirror: bool) -> np.ndarray:
    k = TEX - 1
    sx = -k / aspect if mirror else k / aspect
    return np.array([[sx, 0.0, k / 2], [0.0, k, k / 2], [0.0, 0.0, 1.0]])


def object_entity(sil: Silhouette, look: Appearance, pose: Pose, role: str | None,
                  key: str | None = None) -> Entity:
    """The entity of an object (body + top part) at ``pose``."""
    img_from_local = affine(pose.cx, pose.cy, pose.angle, pose.height * pose.squash, pose.height)
    tex_local = _tex_from_local(sil.aspect, pose.back)
    body_tex = look.back if pose.back else look.front
    hx, hy = sil.hinge
    c, s = np.cos(-pose.lid), np.sin(-pose.lid)
    if pose.back:
        c, s = np.cos(pose.lid), np.sin(pose.lid)
    hinge = np.array([[c, -s, hx - c * hx + s * hy], [s, c, hy - s * hx - c * hy], [0, 0, 1.0]])
    img_from_top = img_from_local @ hinge
    shade = 1.0 - 0.25 * (1.0 - pose.squash)
    parts = [
        Part(apply(img_from_local, sil.body), body_tex,
             tex_local @ np.linalg.inv(img_from_local), shade),
        Part(apply(img_from_top, sil.top), look.top, tex_local @ np.linalg.inv(img_from_top),
             shade),
    ]
    return Entity(key or look.instance, parts, look.category, look.instance, role)


def _bbox(poly: np.ndarray, h: int, w: int) -> tuple[int, int, int, int] | None:
    """Rows/columns [r0, r1) x [c0, c1) that can hold pixels of ``poly``, or None."""
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    c0, r0 = max(int(np.floor(lo[0])), 0), max(int(np.floor(lo[1])), 0)
    c1, r1 = min(int(np.ceil(hi[0])) + 1, w), min(int(np.ceil(hi[1])) + 1, h)
    return None if c0 >= c1 or r0 >= r1 else (r0, r1, c0, c1)


def compose(canvas: np.ndarray, entities: list[Entity]) -> list[np.ndarray]:
    """Draw ``entities`` back to front onto ``canvas`` (float32 H x W x 3, in place) and
    return each entity's visible bool mask (its pixels not covered by later entities)."""
    h, w = canvas.shape[:2]
    masks: list[np.ndarray] = []
    for ent in entities:
        full = np.zeros((h, w), dtype=bool)
        for part in ent.parts:
            box = _bbox(part.polygon, h, w)
            if box is None:
                continue
            r0, r1, c0, c1 = box
            m = fill_polygons([part.polygon], h, w)[r0:r1, c0:c1]
            ys, xs = np.nonzero(m)
            if ys.size == 0:
                continue
            ys += r0
            xs += c0
            pts = np.stack([xs + 0.5, ys + 0.5], axis=1)
            tc = apply(part.tex_from_img, pts)
            t = part.texture.shape[0]
            col = np.clip(np.rint(tc[:, 0]), 0, t - 1).astype(np.intp)
            row = np.clip(np.rint(tc[:, 1]), 0, t - 1).astype(np.intp)
            canvas[ys, xs] = part.texture[row, col].astype(np.float32) * part.gain
            full[r0:r1, c0:c1] |= m
        masks.append(full)
    covered = np.zeros((h, w), dtype=bool)
    visible: list[np.ndarray] = [covered] * len(entities)
    for i in range(len(entities) - 1, -1, -1):
        visible[i] = masks[i] & ~covered
        covered = covered | masks[i]
    return visible


def flat_texture(rgb: np.ndarray, rng: np.random.Generator, grain: float = 6.0,
                 gradient: float = 0.0) -> np.ndarray:
    """A TEX x TEX texture of one colour with grain and a left-right shading gradient."""
    _, u = np.mgrid[0:TEX, 0:TEX].astype(np.float32) / (TEX - 1) - 0.5
    img = np.broadcast_to(np.asarray(rgb, np.float32), (TEX, TEX, 3)).copy()
    img *= (1.0 - gradient * u**2 * 4)[..., None]
    img += rng.normal(0, grain, (TEX, TEX, 1)).astype(np.float32)
    return np.clip(img, 0, 255).astype(np.uint8)


def shift_entity(ent: Entity, dx: float, dy: float) -> Entity:
    """``ent`` moved by (dx, dy) px in the image (a camera shake): every polygon moves and
    every texture map follows it, so the entity looks the same, just elsewhere."""
    if dx == 0 and dy == 0:
        return ent
    back = np.array([[1.0, 0.0, -dx], [0.0, 1.0, -dy], [0.0, 0.0, 1.0]])
    parts = [Part(p.polygon + np.array([dx, dy]), p.texture, p.tex_from_img @ back, p.gain)
             for p in ent.parts]
    return Entity(ent.key, parts, ent.category, ent.instance, ent.role)
