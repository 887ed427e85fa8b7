"""The viewer on real indexes built by ``ivos_bench.index.build_index`` from the documented
layouts (raw with VIA polygons and robot way-points; DAVIS palette masks)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from viz_fixtures import blob, read_rrd

sys.path.insert(0, str(Path(__file__).parents[1] / "layouts"))

from ivos_layout_builders import make_davis, make_raw

from ivos_bench import open_index
from ivos_bench.index.build import build_index
from ivos_bench.viz import classes as C
from ivos_bench.viz import write_recording

TASK = "tasks/pouring/robot/s01"


@pytest.fixture(scope="module")
def raw_rrd(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("viz-raw")
    build_index(make_raw(d / "ds"), d / "idx", progress=False)
    out = write_recording(d / "idx", d / "raw.rrd", {"setting": "task"})
    return d / "idx", out


def test_raw_task_has_frames_ground_truth_polygons_and_robot(raw_rrd: tuple[Path, Path]) -> None:
    idx_path, out = raw_rrd
    idx = open_index(idx_path)
    ents = read_rrd(out)[0]
    root = "/" + TASK
    frames = idx.frames(sequence=TASK)
    img = ents[f"{root}/image"]
    assert img.frames_with("EncodedImage:blob") == frames["frame_index"].tolist()
    first = (idx.root / frames["file"].iloc[0]).read_bytes()
    assert blob(img.values("EncodedImage:blob")[0]) == first
    # time = start_time_s + i / fps
    times = sorted(t for t in img.time_ns if t is not None)
    assert times == [round((0.05 + i / 10.0) * 1e9) for i in range(len(frames))]
    gt = ents[f"{root}/ground_truth"]
    annotated = frames.loc[frames["annotated"], "frame_index"].tolist()
    assert gt.frames_with("SegmentationImage:buffer") == annotated
    h, w = int(frames["height"].iloc[0]), int(frames["width"].iloc[0])
    seg = np.frombuffer(blob(gt.values("SegmentationImage:buffer")[0]), np.uint16).reshape(h, w)
    labels = idx.mask(TASK, annotated[0])
    objs = idx.objects(sequence=TASK)
    for row in objs.itertuples():
        want = C.object_class_id(row.instance, row.category, row.role)
        assert np.array_equal(seg == want, labels == row.object_id)
    poly = ents[f"{root}/polygons"]
    assert poly.frames_with("LineStrips2D:strips") == annotated
    assert sorted(poly.values("LineStrips2D:labels")[0]) == \
        ["bottle1 (object)", "human", "mug1 (distractor)"]
    wp = ents[f"{root}/robot/waypoints/a1"]
    traj = idx.trajectories(sequence=TASK)
    wpt = traj[traj["kind"] == "waypoint"].sort_values("row")
    assert [v[0] for v in wp.values("Scalars:scalars")] == pytest.approx(wpt["q1"].tolist())
    pos = ents[f"{root}/robot/position/a7"]
    assert pos.frames_with("Scalars:scalars") == frames["frame_index"].tolist()
    samples = traj[traj["kind"] == "sample"].sort_values("frame_index")
    vel = ents[f"{root}/robot/velocity/a1"].values("Scalars:scalars")
    assert [v[0] for v in vel] == pytest.approx(samples["dq1"].tolist())
    acc = ents[f"{root}/robot/acceleration/a4"].values("Scalars:scalars")
    assert [v[0] for v in acc] == pytest.approx(samples["ddq4"].tolist())
    assert f"{root}/robot/recorded/a1" in ents


def test_davis_void_and_object_ids(tmp_path: Path) -> None:
    build_index(make_davis(tmp_path / "ds"), tmp_path / "idx", progress=False)
    out = write_recording(tmp_path / "idx", tmp_path / "d.rrd", {"sequence": "dogs"})
    idx = open_index(tmp_path / "idx")
    ents = read_rrd(out)[0]
    assert not any(k.startswith("/bear") for k in ents)
    gt = ents["/dogs/ground_truth"]
    labels = idx.mask("dogs", 0)
    h, w = labels.shape
    seg = np.frombuffer(blob(gt.values("SegmentationImage:buffer")[0]), np.uint16).reshape(h, w)
    assert np.array_equal(seg == C.VOID, labels == 255)
    assert np.array_equal(seg == C.BACKGROUND, labels == 0)
    # DAVIS objects have no names: each label value keeps its own class (object 1, 2)
    objs = idx.objects(sequence="dogs")
    assert len(objs) == 2
    for oid in objs["object_id"]:
        assert np.array_equal(seg == 20 + int(oid), labels == oid)
    ctx = ents["/dogs"].values("AnnotationContext:context")[0][0]
    labels_of = {c["class_id"]: c["class_description"]["info"]["label"] for c in ctx}
    assert labels_of[21] == "object 1" and labels_of[22] == "object 2"


def test_a_harness_run_shows_predictions_probabilities_pseudo_labels_and_scores(
        raw_rrd: tuple[Path, Path], tmp_path: Path) -> None:
    from ivos_bench.harness.runner import run_segmenter

    idx_path, _ = raw_rrd
    plugin = Path(__file__).with_name("viz_plugin.py")
    run = tmp_path / "blob-run"
    result = run_segmenter(idx_path, f"{plugin}:Blob", "hri", run, selection=None,
                           save_probabilities=True, save_pseudo_labels=True, progress=False)
    assert result.ok
    info = json.loads((run / "run.json").read_text())
    unit = next(u for u in info["units"] if u["instance"] == "bottle1")
    out = write_recording(idx_path, tmp_path / "run.rrd", {"instance": "bottle1"}, [run])
    ents = read_rrd(out)[0]
    idx = open_index(idx_path)
    teach = "/" + unit["teach_sequence_id"]
    pl = ents[f"{teach}/runs/blob-run/pseudo_labels/bottle1"]
    assert pl.frames_with("SegmentationImage:buffer") == unit["teach_frames"]
    scores = pd.read_parquet(run / "scores.parquet")
    for ev in unit["evaluations"]:
        seq = ev["sequence_id"]
        if not seq.startswith("teaching/"):
            continue
        root = "/" + seq
        mine = scores[scores["sequence_id"] == seq].sort_values("frame_index")
        pred = ents[f"{root}/runs/blob-run/prediction"]
        assert pred.frames_with("SegmentationImage:buffer") == mine["frame_index"].tolist()
        frames = idx.frames(sequence=seq)
        h, w = int(frames["height"].iloc[0]), int(frames["width"].iloc[0])
        seg = np.frombuffer(blob(pred.values("SegmentationImage:buffer")[0]),
                            np.uint16).reshape(h, w)
        assert set(np.unique(seg).tolist()) <= {0, C.instance_class_id("bottle1")}
        assert seg[h // 2, w // 2] == C.instance_class_id("bottle1")
        prob = ents[f"{root}/runs/blob-run/probability/bottle1"]
        assert prob.frames_with("EncodedImage:blob") == mine["frame_index"].tolist()
        j = ents[f"{root}/scores/J/blob-run/bottle1"].values("Scalars:scalars")
        assert [v[0] for v in j] == pytest.approx(mine["J"].tolist())


def test_run_sequences_follow_a_taught_instance_into_the_task_video(
        raw_rrd: tuple[Path, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ivos_bench import cli
    from ivos_bench.harness.runner import run_segmenter

    idx_path, _ = raw_rrd
    plugin = Path(__file__).with_name("viz_plugin.py")
    run = tmp_path / "mot"
    assert run_segmenter(idx_path, f"{plugin}:Blob", "hri", run, selection={"instance": "bottle1"},
                         save_pseudo_labels=True, progress=False).ok
    info = json.loads((run / "run.json").read_text())
    covered = set(info["sequences"]) | {u["teach_sequence_id"] for u in info["units"]}
    assert TASK in covered
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        cli.main(["view", str(idx_path), "--run", str(run), "--run-sequences"])
    assert exc.value.code == 0
    ents = read_rrd(tmp_path / "ivos-view-runs-mot.rrd")[0]
    logged = {k.split("/image")[0].lstrip("/") for k in ents if k.endswith("/image")}
    assert logged == covered
    assert f"/{TASK}/runs/mot/prediction" in ents
