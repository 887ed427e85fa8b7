"""Writers of the on-disk layouts (docs/data-layout.md) from rendered sequences.

Each writer fills an (empty, temporary) folder; :func:`ivos_bench.synth.generate` wraps
it in :func:`ivos_bench.atomic.atomic_dir`. Files are written plainly here: the whole
folder only becomes visible once complete.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ivos_bench.annotations import Region, Shape, ShapeKind, ViaFile, ViaProject, render_via
from ivos_bench.layouts.fbms_def import DefFile, LabelledFrame, default_penalties, render_def
from ivos_bench.masks import encode_netpbm, encode_palette_png, region_colour
from ivos_bench.png import encode_grey_png
from ivos_bench.progress import progress_bar
from ivos_bench.synth import robot as rb
from ivos_bench.synth.presets import Preset
from ivos_bench.synth.raster import mask_polygon
from ivos_bench.synth.scenes import (
    Frame,
    TaskRender,
    render_davis,
    render_task,
    render_teaching,
)
from ivos_bench.synth.styles import STYLES, WorldStyle
from ivos_bench.synth.world import (
    SEMANTIC_BASE,
    SEMANTIC_COUNT,
    TaskSpec,
    TeachingSpec,
    instance_number,
    plan_davis,
    plan_tasks,
    plan_teaching,
)

#: Robot clock time of frame 0 in robot task sessions, seconds.
ROBOT_START_TIME_S = 10.0


@dataclass
class Counts:
    """What a writer wrote."""

    sequences: int = 0
    frames: int = 0
    annotated_frames: int = 0
    regions: int = 0

    def add(self, frames: int, annotated: int, regions: int) -> None:
        self.sequences += 1
        self.frames += frames
        self.annotated_frames += annotated
        self.regions += regions


def _json(obj: Any) -> str:
    return json.dumps(obj, indent=2, sort_keys=False, ensure_ascii=False) + "\n"


def _put(path: Path, data: bytes | str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        path.write_text(data, encoding="utf-8")
    else:
        path.write_bytes(data)


def _csv(path: Path, rows: np.ndarray, comment: str) -> None:
    lines = [f"# {comment}", "time_s," + ",".join(rb.JOINT_NAMES)]
    lines += [",".join(f"{v:.6f}" for v in row) for row in rows]
    _put(path, "\n".join(lines) + "\n")


def via_project(frames: list[Frame], names: list[str], annotated: list[bool]) -> ViaProject:
    """The VIA project of a session: one file per annotated frame, one polygon region per
    visible annotated object (traced from its exact visible mask)."""
    files, regions = [], []
    for frame, name, ann in zip(frames, names, annotated, strict=True):
        if not ann:
            continue
        files.append(ViaFile(name, len(frame.jpeg)))
        k = 0
        for obj in frame.objects:
            poly = mask_polygon(obj.mask)
            if poly is None:
                continue
            regions.append(Region(name, Shape(ShapeKind.POLYGON, poly), k, {},
                                  obj.category, obj.instance, obj.role))
            k += 1
    return ViaProject(version=2, variant="project", files=files, regions=regions)


def _write_session(root: Path, rel: str, meta: dict[str, Any], frames: list[Frame],
                   annotated: list[bool], via_version: int, via_format: str,
                   counts: Counts) -> None:
    folder = root / rel
    names = [f"{i:06d}.jpg" for i in range(len(frames))]
    for frame, name in zip(frames, names, strict=True):
        _put(folder / "frames" / name, frame.jpeg)
    project = via_project(frames, names, annotated)
    ann_name = "annotations.json" if via_format == "json" else "annotations.csv"
    if ann_name != "annotations.json":
        meta["annotation"] = ann_name
    _put(folder / ann_name, render_via(project, via_version, via_format))
    _put(folder / "session.json", _json(meta))
    counts.add(len(frames), sum(annotated), len(project.regions))


#: Version of what the generator draws: bumped whenever the same preset and seed give a
#: different world (2: one room for every teaching session), so that cached worlds of an
#: older generator are recognised (``generator.world_version`` in dataset.json).
WORLD_VERSION = 2


def style_meta(style: WorldStyle | None) -> dict[str, Any] | None:
    """What a world records of its style: None for a standard one (its bytes stay those of
    the generator before styles); the name alone for a named style, else every field."""
    if style is None or style.is_standard:
        return None
    if STYLES.get(style.name) == style:
        return {"name": style.name}
    return style.as_json()


def _dataset_json(preset: Preset, seed: int, layout: str,
                  style: WorldStyle | None = None) -> str:
    gen: dict[str, Any] = {"tool": "ivos-bench synth", "preset": preset.name, "seed": seed,
                           "layout": layout, "world_version": WORLD_VERSION}
    desc = f"synthetic IVOS world ({preset.name} preset, seed {seed})"
    meta = style_meta(style)
    if meta is not None and style is not None:
        gen["style"] = meta
        desc = f"synthetic IVOS world ({preset.name} preset, seed {seed}, style {style.name})"
    return _json({"layout": "ivos-raw", "layout_version": 1, "name": f"ivos-synth-{preset.name}",
                  "description": desc, "fps": preset.fps, "generator": gen})


def _write_style(root: Path, style: WorldStyle | None) -> None:
    """A non-standard world's ``synth-style.json`` (layouts without a dataset.json)."""
    meta = style_meta(style)
    if meta is not None and style is not None:
        _put(root / "synth-style.json", _json({"style": meta, "fields": style.as_json()}))


