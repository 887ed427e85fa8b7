"""The tiny world on disk: formats, exact ground truth in every layout, determinism."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.interpolate import CubicSpline

from ivos_bench.annotations import read_via
from ivos_bench.annotations.raster import polygon_mask
from ivos_bench.errors import IvosError
from ivos_bench.masks import read_label_png
from ivos_bench.synth import WORLD_VERSION, generate, robot
from ivos_bench.synth.presets import PRESETS
from ivos_bench.synth.scenes import render_davis, robot_camera
from ivos_bench.synth.world import plan_davis, plan_tasks, plan_teaching
from ivos_bench.synth.writers import (
    RELEASE_FOLDERS,
    render_task_spec,
    render_teaching_spec,
    semantic_id,
    task_annotated,
)

TINY = PRESETS["tiny"]


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


def tree_hash(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def _rendered_sessions():  # type: ignore[no-untyped-def]
    for spec in plan_teaching(TINY, 0):
        yield spec.path, render_teaching_spec(spec, TINY, 0), [True] * TINY.teach_frames
    for tspec in plan_tasks(TINY, 0):
        yield tspec.path, render_task_spec(tspec, TINY, 0).frames, task_annotated(TINY)


def test_raw_polygons_rasterize_to_the_rendered_pixels_on_every_frame(tiny_worlds) -> None:
    root = tiny_worlds["raw"]
    h, w = TINY.size
    checked = 0
    for rel, frames, annotated in _rendered_sessions():
        project = read_via(root / rel / "annotations.json")
        names = {f.name for f in project.files}
        for i, (frame, ann) in enumerate(zip(frames, annotated, strict=True)):
            name = f"{i:06d}.jpg"
            assert (name in names) == ann
            if not ann:
                continue
            regions = project.regions_of(name)
            visible = [o for o in frame.objects if o.mask.any()]
            assert len(regions) == len(visible)
            for region, obj in zip(regions, visible, strict=True):
                assert (region.category or "", region.instance or "", region.role) == (
                    obj.category, obj.instance, obj.role)
                got = polygon_mask(region.shape.points, h, w)
                assert iou(got, obj.mask) >= 0.98, (rel, name, region.index)
                checked += 1
    assert checked > 50


def test_raw_world_passes_the_validator_without_errors(tiny_worlds) -> None:
    from ivos_bench.layouts.validate import validate_path

    problems = validate_path(tiny_worlds["raw"])
    assert [p for p in problems if p.severity == "error"] == []
    # bridges and pixel pinch points make outlines touch themselves: warnings by design
    assert {p.code for p in problems} <= {"self-touching"}


def test_release_masks_are_the_rendered_pixels(tiny_worlds) -> None:
    root = tiny_worlds["release"]
    raw = tiny_worlds["raw"]
    for spec in plan_teaching(TINY, 0):
        if spec.illumination != TINY.illuminations[0] or spec.transformation not in RELEASE_FOLDERS:
            continue
        folder = root / RELEASE_FOLDERS[spec.transformation]
        for i, frame in enumerate(render_teaching_spec(spec, TINY, 0)):
            m = np.asarray(Image.open(folder / "Masks" / spec.instance / f"{i:06d}.png"))
            assert set(np.unique(m)) <= {0, 255}
            obj = next(o for o in frame.objects if o.role == "object")
            assert iou(m == 255, obj.mask) >= 0.98
            # the same session is byte-identical in both layouts
            img = folder / "Images" / spec.instance / f"{i:06d}.jpg"
            assert img.read_bytes() == (raw / spec.path / "frames" / f"{i:06d}.jpg").read_bytes()
    for tspec in plan_tasks(TINY, 0):
        out = render_task_spec(tspec, TINY, 0)
        folder = root / "Tasks" / tspec.actor.capitalize()
        name = f"{tspec.task}_{tspec.session}"
        for i, (frame, ann) in enumerate(zip(out.frames, task_annotated(TINY), strict=True)):
            path = folder / "Masks_Semantic" / name / f"{i:06d}.png"
            assert path.exists() == ann
            assert (folder / "Images" / name / f"{i:06d}.jpg").exists()
            if not ann:
                continue
            sem = read_label_png(path)
            for obj in frame.objects:
                if obj.role == "human":
                    continue
                sid = semantic_id(obj.instance, obj.category)
                assert iou(sem == sid, obj.mask) >= 0.98
            assert set(np.unique(sem)) <= {0} | set(range(3, 19))


def test_semantic_ids_follow_the_release_ranges() -> None:
    assert [semantic_id(f"bottle{k}", "bottle") for k in (1, 4)] == [3, 6]
    assert [semantic_id(f"bowl{k}", "bowl") for k in (1, 5)] == [7, 11]
    assert [semantic_id(f"mug{k}", "mug") for k in (1, 7)] == [12, 18]
    with pytest.raises(ValueError):
        semantic_id("bottle5", "bottle")
    with pytest.raises(ValueError):
        semantic_id("apple1", "apple")


def test_davis_label_maps_are_the_rendered_objects(tiny_worlds) -> None:
    root = tiny_worlds["davis"]
    specs = plan_davis(TINY, 0)
    h, w = TINY.davis_size
    for spec in specs:
        frames = render_davis(0, spec.name, TINY.davis_frames, h, w, spec.num_objects)
        for i, frame in enumerate(frames):
            png = root / "Annotations" / "480p" / spec.name / f"{i:05d}.png"
            assert Image.open(png).mode == "P"
            lab = read_label_png(png)
            for obj in frame.objects:
                assert iou(lab == obj.object_id, obj.mask) >= 0.98
            assert lab.max() <= spec.num_objects
            assert (root / "JPEGImages" / "480p" / spec.name / f"{i:05d}.jpg").exists()
    for year in ("2016", "2017"):
        listed = [(root / "ImageSets" / year / f"{s}.txt").read_text().split() for s in
                  ("train", "val")]
        for names, split in zip(listed, ("train", "val"), strict=True):
            want = [s.name for s in specs if s.split == split and
                    (year == "2017" or s.num_objects == 1)]
            assert names == want


def test_raw_metadata_follows_the_layout_doc(tiny_worlds) -> None:
    root = tiny_worlds["raw"]
    ds = json.loads((root / "dataset.json").read_text())
    assert ds["layout"] == "ivos-raw" and ds["layout_version"] == 1
    assert ds["generator"] == {"tool": "ivos-bench synth", "preset": "tiny", "seed": 0,
                               "layout": "raw", "world_version": WORLD_VERSION}
    sessions = sorted(p.parent.relative_to(root) for p in root.rglob("session.json"))
    assert len(sessions) == len(plan_teaching(TINY, 0)) + len(plan_tasks(TINY, 0))
    for rel in sessions:
        meta = json.loads((root / rel / "session.json").read_text())
        parts = rel.parts
        frames = sorted((root / rel / "frames").iterdir())
        assert meta["num_frames"] == len(frames)
        assert [f.name for f in frames] == [f"{i:06d}.jpg" for i in range(len(frames))]
        with Image.open(frames[0]) as im:
            assert im.size == (meta["width"], meta["height"])
        if parts[0] == "teaching":
            assert meta["kind"] == "teaching"
            assert [meta[k] for k in ("category", "instance", "transformation",
                                      "illumination")] == list(parts[1:])
        else:
            assert meta["kind"] == "task"
            assert [meta[k] for k in ("task", "actor", "session")] == list(parts[1:])
            assert meta["manipulated"] in meta["objects"]
            assert all(o.rstrip("0123456789") in ("bottle", "bowl", "mug")
                       for o in meta["objects"])


def _read_joint_csv(path: Path) -> np.ndarray:
    lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    assert lines[0] == "time_s,a1,a2,a3,a4,a5,a6,a7"
    return np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])


def test_robot_trajectory_is_valid_and_drives_the_drawn_object(tiny_worlds) -> None:
    root = tiny_worlds["raw"]
    tspec = next(t for t in plan_tasks(TINY, 0) if t.actor == "robot")
    folder = root / tspec.path
    meta = json.loads((folder / "session.json").read_text())
    limits = np.array(meta["robot"]["joint_limits_rad"])
    assert meta["robot"]["model"] == robot.MODEL and len(meta["robot"]["joint_names"]) == 7
    np.testing.assert_allclose(limits, robot.JOINT_LIMITS)
    for name in ("waypoints.csv", "trajectory.csv"):
        rows = _read_joint_csv(folder / name)
        assert len(rows) >= 2 and np.all(np.diff(rows[:, 0]) > 0)
        assert np.all(rows[:, 1:] >= limits[:, 0]) and np.all(rows[:, 1:] <= limits[:, 1])
    wp = _read_joint_csv(folder / "waypoints.csv")
    # the index's rule: clamped cubic spline through the way-points, held outside them
    spline = CubicSpline(wp[:, 0], wp[:, 1:], axis=0, bc_type="clamped")
    times = meta["start_time_s"] + np.arange(meta["num_frames"]) / meta["fps"]
    q = spline(np.clip(times, wp[0, 0], wp[-1, 0]))
    cam = robot_camera(meta["height"], meta["width"])
    frames = render_task_spec(tspec, TINY, 0).frames
    for qi, frame in zip(q, frames, strict=True):
        pts, _ = robot.forward(qi)
        tip = cam.project(pts)[-1]
        obj = next(o for o in frame.objects if o.role == "object")
        ys, xs = np.nonzero(obj.mask)
        assert np.hypot(xs.mean() + 0.5 - tip[0], ys.mean() + 0.5 - tip[1]) < 0.2 * meta["width"]


def test_same_seed_same_bytes_and_other_seed_differs(tmp_path: Path, tiny_worlds) -> None:
    generate(tmp_path / "again", "tiny", 0, "raw", progress=False)
    assert tree_hash(tmp_path / "again") == tree_hash(tiny_worlds["raw"])
    generate(tmp_path / "other", "tiny", 1, "davis", progress=False)
    assert tree_hash(tmp_path / "other") != tree_hash(tiny_worlds["davis"])


def test_every_via_version_and_format_holds_the_same_regions(tmp_path: Path,
                                                             tiny_worlds) -> None:
    rel = plan_teaching(TINY, 0)[0].path
    ref = read_via(tiny_worlds["raw"] / rel / "annotations.json")
    for version, fmt in ((3, "csv"), (1, "json")):
        out = tmp_path / f"v{version}{fmt}"
        generate(out, "tiny", 0, "raw", via_version=version, via_format=fmt, progress=False)
        meta = json.loads((out / rel / "session.json").read_text())
        name = meta.get("annotation", "annotations.json")
        assert name == f"annotations.{fmt}"
        got = read_via(out / rel / name)
        assert got.version == version
        assert [(r.file, r.role, r.instance or "") for r in got.regions] == [
            (r.file, r.role, r.instance or "") for r in ref.regions]
        for a, b in zip(got.regions, ref.regions, strict=True):
            np.testing.assert_allclose(a.shape.points, b.shape.points)


def test_existing_output_is_refused_and_failures_leave_nothing(tmp_path: Path,
                                                               monkeypatch) -> None:
    out = tmp_path / "world"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(IvosError, match="not empty"):
        generate(out, "tiny", 0, "davis", progress=False)
    assert (out / "keep.txt").read_text() == "mine"

    from ivos_bench.synth import writers

    calls = {"n": 0}
    real = writers.render_davis

    def flaky(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("disk on fire")
        return real(*args, **kwargs)

    monkeypatch.setattr(writers, "render_davis", flaky)
    with pytest.raises(RuntimeError):
        generate(out, "tiny", 0, "davis", force=True, progress=False)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["world"]
    with pytest.raises(IvosError, match="unknown preset"):
        generate(tmp_path / "x", "huge", 0, "raw")


def test_cli_offers_every_preset() -> None:
    from ivos_bench.cli.synth import synth

    preset_option = next(p for p in synth.params if p.name == "preset")
    assert list(preset_option.type.choices) == list(PRESETS)  # type: ignore[attr-defined]
