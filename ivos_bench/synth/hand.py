"""The human: a skin-coloured hand holding an object, its arm reaching in from the frame
edge, with a sleeve. The hand is drawn in the held object's rotated frame, so it moves
and turns with the object, and its fingers cross the object's front (occluding it)."""

from __future__ import annotations

import numpy as np

from ivos_bench.synth.render import Entity, Part, Pose, affine, apply, flat_texture
from ivos_bench.synth.shapes import ellipse, rounded_rect

#: Skin tones (RGB) the synthetic humans draw from.
SKIN_TONES = ((232, 180, 150), (205, 145, 110), (160, 105, 75), (110, 70, 50), (245, 205, 175))


def human_look(rng: np.random.Generator, skin_rgb: tuple[float, float, float] | None = None,
               sleeve_rgb: tuple[float, float, float] | None = None,
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(skin texture, sleeve texture, fingernail-less finger texture) of one person;
    ``skin_rgb``/``sleeve_rgb`` (a world style's) replace the drawn tone/sleeve colour."""
    if skin_rgb is None:
        skin = np.asarray(SKIN_TONES[int(rng.integers(len(SKIN_TONES)))], np.float32)
    else:
        skin = np.asarray(skin_rgb, np.float32)
    skin = skin + rng.normal(0, 6, 3).astype(np.float32)
    sleeve = rng.uniform(20, 220, 3).astype(np.float32)
    if sleeve_rgb is not None:
        sleeve = np.asarray(sleeve_rgb, np.float32)
    return (flat_texture(skin, rng, 3, 0.35), flat_texture(sleeve, rng, 5, 0.4),
            flat_texture(skin * 0.96, rng, 3, 0.2))


def _arm_quad(a: np.ndarray, b: np.ndarray, wa: float, wb: float) -> np.ndarray:
    d = b - a
    n = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
    return np.array([a + n * wa / 2, b + n * wb / 2, b - n * wb / 2, a - n * wa / 2])


def hand_entity(pose: Pose, aspect: float, anchor: np.ndarray,
                look: tuple[np.ndarray, np.ndarray, np.ndarray], side: float = -1.0,
                hand_size: float | None = None) -> Entity:
    """The hand holding an object at ``pose`` (object width ``aspect`` heights) from its
    ``side`` (-1 left, +1 right), with the arm running to ``anchor`` (image x/y, at or
    beyond the frame edge). ``hand_size`` (px) defaults to 0.9 object heights."""
    skin, sleeve, finger = look
    hs = hand_size if hand_size is not None else 0.9 * pose.height
    edge = side * aspect * pose.squash * pose.height / 2  # object's side in px, local x
    frame = affine(pose.cx, pose.cy, pose.angle, 1.0, 1.0)
    ident = np.array([[0.0, 0.0, 32.0], [0.0, 0.0, 32.0], [0.0, 0.0, 1.0]])
    palm_c = np.array([edge + side * 0.16 * hs, 0.1 * hs])
    palm = ellipse(palm_c[0], palm_c[1], 0.2 * hs, 0.26 * hs, 28)
    parts = []
    wrist = np.array([edge + side * 0.32 * hs, 0.25 * hs])
    w_img = apply(frame, wrist[None])[0]
    mid = w_img + (anchor - w_img) * 0.55
    parts.append(Part(_arm_quad(w_img, mid, 0.3 * hs, 0.36 * hs), skin, ident))
    parts.append(Part(_arm_quad(mid, anchor, 0.42 * hs, 0.5 * hs), sleeve, ident))
    parts.append(Part(apply(frame, palm), skin, ident))
    # four fingers across the object's front, the thumb over its top edge
    for k, dy in enumerate((-0.2, -0.06, 0.08, 0.21)):
        length = (0.34 - 0.05 * abs(k - 1.5)) * hs
        x0, x1 = sorted((edge - side * length, edge + side * 0.08 * hs))
        f = rounded_rect(x0, palm_c[1] + dy * hs - 0.055 * hs, x1,
                         palm_c[1] + dy * hs + 0.055 * hs, 0.05 * hs, 3)
        parts.append(Part(apply(frame, f), finger, ident))
    tx0, tx1 = sorted((edge - side * 0.2 * hs, edge + side * 0.12 * hs))
    thumb = rounded_rect(tx0, palm_c[1] - 0.36 * hs, tx1, palm_c[1] - 0.25 * hs, 0.05 * hs, 3)
    parts.append(Part(apply(frame, thumb), skin, ident))
    return Entity("hand", parts, "", "", "human")