def render_teaching_spec(spec: TeachingSpec, preset: Preset, seed: int,
                         style: WorldStyle | None = None) -> list[Frame]:
    """Render one planned teaching session (what every layout writes for it)."""
    h, w = preset.size
    return render_teaching(seed, spec.category, spec.instance, spec.transformation,
                           spec.illumination, preset.teach_frames, h, w, list(spec.distractors),
                           preset.jpeg_quality, style)


def render_task_spec(spec: TaskSpec, preset: Preset, seed: int,
                     style: WorldStyle | None = None) -> TaskRender:
    """Render one planned task session (what every layout writes for it)."""
    h, w = preset.size
    start = ROBOT_START_TIME_S if spec.actor == "robot" else 0.0
    return render_task(seed, spec.task, spec.actor, spec.session, list(spec.objects),
                       spec.manipulated, preset.task_frames, h, w, preset.task_fps, start,
                       preset.jpeg_quality, style)


def task_annotated(preset: Preset) -> list[bool]:
    return [i % preset.task_annotate_every == 0 for i in range(preset.task_frames)]


def write_raw(root: Path, preset: Preset, seed: int, via_version: int = 2,
              via_format: str = "json", progress: bool | None = None,
              style: WorldStyle | None = None) -> Counts:
    """The IVOS raw (curator) layout."""
    counts = Counts()
    h, w = preset.size
    _put(root / "dataset.json", _dataset_json(preset, seed, "raw", style))
    for spec in progress_bar(plan_teaching(preset, seed), desc="teaching", unit="seq",
                             show=progress):
        frames = render_teaching_spec(spec, preset, seed, style)
        meta = {"kind": "teaching", "category": spec.category, "instance": spec.instance,
                "transformation": spec.transformation, "illumination": spec.illumination,
                "fps": preset.fps, "width": w, "height": h, "num_frames": len(frames)}
        _write_session(root, spec.path, meta, frames, [spec.annotated] * len(frames),
                       via_version, via_format, counts)
    for tspec in progress_bar(plan_tasks(preset, seed), desc="tasks", unit="seq", show=progress):
        out = render_task_spec(tspec, preset, seed, style)
        meta = {"kind": "task", "task": tspec.task, "actor": tspec.actor,
                "session": tspec.session, "objects": [i for _, i in tspec.objects],
                "manipulated": tspec.manipulated, "fps": preset.task_fps, "width": w,
                "height": h, "num_frames": len(out.frames)}
        if tspec.actor == "robot":
            meta["start_time_s"] = ROBOT_START_TIME_S
            meta["robot"] = {"model": rb.MODEL, "joint_names": list(rb.JOINT_NAMES),
                             "joint_limits_rad": rb.JOINT_LIMITS.tolist()}
        _write_session(root, tspec.path, meta, out.frames, task_annotated(preset),
                       via_version, via_format, counts)
        if out.waypoints is not None and out.trajectory is not None:
            folder = root / tspec.path
            _csv(folder / "waypoints.csv", out.waypoints,
                 f"{rb.MODEL} kinesthetic-teaching way-points, joint angles in radians")
            _csv(folder / "trajectory.csv", out.trajectory,
                 f"{rb.MODEL} executed joint trajectory at 100 Hz, radians")
    return counts


