"""Reading screenshots of the real rerun viewer: where the 2D views show the frame, and
what colour a layer has where its class map says it is.

A view shows the frame scaled to fit (aspect kept) with nearest-neighbour magnification,
so each view is found as a bright rectangle of the frame's aspect on the viewer's dark
background, and its content is compared with the frame resized to that rectangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

#: Pixels darker than this (max over RGB) are the viewer's background and chrome.
DARK = 34


@dataclass(frozen=True)
class Rect:
    x: int
    y: int
    w: int
    h: int

    def crop(self, img: np.ndarray) -> np.ndarray:
        return img[self.y:self.y + self.h, self.x:self.x + self.w]


def read_rgb(path: object) -> np.ndarray:
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert bgr is not None, f"cannot read {path}"
    return np.ascontiguousarray(bgr[:, :, ::-1])


def decode_jpeg(data: bytes) -> np.ndarray:
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    return np.ascontiguousarray(bgr[:, :, ::-1])


def not_blank(shot: np.ndarray) -> bool:
    """More than the viewer's chrome: a fair share of bright, varied pixels."""
    bright = shot.max(axis=2) > DARK
    return bool(bright.mean() > 0.1 and shot.std() > 20)


def image_panels(shot: np.ndarray, aspect: float, *, min_width: int = 120,
                 tolerance: float = 0.04) -> list[Rect]:
    """Bright rectangles of width/height ``aspect`` (within ``tolerance``), row-major."""
    bright = (shot.max(axis=2) > DARK).astype(np.uint8)
    # Opening removes what is thinner than the kernel: view borders, text, plot lines.
    bright = cv2.morphologyEx(bright, cv2.MORPH_OPEN, np.ones((15, 15), np.uint8))
    n, _, stats, _ = cv2.connectedComponentsWithStats(bright, connectivity=4)
    rects = []
    for i in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[i])
        if w < min_width or h < 10:
            continue
        if abs(w / h - aspect) / aspect > tolerance or area < 0.8 * w * h:
            continue
        rects.append(Rect(x, y, w, h))
    rows = sorted(rects, key=lambda r: (r.y, r.x))
    # One row per band of similar y, then left to right.
    out: list[Rect] = []
    while rows:
        top = rows[0].y
        band = [r for r in rows if abs(r.y - top) < rows[0].h // 2]
        out += sorted(band, key=lambda r: r.x)
        rows = [r for r in rows if r not in band]
    return out


def resized(img: np.ndarray, rect: Rect, *, nearest: bool = True) -> np.ndarray:
    return cv2.resize(img, (rect.w, rect.h),
                      interpolation=cv2.INTER_NEAREST if nearest else cv2.INTER_AREA)


def similarity(shot: np.ndarray, rect: Rect, frame: np.ndarray) -> float:
    """Correlation of the view's grey levels with the frame's, both at the frame's size."""
    view = cv2.resize(rect.crop(shot), (frame.shape[1], frame.shape[0]),
                      interpolation=cv2.INTER_AREA)
    a = cv2.cvtColor(view, cv2.COLOR_RGB2GRAY).astype(np.float64).ravel()
    b = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY).astype(np.float64).ravel()
    return float(np.corrcoef(a, b)[0, 1])


def layer_colour(shot: np.ndarray, rect: Rect, mask: np.ndarray,
                 erode_px: int = 3) -> np.ndarray | None:
    """Mean RGB of the view where ``mask`` (frame-sized bool) holds, away from its edges;
    None when nothing is left after erosion."""
    m = resized(mask.astype(np.uint8), rect)
    if erode_px:
        m = cv2.erode(m, np.ones((2 * erode_px + 1, 2 * erode_px + 1), np.uint8))
    sel = m.astype(bool)
    if sel.sum() < 20:
        return None
    return np.asarray(rect.crop(shot)[sel].mean(axis=0))


def frame_colour(frame: np.ndarray, rect: Rect, mask: np.ndarray,
                 erode_px: int = 3) -> np.ndarray | None:
    """The same mean over the frame itself (what the view would show without the layer)."""
    return layer_colour(resized(frame, rect), Rect(0, 0, rect.w, rect.h), mask, erode_px)


def blend(frame_rgb: np.ndarray, colour: tuple[int, int, int], opacity: float) -> np.ndarray:
    return (1 - opacity) * np.asarray(frame_rgb, float) + opacity * np.asarray(colour, float)
