"""Reading screenshots of the real rerun viewer: where the 2D views show the frame, and
what colour a layer has where its class map says it is.

A view shows the frame scaled to fit (aspect kept) with nearest-neighbour magnification,
so each view is found as a bright rectangle of the frame's aspect on the viewer's dark
background, and its content is compared with the frame resized to that rectangle.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

#: Pixels darker than this (max over RGB) are the viewer's background and chrome.
DARK = 34
#: The colour of the 2-pixel lines between views (rerun 0.41's dark theme).
SEPARATOR = (53, 52, 52)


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
    bright = (shot.max(axis=2) > DARK) & ~(shot == SEPARATOR).all(axis=2)
    bright = bright.astype(np.uint8)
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


def _to_linear(srgb: np.ndarray) -> np.ndarray:
    c = np.asarray(srgb, float) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _to_srgb(linear: np.ndarray) -> np.ndarray:
    c = np.clip(linear, 0.0, 1.0)
    return 255.0 * np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def blend(frame_rgb: np.ndarray, colour: tuple[int, int, int], opacity: float) -> np.ndarray:
    """``colour`` over ``frame_rgb`` at ``opacity``, blended in linear light as the viewer
    does (sRGB in and out)."""
    return _to_srgb((1 - opacity) * _to_linear(frame_rgb) + opacity * _to_linear(colour))


# --- the recordings the screenshot tests (and docs/viewer.md's pictures) are made of ---

TEACH_SEQUENCE = "teaching/bottle/bottle1/scale/daylight"
ROBOT_SEQUENCE = "tasks/stirring/robot/s01"


@dataclass(frozen=True)
class Scenes:
    """The recordings of one tiny demo world (``ivos-bench demo --preset tiny``)."""

    demo: Path              # the demo's own recording (MotAdapt-2 on its taught instance)
    index: Path
    runs: tuple[Path, Path]  # motion, MotAdapt-2
    compare: Path            # view --run motion --run motadapt-discrete, one teaching sequence
    robot: Path              # view of a robot task sequence (the arm in 3D)
    live: Path               # live on a test clip, --save
    loader_bin: Path         # a folder with rerun-importer-ivos-bench for this checkout


def _cli(*args: str, cwd: Path) -> str:
    done = subprocess.run([sys.executable, "-m", "ivos_bench", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"ivos-bench {' '.join(args)} failed ({done.returncode}):\n"
                           f"{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    return done.stdout


def build_scenes(base: Path) -> Scenes:
    """Make every recording under ``base`` (about a minute on 2 cores)."""
    base.mkdir(parents=True, exist_ok=True)
    demo = base / "demo"
    _cli("demo", "--preset", "tiny", "-o", str(demo), "--segmenter", "motion",
         "--segmenter", "motadapt-discrete", cwd=base)
    index = demo / "index"
    runs = (demo / "runs" / "motion", demo / "runs" / "motadapt-discrete")
    compare = base / "compare.rrd"
    _cli("view", str(index), "--sequence", TEACH_SEQUENCE, "--run", str(runs[0]),
         "--run", str(runs[1]), "--save", str(compare), cwd=base)
    robot = base / "robot.rrd"
    _cli("view", str(index), "--sequence", ROBOT_SEQUENCE, "--save", str(robot), cwd=base)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "live"))
    from clip import make_clip

    clip = make_clip(base / "clip.avi", num_frames=40)
    live = base / "live.rrd"
    _cli("live", "--segmenter", "motion", "--source", str(clip.path), "--no-pace",
         "--save", str(live), cwd=base)
    demo_rrd = next(iter(sorted(demo.glob("demo-*.rrd"))))
    loader_bin = base / "bin"
    loader_bin.mkdir(exist_ok=True)
    loader = loader_bin / "rerun-importer-ivos-bench"
    root = Path(__file__).resolve().parents[2]
    loader.write_text(f"#!/bin/sh\nPYTHONPATH={root} exec {sys.executable} "
                      "-m ivos_bench.cli.rerun_loader \"$@\"\n")
    loader.chmod(0o755)
    return Scenes(demo_rrd, index, runs, compare, robot, live, loader_bin)


def main() -> None:
    """Regenerate docs/images/viewer/*.png (the pictures in docs/viewer.md)."""
    import argparse
    import tempfile

    from ivos_bench.viz.screenshot import screenshot, unavailable_reason

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[2]
                        / "docs" / "images" / "viewer")
    parser.add_argument("--width", type=int, default=1600, help="width of the saved PNGs")
    args = parser.parse_args()
    reason = unavailable_reason()
    if reason:
        raise SystemExit(f"cannot take screenshots here: {reason}")
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ivos-shots-") as tmp:
        scenes = build_scenes(Path(tmp))
        shots = {"demo": (scenes.demo, ()), "compare": (scenes.compare, ()),
                 "robot": (scenes.robot, ()), "live": (scenes.live, ()),
                 "index": (scenes.index / "meta" / "info.json", (scenes.loader_bin,))}
        for name, (source, path_prefix) in shots.items():
            raw = screenshot(source, Path(tmp) / f"{name}.png", path_prefix=path_prefix)
            img = cv2.imread(str(raw), cv2.IMREAD_COLOR)
            scale = args.width / img.shape[1]
            small = cv2.resize(img, (args.width, round(img.shape[0] * scale)),
                               interpolation=cv2.INTER_AREA)
            cv2.imwrite(str(args.out / f"{name}.png"), small,
                        [cv2.IMWRITE_PNG_COMPRESSION, 9])
            print(f"wrote {args.out / f'{name}.png'}")


if __name__ == "__main__":
    main()
