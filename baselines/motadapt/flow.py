"""Optical flow (OpenCV DIS) and its colour coding (Baker et al. / Middlebury / Sintel wheel).

``flow_to_color`` follows the reference ``computeColor`` code of the Middlebury flow
benchmark (as in the ``flow_vis`` package): a 55-colour wheel (RY 15, YG 6, GC 4, CB 11,
BM 13, MR 6), hue from the flow direction, saturation from its magnitude relative to the
largest magnitude in the image (or ``max_flow``), magnitudes beyond 1 darkened by 0.75.
Flow is in pixels, ``u`` to the right and ``v`` downwards.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Segment lengths of the colour wheel: red-yellow, yellow-green, green-cyan,
#: cyan-blue, blue-magenta, magenta-red.
WHEEL_SEGMENTS = (15, 6, 4, 11, 13, 6)

_PRESETS = {
    "ultrafast": cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST,
    "fast": cv2.DISOPTICAL_FLOW_PRESET_FAST,
    "medium": cv2.DISOPTICAL_FLOW_PRESET_MEDIUM,
}


def make_colorwheel() -> np.ndarray:
    """The (55, 3) float64 RGB colour wheel, values 0..255."""
    ry, yg, gc, cb, bm, mr = WHEEL_SEGMENTS
    wheel = np.zeros((sum(WHEEL_SEGMENTS), 3))
    col = 0
    wheel[col:col + ry, 0] = 255
    wheel[col:col + ry, 1] = np.floor(255 * np.arange(ry) / ry)
    col += ry
    wheel[col:col + yg, 0] = 255 - np.floor(255 * np.arange(yg) / yg)
    wheel[col:col + yg, 1] = 255
    col += yg
    wheel[col:col + gc, 1] = 255
    wheel[col:col + gc, 2] = np.floor(255 * np.arange(gc) / gc)
    col += gc
    wheel[col:col + cb, 1] = 255 - np.floor(255 * np.arange(cb) / cb)
    wheel[col:col + cb, 2] = 255
    col += cb
    wheel[col:col + bm, 2] = 255
    wheel[col:col + bm, 0] = np.floor(255 * np.arange(bm) / bm)
    col += bm
    wheel[col:col + mr, 2] = 255 - np.floor(255 * np.arange(mr) / mr)
    wheel[col:col + mr, 0] = 255
    return wheel


_WHEEL = make_colorwheel()
_WHEEL01 = (_WHEEL / 255.0).astype(np.float32)


def flow_uv_to_colors(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Colour-code normalised flow (magnitude 1 = fully saturated) as uint8 (H, W, 3) RGB.

    Computed in float32 for speed; it matches the float64 reference to within 1 level.
    """
    u = np.asarray(u, np.float32)
    v = np.asarray(v, np.float32)
    ncols = _WHEEL.shape[0]
    rad = np.sqrt(u * u + v * v)
    fk = (np.arctan2(-v, -u) * np.float32(1 / np.pi) + 1) * np.float32((ncols - 1) / 2)
    k0 = fk.astype(np.int32)  # fk >= 0: truncation is floor
    f = fk - k0
    k1 = k0 + 1
    k1[k1 == ncols] = 0
    inside = rad <= 1
    out = np.empty((*u.shape, 3), np.uint8)
    for i in range(3):
        w = _WHEEL01[:, i]
        col = w[k0] + f * (w[k1] - w[k0])
        col = np.where(inside, 1 - rad * (1 - col), col * np.float32(0.75))
        out[..., i] = (255 * col).astype(np.uint8)  # col >= 0: truncation is floor
    return out


def flow_to_color(flow: np.ndarray, max_flow: float | None = None) -> np.ndarray:
    """Colour-code ``flow`` (float (H, W, 2): u, v in pixels) as uint8 (H, W, 3) RGB.

    The magnitude is divided by ``max_flow`` when given, else by the image's largest
    magnitude (+1e-5, so zero flow is white; and times 1 + 1e-6, so that float32 rounding
    never puts the largest vector past radius 1, where the wheel darkens by 0.75).
    Non-finite vectors are drawn black.
    """
    flow = np.asarray(flow, dtype=np.float32)
    if flow.ndim != 3 or flow.shape[2] != 2:
        raise ValueError(f"flow must be (H, W, 2), got {flow.shape}")
    u, v = flow[..., 0], flow[..., 1]
    bad = ~(np.isfinite(u) & np.isfinite(v))
    if bad.any():
        u = np.where(bad, 0.0, u)
        v = np.where(bad, 0.0, v)
    if max_flow is None:
        scale = float(np.sqrt(u * u + v * v).max(initial=0.0)) * (1 + 1e-6) + 1e-5
    else:
        scale = float(max_flow)
    out = flow_uv_to_colors(u / scale, v / scale)
    out[bad] = 0
    return out


def _gray(frame: np.ndarray) -> np.ndarray:
    if frame.ndim == 2:
        return np.ascontiguousarray(frame, dtype=np.uint8)
    return cv2.cvtColor(np.ascontiguousarray(frame, dtype=np.uint8), cv2.COLOR_RGB2GRAY)


def dis_flow(frame0: np.ndarray, frame1: np.ndarray, preset: str = "fast") -> np.ndarray:
    """Dense flow from ``frame0`` to ``frame1`` (uint8 RGB or gray, same size) with OpenCV's
    DIS; float32 (H, W, 2) in pixels: ``frame0[y, x]`` moves to ``(x + u, y + v)``."""
    if frame0.shape[:2] != frame1.shape[:2]:
        raise ValueError(f"frames differ in size: {frame0.shape[:2]} vs {frame1.shape[:2]}")
    dis = cv2.DISOpticalFlow_create(_PRESETS[preset])  # type: ignore[attr-defined,unused-ignore]
    flow = dis.calc(_gray(frame0), _gray(frame1), None)
    return np.asarray(flow, dtype=np.float32)


def frame_flows(frames: list[np.ndarray], preset: str = "fast") -> list[np.ndarray]:
    """The motion at each of consecutive ``frames``: forward flow to the next frame, and for
    the last frame the negated flow back to the previous one (zero flow for a single frame)."""
    n = len(frames)
    if n == 0:
        return []
    if n == 1:
        return [np.zeros((*frames[0].shape[:2], 2), np.float32)]
    flows = [dis_flow(frames[i], frames[i + 1], preset) for i in range(n - 1)]
    flows.append(-dis_flow(frames[-1], frames[-2], preset))
    return flows