#: Teaching transformation -> release folder.
RELEASE_FOLDERS = {"translation": "Translation", "scale": "Scale", "planar_rotation": "Rotation"}


def semantic_id(instance: str, category: str) -> int:
    """The release's semantic task id of ``instance`` (bottle 3-6, bowl 7-11, mug 12-18)."""
    k = instance_number(instance) - 1
    if category not in SEMANTIC_BASE or not 0 <= k < SEMANTIC_COUNT[category]:
        raise ValueError(f"{instance} has no IVOS semantic task id")
    return SEMANTIC_BASE[category] + k


def write_release(root: Path, preset: Preset, seed: int,
                  progress: bool | None = None, style: WorldStyle | None = None) -> Counts:
    """The IVOS release layout: Translation/Scale/Rotation from the first illumination's
    translation/scale/planar_rotation sessions (0/255 masks of the taught object), and
    Tasks/<Human|Robot>/... with semantic instance-id masks."""
    counts = Counts()
    _write_style(root, style)
    ill = preset.illuminations[0]
    specs = [s for s in plan_teaching(preset, seed)
             if s.illumination == ill and s.transformation in RELEASE_FOLDERS]
    for spec in progress_bar(specs, desc="teaching", unit="seq", show=progress):
        frames = render_teaching_spec(spec, preset, seed, style)
        base = root / RELEASE_FOLDERS[spec.transformation]
        for i, frame in enumerate(frames):
            _put(base / "Images" / spec.instance / f"{i:06d}.jpg", frame.jpeg)
            if spec.annotated:
                m = np.zeros(frame.image.shape[:2], np.uint8)
                for obj in frame.objects:
                    if obj.role == "object":
                        m[obj.mask] = 255
                _put(base / "Masks" / spec.instance / f"{i:06d}.png",
                     encode_grey_png(m, compact=True))
        counts.add(len(frames), len(frames) if spec.annotated else 0, 0)
    annotated = task_annotated(preset)
    for tspec in progress_bar(plan_tasks(preset, seed), desc="tasks", unit="seq", show=progress):
        out = render_task_spec(tspec, preset, seed, style)
        group = tspec.actor.capitalize()
        name = f"{tspec.task}_{tspec.session}"
        base = root / "Tasks" / group
        for i, frame in enumerate(out.frames):
            _put(base / "Images" / name / f"{i:06d}.jpg", frame.jpeg)
            if annotated[i]:
                m = np.zeros(frame.image.shape[:2], np.uint8)
                for obj in frame.objects:
                    if obj.role in ("object", "distractor"):
                        m[obj.mask] = semantic_id(obj.instance, obj.category)
                _put(base / "Masks_Semantic" / name / f"{i:06d}.png",
                     encode_grey_png(m, compact=True))
        counts.add(len(out.frames), sum(annotated), 0)
    return counts


def write_davis(root: Path, preset: Preset, seed: int, progress: bool | None = None,
                style: WorldStyle | None = None) -> Counts:
    """The DAVIS layout: generic videos with their primary objects' label maps, and
    ImageSets/2016 (one-object videos) and 2017 (all) train/val lists."""
    counts = Counts()
    _write_style(root, style)
    h, w = preset.davis_size
    specs = plan_davis(preset, seed)
    for spec in progress_bar(specs, desc="davis", unit="seq", show=progress):
        frames = render_davis(seed, spec.name, preset.davis_frames, h, w, spec.num_objects,
                              preset.jpeg_quality, style)
        for i, frame in enumerate(frames):
            _put(root / "JPEGImages" / "480p" / spec.name / f"{i:05d}.jpg", frame.jpeg)
            lab = np.zeros((h, w), np.uint8)
            for obj in frame.objects:
                lab[obj.mask] = obj.object_id
            _put(root / "Annotations" / "480p" / spec.name / f"{i:05d}.png",
                 encode_palette_png(lab))
        counts.add(len(frames), len(frames), 0)
    for year, keep in (("2016", lambda s: s.num_objects == 1), ("2017", lambda s: True)):
        for split in ("train", "val"):
            names = [s.name for s in specs if s.split == split and keep(s)]
            _put(root / "ImageSets" / year / f"{split}.txt", "".join(n + "\n" for n in names))
    return counts


