"""The thin layer: pull one sequence (frames, ground truth, polygons, trajectories) from an
index and each run's layers from its ``RUN_DIR``, and log them with the core functions.

The index is used only through the documented API (docs/ARCHITECTURE.md): ``root``,
``sequences/frames/objects/regions/trajectories(sequence=...)`` and ``mask(seq, frame)``,
so any object with those methods works (tests use a small in-memory one).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import rerun as rr

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.masks import read_label_png
from ivos_bench.png import read_header
from ivos_bench.progress import progress_bar
from ivos_bench.run_folder import (
    PSEUDO_IGNORED_VALUE,
    PSEUDO_NEGATIVE_VALUE,
    PSEUDO_POSITIVE_VALUE,
)
from ivos_bench.storage import AnyPath, StorePath
from ivos_bench.trajectory.kinematics import DEFAULT_MODEL, RobotModel
from ivos_bench.viz import classes as C
from ivos_bench.viz import overlays
from ivos_bench.viz.blueprint import Paths, RunLayout, SequenceLayout, paths
from ivos_bench.viz.compare_log import log_comparisons
from ivos_bench.viz.log import (
    DEFAULT_BATCH,
    SequenceTimeline,
    log_annotation_context,
    log_gap_clears,
    log_images,
    log_polygons,
    log_probabilities,
    log_segmentations,
)
from ivos_bench.viz.regions_table import log_region_table
from ivos_bench.viz.robot_3d import log_arm_table
from ivos_bench.viz.robot_table import log_trajectory_table
from ivos_bench.viz.runs import Run, load_run, read_png
from ivos_bench.viz.series import log_scores

_JPEG_MAGIC = b"\xff\xd8\xff"
#: JPEG quality used when a frame file is not a JPEG and has to be encoded.
JPEG_QUALITY = 90


def frame_jpeg(path: AnyPath, rgb: np.ndarray | None = None) -> bytes:
    """The frame as JPEG bytes: the file's own bytes when it is a JPEG, else the decoded
    image (``rgb``, or the file read with OpenCV) encoded at :data:`JPEG_QUALITY`."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputUnreadable(f"cannot read frame: {exc}", file=path) from exc
    if data[:3] == _JPEG_MAGIC:
        return data
    import cv2

    if rgb is None:
        bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        if bgr is None:
            raise InputUnreadable("cannot decode frame image", file=path)
    else:
        bgr = cv2.cvtColor(np.asarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise IvosError("cannot encode frame as JPEG", file=path)
    return bytes(buf.tobytes())


def _read_bytes(path: AnyPath) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise InputUnreadable(f"cannot read: {exc}", file=path) from exc


def _timeline(frames: pd.DataFrame, fps: float | None) -> SequenceTimeline:
    idx = frames["frame_index"].to_numpy(np.int64)
    times = (frames["timestamp_s"].to_numpy(np.float64) if "timestamp_s" in frames.columns
             else np.full(idx.shape, np.nan))
    if np.any(~np.isfinite(times)):
        if not (fps and fps > 0):
            raise IvosError("frames have no timestamps and the sequence has no fps")
        times = np.where(np.isfinite(times), times, idx / float(fps))
    return SequenceTimeline(idx, times)


class ObjectClasses:
    """Per-sequence object ids (label-map values) -> stable class ids, and each object's
    role there (the legend lists the taught/manipulated objects first)."""

    def __init__(self, objects: pd.DataFrame) -> None:
        self.class_of: dict[int, int] = {}
        self.label_of: dict[int, str] = {}
        self.role_of: dict[int, str] = {}
        self.instances: list[str] = []
        self.categories: list[str] = []
        names_by_role: dict[str, set[str]] = {}
        for row in objects.to_dict("records"):
            oid = int(row["object_id"])
            inst = row.get("instance")
            cat = row.get("category")
            role = row.get("role")
            inst = inst if isinstance(inst, str) and inst else None
            cat = cat if isinstance(cat, str) and cat else None
            self.class_of[oid] = C.object_class_id(inst, cat, role, oid)
            self.label_of[oid] = C.object_label(oid, inst)
            self.role_of[oid] = role if isinstance(role, str) and role else "object"
            if inst:
                self.instances.append(inst)
            if cat:
                self.categories.append(cat)
            name = inst or cat
            if name:
                names_by_role.setdefault(self.role_of[oid], set()).add(name)
        #: Names that are only distractors here (greyed out in the annotation context).
        self.distractors = frozenset(names_by_role.get("distractor", set())
                                     - names_by_role.get("object", set()))

    def class_table(self) -> list[C.ClassInfo]:
        """The annotation context of the sequence (:func:`classes.class_table`)."""
        return C.class_table(self.instances, self.categories, self.distractors)

    def legend_class_ids(self) -> list[int]:
        """Class ids of the objects, taught/manipulated ones first, then humans, the rest."""
        order = {"object": 0, "human": 1}
        oids = sorted(self.class_of, key=lambda o: (order.get(self.role_of[o], 2), o))
        return [self.class_of[o] for o in oids]

    def lut(self, *, void_value: int | None, single_255: bool = False) -> np.ndarray:
        """A uint16 look-up table over uint8 label values. Unknown ids -> FOREGROUND;
        ``void_value`` 255 -> VOID (ground truth) unless ``single_255`` maps 255 to the one
        object of a 0/255 prediction."""
        lut = np.full(256, C.FOREGROUND, dtype=np.uint16)
        lut[0] = C.BACKGROUND
        for oid, cid in self.class_of.items():
            if 0 < oid < 256:
                lut[oid] = cid
        if single_255:
            only = list(self.class_of.values())
            lut[255] = only[0] if len(only) == 1 else C.FOREGROUND
        elif void_value is not None:
            lut[void_value] = C.VOID
        return lut


def _apply_lut(lut: np.ndarray, labels: np.ndarray, where: str) -> np.ndarray:
    labels = np.asarray(labels)
    if labels.ndim != 2:
        raise IvosError(f"expected a 2-D label map, got shape {labels.shape}", file=where)
    if labels.dtype != np.uint8:
        if labels.size and (labels.min() < 0 or labels.max() > 255):
            raise IvosError("label values must be within 0..255", file=where)
        labels = labels.astype(np.uint8)
    return np.take(lut, labels)


def _grey8_png(data: bytes) -> bool:
    """Whether ``data`` is a PNG of 8-bit greyscale (a valid IHDR of bit depth 8, colour
    type 0): then rerun decodes it as it is; anything else is decoded (and refused when
    broken) by :func:`read_png`."""
    try:
        header = read_header(data)
    except ValueError:
        return False
    return header.bit_depth == 8 and header.colour_type == 0


def _by_name(files: dict[str, AnyPath], frame_of: dict[str, int],
             sequence_id: str) -> tuple[list[int], list[AnyPath]]:
    """Frame indices and files, in frame order; a file named after no frame of the
    sequence is an IvosError (the run is of other frames than the index has)."""
    for name, path in files.items():
        if name not in frame_of:
            raise IvosError(f"{sequence_id} has no frame named {name!r} in the index",
                            file=path)
    pairs = sorted(((frame_of[n], p) for n, p in files.items()), key=lambda t: t[0])
    return [f for f, _ in pairs], [p for _, p in pairs]


def _pseudo_map(values: np.ndarray, path: AnyPath) -> np.ndarray | None:
    """Discrete pseudo-label PNG -> class ids; None when it holds other values (soft)."""
    uniq = np.unique(values)
    if not np.isin(uniq, (PSEUDO_NEGATIVE_VALUE, PSEUDO_POSITIVE_VALUE,
                          PSEUDO_IGNORED_VALUE)).all():
        return None
    lut = np.full(256, C.VOID, dtype=np.uint16)
    lut[PSEUDO_NEGATIVE_VALUE] = C.PSEUDO_NEGATIVE
    lut[PSEUDO_POSITIVE_VALUE] = C.PSEUDO_POSITIVE
    return _apply_lut(lut, values, str(path))


GroundTruthOf = Callable[[int], "np.ndarray | None"]


def _run_targets(run: Run, sequence_id: str, objects: ObjectClasses) -> list[int]:
    """The objects a run is judged on in a sequence: those its scores name, else the
    sequence's role ``object`` objects."""
    scores = run.sequence_scores(sequence_id)
    if not scores.empty:
        return sorted({int(o) for o in scores["object_id"]})
    return sorted(o for o, r in objects.role_of.items() if r == "object")


def _log_predictions(rec: rr.RecordingStream, p: Paths, timeline: SequenceTimeline, run: Run,
                     frames: list[int], files: list[AnyPath], objects: ObjectClasses,
                     targets: list[int], gt_of: GroundTruthOf, batch: int) -> bool:
    """Log a run's predictions (fill + outline) and, on annotated frames, its errors
    against the ground truth; returns whether errors were logged."""
    # A 0/255 mask (DAVIS results of one object) means that object; else values are ids.
    lut_ids = objects.lut(void_value=None)
    lut_single = objects.lut(void_value=None, single_255=True)
    only = list(objects.class_of)
    entity, outline, errors = (p.prediction(run.name), p.prediction_outline(run.name),
                               p.errors(run.name))
    labels = {cid: objects.label_of[oid] for oid, cid in objects.class_of.items()}
    error_frames: list[int] = []
    for start in range(0, len(frames), batch):
        chunk_frames = frames[start:start + batch]
        maps, polys, errs, err_frames = [], [], [], []
        for f, path in zip(chunk_frames, files[start:start + batch], strict=True):
            v = read_label_png(path)
            single = v.dtype == np.uint8 and not np.any((v != 0) & (v != 255))
            lut = lut_single if single else lut_ids
            mapped = _apply_lut(lut, v, str(path))
            maps.append(mapped)
            polys.append(overlays.outline_polygons(v if v.dtype == np.uint8 else mapped,
                                                   lut if v.dtype == np.uint8 else None,
                                                   labels))
            gt = gt_of(f)
            if gt is not None and gt.shape == v.shape:
                ids = np.where(v == 255, only[0], v) if single and len(only) == 1 else v
                errs.append(overlays.error_map(gt, ids, targets))
                err_frames.append(f)
        log_segmentations(rec, entity, timeline, chunk_frames, maps, batch=batch,
                          clear_gaps=False)
        log_polygons(rec, outline, timeline, chunk_frames, polys, clear_gaps=False)
        if errs:
            log_segmentations(rec, errors, timeline, err_frames, errs, batch=batch,
                              clear_gaps=False)
            error_frames += err_frames
    log_gap_clears(rec, entity, timeline, frames)
    log_gap_clears(rec, outline, timeline, frames)
    overlays.log_segmentation_style(rec, entity, "prediction")
    overlays.log_outline_style(rec, outline)
    if error_frames:
        log_gap_clears(rec, errors, timeline, error_frames)
        overlays.log_layer_style_and_classes(rec, errors, "errors", C.CORRECT,
                                             C.FALSE_POSITIVE, C.FALSE_NEGATIVE)
    return bool(error_frames)


def _log_run(rec: rr.RecordingStream, p: Paths, timeline: SequenceTimeline, run: Run,
             sequence_id: str, frame_of: dict[str, int], objects: ObjectClasses,
             gt_of: GroundTruthOf, batch: int) -> RunLayout | None:
    layout = RunLayout(run.name)
    pred_frames, pred_files = _by_name(run.prediction_files(sequence_id), frame_of, sequence_id)
    if pred_frames:
        layout.errors = _log_predictions(rec, p, timeline, run, pred_frames, pred_files, objects,
                                         _run_targets(run, sequence_id, objects), gt_of, batch)
        layout.prediction = True
    for oid, files in run.probability_files(sequence_id).items():
        frames, pfiles = _by_name(files, frame_of, sequence_id)
        if frames:
            label = objects.label_of.get(oid, C.object_label(oid, None))
            data = [_read_bytes(f) for f in pfiles]
            if all(_grey8_png(d) for d in data):  # the documented format: log it as it is
                log_images(rec, p.probability(run.name, label), timeline, frames, data,
                           media_type="image/png", batch=batch, clear_gaps=True)
            else:
                log_probabilities(rec, p.probability(run.name, label), timeline, frames,
                                  (read_png(f) for f in pfiles), batch=batch)
            layout.probabilities.append(label)
    for pset in run.pseudo_labels_of(sequence_id):
        frames, pfiles = _by_name(pset.files, frame_of, sequence_id)
        hard: list[tuple[int, np.ndarray]] = []
        soft: list[tuple[int, np.ndarray]] = []
        for f, path in zip(frames, pfiles, strict=True):
            values = read_label_png(path)
            mapped = _pseudo_map(values, path)
            (hard if mapped is not None else soft).append((f, mapped if mapped is not None
                                                           else values))
        unit = rr.escape_entity_path_part(pset.unit_id.replace("/", ":"))
        if hard:
            entity = f"{p.pseudo_labels(run.name)}/{unit}"
            log_segmentations(rec, entity, timeline, [f for f, _ in hard], [m for _, m in hard],
                              batch=batch)
            overlays.log_segmentation_style(rec, entity, "pseudo_labels")
            layout.pseudo_labels = True
        if soft:
            log_probabilities(rec, f"{p.soft_pseudo_labels(run.name)}/{unit}", timeline,
                              [f for f, _ in soft], [m for _, m in soft], batch=batch)
            layout.soft_pseudo_labels = True
    scores = run.sequence_scores(sequence_id)
    if not scores.empty:
        try:
            log_scores(rec, p, timeline, run.name, scores)
        except IvosError as exc:
            raise IvosError(f"{sequence_id}: {exc.message}",
                            file=run.path / "scores.parquet") from exc
        layout.scores = True
    has_any = (layout.prediction or layout.probabilities or layout.pseudo_labels
               or layout.soft_pseudo_labels or layout.scores)
    return layout if has_any else None


def _one_row(df: pd.DataFrame, sequence_id: str) -> dict[str, Any]:
    rows = df[df["sequence_id"] == sequence_id] if "sequence_id" in df.columns else df
    if rows.empty:
        raise IvosError(f"no sequence {sequence_id!r} in the index")
    return dict(rows.iloc[0])


def log_sequence(rec: rr.RecordingStream, idx: Any, sequence_id: str,
                 runs: Sequence[Run | str | Path] = (), *, polygons: bool = True,
                 batch: int = DEFAULT_BATCH, robot_model: str | RobotModel = DEFAULT_MODEL
                 ) -> SequenceLayout:
    """Log one sequence of an index and the given runs' layers of it to ``rec``.

    Logs the frames (JPEG), the ground truth of annotated frames, the VIA polygons, robot
    trajectories where the index has them (joint plots, and the arm of ``robot_model`` in
    3D, :mod:`ivos_bench.viz.robot_3d`), and per run: predictions (fill, outline and, on
    annotated frames, errors), saved probabilities, pseudo-labels (on the teaching
    sequence) and per-frame scores; with two or more runs scored on it, each later run
    compared with the first (:mod:`ivos_bench.viz.compare_log`); a legend. Returns what was
    logged, for :func:`ivos_bench.viz.make_blueprint`.
    """
    seq = _one_row(idx.sequences(sequence=sequence_id), sequence_id)
    frames = idx.frames(sequence=sequence_id)
    frames = frames[frames["sequence_id"] == sequence_id] if "sequence_id" in frames.columns \
        else frames
    frames = frames.sort_values("frame_index", kind="stable").reset_index(drop=True)
    fps = seq.get("fps")
    timeline = _timeline(frames, float(fps) if fps is not None and pd.notna(fps) else None)
    objects = ObjectClasses(idx.objects(sequence=sequence_id))
    p = paths(sequence_id)
    layout = SequenceLayout(sequence_id)
    table = objects.class_table()
    log_annotation_context(rec, p.root, table)
    root = idx.root if isinstance(idx.root, StorePath) else Path(idx.root)
    bar = progress_bar(total=len(frames), desc=sequence_id, unit="frame", leave=False)

    def jpegs() -> Iterator[bytes]:
        for rel in frames["file"]:
            yield frame_jpeg(root / str(rel))
            bar.update(1)
    try:
        log_images(rec, p.image, timeline, frames["frame_index"].to_numpy(np.int64), jpegs(),
                   batch=batch)
    finally:
        bar.close()
    annotated = frames[frames["annotated"].astype(bool)] if "annotated" in frames.columns \
        else frames.iloc[0:0]
    # the runs' error layers compare with these label maps: kept from the one decode below
    decoded: dict[int, np.ndarray] = {}
    void_seen = False
    if len(annotated):
        lut = objects.lut(void_value=255)
        frame_list = annotated["frame_index"].to_numpy(np.int64)

        def gts() -> Iterator[np.ndarray]:
            nonlocal void_seen
            for f in frame_list:
                labels = idx.mask(sequence_id, int(f))
                if runs:
                    decoded[int(f)] = labels
                void_seen = void_seen or bool(np.any(np.asarray(labels) == 255))
                yield _apply_lut(lut, labels, f"{sequence_id} frame {f}")
        log_segmentations(rec, p.ground_truth, timeline, frame_list, gts(), batch=batch)
        overlays.log_segmentation_style(rec, p.ground_truth, "ground_truth")
        layout.ground_truth = True
    if polygons:
        layout.polygons = log_region_table(rec, p, timeline, idx.regions(sequence=sequence_id)) > 0
    trajectories = _trajectories(idx, sequence_id)
    layout.robot = log_trajectory_table(rec, p, timeline, trajectories)
    if layout.robot:
        layout.robot_3d = log_arm_table(rec, p, trajectories, robot_model)
    frame_of = {str(n): int(f) for n, f in zip(frames["name"], frames["frame_index"], strict=True)}
    loaded: list[Run] = []
    for r in runs:
        run = r if isinstance(r, Run) else load_run(r)
        check_run_matches(idx, run)
        loaded.append(run)
        run_layout = _log_run(rec, p, timeline, run, sequence_id, frame_of, objects,
                              decoded.get, batch)
        if run_layout is not None:
            layout.runs.append(run_layout)
    layout.comparisons = log_comparisons(rec, p.root, timeline, loaded, sequence_id, frame_of,
                                         batch=batch)
    if layout.ground_truth or layout.runs:
        overlays.log_legend(rec, p.legend, overlays.legend_rows(
            table, objects.legend_class_ids(),
            predictions=any(r.prediction for r in layout.runs),
            errors=any(r.errors for r in layout.runs),
            pseudo_labels=any(r.pseudo_labels for r in layout.runs), void=void_seen,
            disagreements=[(c.run_a, c.run_b) for c in layout.comparisons if c.disagreement]))
        layout.legend = True
    return layout


def check_run_matches(idx: Any, run: Run) -> None:
    """IvosError when ``run.json`` names another dataset than the index (by fingerprint):
    its frame names and object ids would not mean the same things."""
    theirs = (run.info.get("dataset") or {}).get("fingerprint") \
        if isinstance(run.info.get("dataset"), dict) else None
    ours = getattr(getattr(idx, "info", None), "fingerprint", None)
    if theirs and ours and theirs != ours:
        raise IvosError(f"the run was made on another dataset (fingerprint {theirs[:12]}..., "
                        f"the index has {ours[:12]}...)", file=run.path / "run.json")


def _trajectories(idx: Any, sequence_id: str) -> pd.DataFrame | None:
    getter = getattr(idx, "trajectories", None)
    return None if getter is None else getter(sequence=sequence_id)


def as_runs(runs: Iterable[Run | str | Path]) -> list[Run]:
    """Open each run folder once (so several sequences share one read of scores)."""
    out = [r if isinstance(r, Run) else load_run(r) for r in runs]
    names = [r.name for r in out]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise IvosError(f"two runs are named {', '.join(dupes)}; give the folders distinct names")
    return out
