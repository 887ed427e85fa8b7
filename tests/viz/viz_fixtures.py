"""Fixtures for the viewer tests: a tiny dataset behind an in-memory index that speaks the
documented index API, a RUN_DIR on disk, and a reader that turns an .rrd back into
per-entity rows."""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import cv2
import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from PIL import Image

from ivos_bench.index.selection import Selection, sequence_mask

TEACH = "teaching/bottle/bottle2/translation/indoor"
TASK = "tasks/pouring/robot/s01"
H, W = 24, 32


@dataclass
class Rows:
    """Every row logged at one entity: its timelines and component columns, in time order."""

    frame: list[int | None] = field(default_factory=list)
    time_ns: list[int | None] = field(default_factory=list)
    static: int = 0
    columns: dict[str, list[Any]] = field(default_factory=lambda: defaultdict(list))

    def values(self, component: str) -> list[Any]:
        """The non-null values of a component, ordered by frame (then time)."""
        if component not in self.columns:
            return []
        pairs = [(f if f is not None else -1, t if t is not None else -1, v)
                 for f, t, v in zip(self.frame, self.time_ns, self.columns[component],
                                    strict=True) if v is not None]
        return [v for _, _, v in sorted(pairs, key=lambda x: (x[0], x[1]))]

    def frames_with(self, component: str) -> list[int]:
        if component not in self.columns:
            return []
        return sorted(f for f, v in zip(self.frame, self.columns[component], strict=True)
                      if v is not None and f is not None)


def blob(value: list[Any]) -> bytes:
    """A one-element blob/buffer component value (a list of one list of bytes) as bytes."""
    assert len(value) == 1
    return bytes(value[0])