#: FBMS set folder of each synthetic DAVIS split.
FBMS_SETS = {"train": "Trainingset", "val": "Testset"}
#: Colour codes (``red * 65536 + green * 256 + blue``) of the PPM regions: white
#: background (region 0), then red, green, blue, as FBMS's colour ground truth has them.
FBMS_COLOURS = (0xFFFFFF, 0xFF0000, 0x00FF00, 0x0000FF)
#: The frame number of a video's first frame in its file names (``<seq>_01.jpg``).
FBMS_FIRST_NUMBER = 1


def fbms_ground_truth(frame: Frame, colour: bool) -> np.ndarray:
    """The FBMS ground-truth image of one frame: grey (H, W) with background 0 and object k
    at ``255 * k // n`` (a PGM), or RGB (H, W, 3) with :data:`FBMS_COLOURS` (a PPM)."""
    h, w = frame.image.shape[:2]
    n = max(len(frame.objects), 1)
    if not colour:
        grey = np.zeros((h, w), np.uint8)
        for obj in frame.objects:
            grey[obj.mask] = 255 * obj.object_id // n
        return grey
    rgb = np.empty((h, w, 3), np.uint8)
    rgb[:] = region_colour(FBMS_COLOURS[0])
    for obj in frame.objects:
        rgb[obj.mask] = region_colour(FBMS_COLOURS[obj.object_id])
    return rgb


def write_fbms(root: Path, preset: Preset, seed: int, progress: bool | None = None,
               style: WorldStyle | None = None) -> Counts:
    """The FBMS-59 layout: the DAVIS-style videos in ``Trainingset/`` (train) and
    ``Testset/`` (val), frames ``<seq>_<NN>.jpg`` numbered from 1, every
    ``task_annotate_every``-th frame labelled in ``GroundTruth/`` (one object: PGM grey
    values; several: PPM colours) with ``<seq>Def.dat`` naming regions and frames."""
    counts = Counts()
    _write_style(root, style)
    h, w = preset.davis_size
    every = preset.task_annotate_every
    for spec in progress_bar(plan_davis(preset, seed), desc="fbms", unit="seq", show=progress):
        frames = render_davis(seed, spec.name, preset.davis_frames, h, w, spec.num_objects,
                              preset.jpeg_quality, style)
        seq = root / FBMS_SETS[spec.split] / spec.name
        colour = spec.num_objects > 1
        ext = "ppm" if colour else "pgm"
        labelled = []
        for i, frame in enumerate(frames):
            stem = f"{spec.name}_{i + FBMS_FIRST_NUMBER:02d}"
            _put(seq / f"{stem}.jpg", frame.jpeg)
            if i % every == 0:
                _put(seq / "GroundTruth" / f"{stem}_gt.{ext}",
                     encode_netpbm(fbms_ground_truth(frame, colour)))
                labelled.append(LabelledFrame(i, f"{stem}_gt.{ext}", f"{stem}.ppm"))
        n = spec.num_objects
        codes = (FBMS_COLOURS[:n + 1] if colour
                 else tuple(255 * k // n for k in range(n + 1)))
        d = DefFile(tuple(codes), default_penalties(n + 1), len(frames), tuple(labelled))
        _put(seq / "GroundTruth" / f"{spec.name}Def.dat", render_def(d))
        counts.add(len(frames), len(labelled), 0)
    return counts


WRITERS: dict[str, Callable[..., Counts]] = {"raw": write_raw, "release": write_release,
                                            "davis": write_davis, "fbms": write_fbms}
