"""Tiny dataset trees in the three documented layouts, written directly (no synth)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from PIL import Image

W, H = 32, 24
JOINTS = [f"a{i}" for i in range(1, 8)]


def _frame(rng: np.random.Generator, path: Path, w: int = W, h: int = H) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    img = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
    ok = cv2.imwrite(str(path), img)
    assert ok


def poly(x0: float, y0: float, x1: float, y1: float, **attrs: str) -> dict[str, Any]:
    """A VIA 2 polygon region (axis-aligned box) with IVOS attributes."""
    return {"shape_attributes": {"name": "polygon", "all_points_x": [x0, x1, x1, x0],
                                 "all_points_y": [y0, y0, y1, y1]},
            "region_attributes": dict(attrs)}


def via2(entries: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """A VIA 2 JSON export: file name -> regions."""
    return {f"{name}-1": {"filename": name, "size": -1, "file_attributes": {}, "regions": regs}
            for name, regs in entries.items()}


def write_waypoints(path: Path, times: list[float], q: np.ndarray) -> None:
    lines = ["time_s," + ",".join(JOINTS)]
    for t, row in zip(times, q, strict=True):
        lines.append(f"{t:.6f}," + ",".join(f"{v:.6f}" for v in row))
    path.write_text("\n".join(lines) + "\n")


def make_raw(root: Path, *, seed: int = 0, n_frames: int = 6) -> Path:
    """bottle1 (translation daylight+indoor, scale indoor, planar_rotation daylight),
    mug1 (translation indoor), one robot pouring task (bottle1 object, mug1 distractor,
    human) with way-points and a recorded trajectory."""
    rng = np.random.default_rng(seed)
    root.mkdir(parents=True, exist_ok=True)
    (root / "dataset.json").write_text(json.dumps({"layout": "ivos-raw", "layout_version": 1,
                                                   "name": "tiny-raw", "fps": 10.0}))
    teach = [("bottle", "bottle1", "translation", "daylight"),
             ("bottle", "bottle1", "translation", "indoor"),
             ("bottle", "bottle1", "scale", "indoor"),
             ("bottle", "bottle1", "planar_rotation", "daylight"),
             ("mug", "mug1", "translation", "indoor")]
    for cat, inst, tr, ill in teach:
        d = root / "teaching" / cat / inst / tr / ill
        d.mkdir(parents=True)
        meta = {"kind": "teaching", "category": cat, "instance": inst, "transformation": tr,
                "illumination": ill, "fps": 10.0, "width": W, "height": H,
                "num_frames": n_frames}
        (d / "session.json").write_text(json.dumps(meta))
        entries = {}
        for i in range(n_frames):
            _frame(rng, d / "frames" / f"{i:06d}.jpg")
            if i % 2 == 0 or i == 1:  # frames 0,1,2,4 annotated
                entries[f"{i:06d}.jpg"] = [
                    poly(2 + i, 2, 12 + i, 10, category=cat, instance=inst, role="object"),
                    poly(20, 14, 30, 22, category="human", instance="", role="human")]
        (d / "annotations.json").write_text(json.dumps(via2(entries)))
    d = root / "tasks" / "pouring" / "robot" / "s01"
    d.mkdir(parents=True)
    meta = {"kind": "task", "task": "pouring", "actor": "robot", "session": "s01",
            "objects": ["bottle1", "mug1"], "manipulated": "bottle1", "fps": 10.0,
            "width": W, "height": H, "num_frames": n_frames, "start_time_s": 0.05,
            "robot": {"model": "KUKA LBR iiwa 14 R820", "joint_names": JOINTS,
                      "joint_limits_rad": [[-3.0, 3.0]] * 7}}
    (d / "session.json").write_text(json.dumps(meta))
    entries = {}
    for i in range(n_frames):
        _frame(rng, d / "frames" / f"{i:06d}.jpg")
        if i in (0, 3, 5):
            entries[f"{i:06d}.jpg"] = [
                poly(1, 1, 9, 9, category="mug", instance="mug1", role="distractor"),
                poly(5, 5, 15, 15, category="bottle", instance="bottle1", role="object"),
                poly(12, 12, 20, 20, category="human", instance="", role="human")]
    (d / "annotations.json").write_text(json.dumps(via2(entries)))
    times = [0.0, 0.2, 0.35, 0.5]
    q = rng.uniform(-1, 1, (4, 7))
    write_waypoints(d / "waypoints.csv", times, q)
    write_waypoints(d / "trajectory.csv", [0.0, 0.1, 0.2, 0.3], rng.uniform(-1, 1, (4, 7)))
    return root


def make_release(root: Path, *, seed: int = 0, n_frames: int = 4) -> Path:
    """Translation/Scale/Rotation for bottle1, bottle2, mug1; one task with semantic masks."""
    rng = np.random.default_rng(seed)
    for folder in ("Translation", "Scale", "Rotation"):
        for inst in ("bottle1", "bottle2", "mug1"):
            for i in range(n_frames):
                name = f"{inst}_{i:04d}"
                _frame(rng, root / folder / "Images" / inst / f"{name}.jpg")
                if i != 1:  # frame 1 unannotated
                    m = np.zeros((H, W), np.uint8)
                    m[3:12, 4 + i:14 + i] = 255
                    p = root / folder / "Masks" / inst / f"{name}.png"
                    p.parent.mkdir(parents=True, exist_ok=True)
                    Image.fromarray(m).save(p)
    for i in range(n_frames):
        _frame(rng, root / "Tasks" / "group1" / "Images" / "pour" / f"{i:05d}.jpg")
        m = np.zeros((H, W), np.uint8)
        m[2:8, 2:8] = 4   # bottle2 (bottle ids 3-6; sorted bottle1=3, bottle2=4)
        m[12:20, 10:20] = 12  # mug1
        p = root / "Tasks" / "group1" / "Masks_Semantic" / "pour" / f"{i:05d}.png"
        p.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(m).save(p)
    return root


def _palette_png(path: Path, labels: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    img = Image.fromarray(labels, mode="P")
    pal = [0, 0, 0, 128, 0, 0, 0, 128, 0, 128, 128, 0] + [0] * (256 * 3 - 12)
    pal[255 * 3:255 * 3 + 3] = [224, 224, 192]
    img.putpalette(pal)
    img.save(path)


def make_davis(root: Path, *, seed: int = 0, n_frames: int = 4) -> Path:
    """Sequences bear (2016+2017 train), dogs (2017 val, 2 objects + void), cows (2016 val)."""
    rng = np.random.default_rng(seed)
    seqs = {"bear": 1, "dogs": 2, "cows": 1}
    for seq, n_obj in seqs.items():
        for i in range(n_frames):
            _frame(rng, root / "JPEGImages" / "480p" / seq / f"{i:05d}.jpg")
            lab = np.zeros((H, W), np.uint8)
            lab[2:10, 2:10] = 1
            if n_obj == 2:
                lab[12:20, 12:20] = 2
                lab[10, :] = 255
            _palette_png(root / "Annotations" / "480p" / seq / f"{i:05d}.png", lab)
    sets = {("2016", "train"): ["bear"], ("2016", "val"): ["cows"],
            ("2017", "train"): ["bear"], ("2017", "val"): ["dogs"]}
    for (year, name), items in sets.items():
        p = root / "ImageSets" / year / f"{name}.txt"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("\n".join(items) + "\n")
    return root