def read_rrd(path: Path) -> tuple[dict[str, Rows], list[Any], list[Any]]:
    """(entity -> rows of the first recording, recordings, blueprints)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    out: dict[str, Rows] = defaultdict(Rows)
    for chunk in reader.stream().to_chunks():
        rb: pa.RecordBatch = chunk.to_record_batch()
        rows = out[chunk.entity_path]
        if chunk.is_static:
            rows.static += chunk.num_rows
        names = rb.schema.names
        n = rb.num_rows
        frame = rb.column("frame").to_pylist() if "frame" in names else [None] * n
        time = (rb.column("time").cast(pa.int64()).to_pylist() if "time" in names
                else [None] * n)
        comps = [c for c in names if ":" in c]
        before = len(rows.frame)
        rows.frame.extend(frame)
        rows.time_ns.extend(time)
        for c in set(comps) | set(rows.columns):
            col = rows.columns[c]
            col.extend([None] * (before - len(col)))  # a component new to this entity
            col.extend(rb.column(c).to_pylist() if c in comps else [None] * n)
    return dict(out), reader.recordings(), reader.blueprints()


class FakeIndex:
    """The documented index API over DataFrames (docs/ARCHITECTURE.md)."""

    def __init__(self, root: Path, tables: dict[str, pd.DataFrame],
                 masks: dict[tuple[str, int], np.ndarray]) -> None:
        self.root = root
        self.path = root / "index"
        self.info = SimpleNamespace(fingerprint="f00d", name="tiny", layout="raw")
        self._t = tables
        self._masks = masks

    def _sel(self, table: str, sequence: str | None) -> pd.DataFrame:
        df = self._t[table]
        return df[df["sequence_id"] == sequence].reset_index(drop=True) if sequence else df

    def sequences(self, selection: Selection | None = None, sequence: str | None = None,
                  **kw: Any) -> pd.DataFrame:
        df = self._t["sequences"]
        if sequence is not None:
            return df[df["sequence_id"] == sequence].reset_index(drop=True)
        sel = selection or Selection.from_mapping(kw)
        return df[sequence_mask(df, sel)].reset_index(drop=True)

    def frames(self, sequence: str | None = None) -> pd.DataFrame:
        return self._sel("frames", sequence)

    def objects(self, sequence: str | None = None) -> pd.DataFrame:
        return self._sel("objects", sequence)

    def regions(self, sequence: str | None = None) -> pd.DataFrame:
        return self._sel("regions", sequence)

    def trajectories(self, sequence: str | None = None) -> pd.DataFrame:
        return self._sel("trajectories", sequence)

    def mask(self, sequence_id: str, frame_index: int) -> np.ndarray:
        return self._masks[(sequence_id, frame_index)].copy()


def _disk(cx: float, cy: float, r: float) -> np.ndarray:
    yy, xx = np.mgrid[0:H, 0:W]
    return (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r


def _write_palette_png(path: Path, values: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    im = Image.fromarray(values.astype(np.uint8), mode="P")
    im.putpalette([0, 0, 0, 255, 0, 0, 0, 255, 0] + [128] * (256 * 3 - 9))
    im.save(path)


def _write_grey_png(path: Path, values: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(values.astype(np.uint8), mode="L").save(path)


@dataclass
class World:
    index: FakeIndex
    run_dir: Path
    root: Path
    jpeg_bytes: dict[tuple[str, int], bytes]


def _seq_row(sid: str, setting: str, n: int, annotated: int, fps: float, **kw: Any) -> dict:
    base = dict(sequence_id=sid, setting=setting, category=None, instance=None,
                transformation=None, illumination=None, task=None, actor=None, session=None,
                split=None, num_frames=n, num_annotated=annotated, width=W, height=H, fps=fps)
    base.update(kw)
    return base


@pytest.fixture()
def world(tmp_path: Path) -> World:
    """Two sequences (a JPEG teaching video with a gap in its annotations, a PNG robot task
    video with two objects and trajectories) and one run over them."""
    root = tmp_path / "data"
    rng = np.random.default_rng(0)
    frames_rows, masks, jpegs = [], {}, {}
    # Teaching: 4 JPEG frames at 10 fps, annotated 0, 1, 3; bottle2 is object 1.
    for i in range(4):
        rel = f"{TEACH}/frames/{i:06d}.jpg"
        img = rng.integers(0, 255, (H, W, 3), dtype=np.uint8)
        ok, buf = cv2.imencode(".jpg", img)
        assert ok
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(buf.tobytes())
        jpegs[(TEACH, i)] = buf.tobytes()
        ann = i != 2
        frames_rows.append(dict(sequence_id=TEACH, frame_index=i, name=f"{i:06d}", file=rel,
                                timestamp_s=i / 10.0, annotated=ann, width=W, height=H))
        if ann:
            m = _disk(8 + 3 * i, 12, 5).astype(np.uint8)
            m[0, 0] = 255  # a void pixel
            masks[(TEACH, i)] = m
    # Task: 5 PNG frames at 5 fps starting at 2.0 s on the robot clock; objects bottle3 (1)
    # and an anonymous human (2); annotated 1, 2.
    for i in range(5):
        rel = f"{TASK}/frames/{i:06d}.png"
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(root / rel), rng.integers(0, 255, (H, W, 3), dtype=np.uint8))
        ann = i in (1, 2)
        frames_rows.append(dict(sequence_id=TASK, frame_index=i, name=f"{i:06d}", file=rel,
                                timestamp_s=2.0 + i / 5.0, annotated=ann, width=W, height=H))
        if ann:
            m = np.zeros((H, W), np.uint8)
            m[_disk(10, 10, 4)] = 1
            m[_disk(24, 14, 4)] = 2
            masks[(TASK, i)] = m
    sequences = pd.DataFrame([
        _seq_row(TEACH, "teaching", 4, 3, 10.0, category="bottle", instance="bottle2",
                 transformation="translation", illumination="indoor", split="teach"),
        _seq_row(TASK, "task", 5, 2, 5.0, task="pouring", actor="robot", session="s01",
                 split="tasks"),
    ])
    objects = pd.DataFrame([
        dict(sequence_id=TEACH, object_id=1, instance="bottle2", category="bottle", role="object"),
        dict(sequence_id=TASK, object_id=1, instance="bottle3", category="bottle", role="object"),
        dict(sequence_id=TASK, object_id=2, instance=None, category=None, role="human"),
    ])
    regions = pd.DataFrame([
        dict(sequence_id=TEACH, frame_index=0, name="000000", region_index=0, object_id=1,
             shape_kind="polygon", points_x=[2.0, 12.0, 12.0], points_y=[2.0, 2.0, 9.0],
             params=None, category="bottle", instance="bottle2", role="object"),
        dict(sequence_id=TEACH, frame_index=1, name="000001", region_index=0, object_id=1,
             shape_kind="rect", points_x=[], points_y=[],
             params=json.dumps({"x": 1, "y": 2, "width": 4, "height": 3}),
             category="bottle", instance="bottle2", role="object"),
        dict(sequence_id=TEACH, frame_index=1, name="000001", region_index=1, object_id=None,
             shape_kind="point", points_x=[5.0], points_y=[5.0], params=None, category=None,
             instance=None, role="human"),
    ])
    traj = []
    for k, (kind, times) in enumerate((("waypoint", [2.0, 2.45, 2.8]),
                                       ("sample", [2.0 + i / 5.0 for i in range(5)]),
                                       ("recorded", list(np.linspace(2.0, 2.9, 10))))):
        for r, t in enumerate(times):
            row: dict[str, Any] = dict(sequence_id=TASK, kind=kind, row=r,
                                       frame_index=r if kind == "sample" else None,
                                       time_s=float(t), source_line=r + 2)
            for j in range(1, 8):
                row[f"q{j}"] = 0.1 * j + t + k
                row[f"dq{j}"] = 1.0 * j if kind == "sample" else None
                row[f"ddq{j}"] = -1.0 * j if kind == "sample" else None
            traj.append(row)
    tables = dict(sequences=sequences, frames=pd.DataFrame(frames_rows), objects=objects,
                  regions=regions, trajectories=pd.DataFrame(traj))
    index = FakeIndex(root, tables, masks)

    run = tmp_path / "motadapt-run"
    run.mkdir()
    (run / "run.json").write_text(json.dumps({
        "schema": "ivos-bench-run", "schema_version": 1, "status": "complete",
        "segmenter": {"name": "motadapt-2", "spec": "motadapt-2"},
        "units": [{"ordinal": 0, "id": "bottle2", "instance": "bottle2",
                   "teach_sequence_id": TEACH, "teach_frames": [0, 1]}]}))
    for i in (1, 2):  # the task video's scored frames: bottle3 predicted, shifted
        pred = np.zeros((H, W), np.uint8)
        pred[_disk(11, 10, 4)] = 1
        _write_palette_png(run / "predictions" / TASK / f"{i:06d}.png", pred)
        prob = np.zeros((H, W), np.uint8)
        prob[_disk(11, 10, 6)] = 200
        _write_grey_png(run / "probabilities" / TASK / "1" / f"{i:06d}.png", prob)
    for i in (0, 1):  # pseudo-labels of the teaching frames
        pl = np.full((H, W), 255, np.uint8)
        pl[_disk(8 + 3 * i, 12, 3)] = 1
        pl[:, 24:] = 0
        _write_grey_png(run / "pseudo_labels" / "bottle2" / f"{i:06d}.png", pl)
    pd.DataFrame([
        dict(sequence_id=TASK, split="tasks", frame_index=i, name=f"{i:06d}", object_id=1,
             instance="bottle3", J=0.5 + 0.1 * i, F=0.4 + 0.1 * i, F_precision=0.5,
             F_recall=0.5) for i in (1, 2)
    ]).to_parquet(run / "scores.parquet")
    return World(index, run, root, jpegs)


def blueprint_views(path: Path) -> set[tuple[str, str]]:
    """(view kind, display name) of every view in the first blueprint of an .rrd file."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    views = set()
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        rb = chunk.to_record_batch()
        if "ViewBlueprint:display_name" in rb.schema.names:
            kinds = rb.column("ViewBlueprint:class_identifier").to_pylist()
            names = rb.column("ViewBlueprint:display_name").to_pylist()
            views |= {(k[0], n[0]) for k, n in zip(kinds, names, strict=True) if k and n}
    return views


def log_task_and_teaching(world: World, out: Path) -> tuple[Any, Any]:
    """Log the world's task and teaching sequences with its run into ``out``; returns
    their ``SequenceLayout`` s."""
    import rerun as rr

    from ivos_bench.viz import load_run, log_sequence

    rec = rr.RecordingStream("t", recording_id="t", send_properties=False)
    rec.save(out)
    run = load_run(world.run_dir)
    layouts = (log_sequence(rec, world.index, TASK, [run]),
               log_sequence(rec, world.index, TEACH, [run]))
    rec.disconnect()
    return layouts
