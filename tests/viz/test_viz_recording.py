"""A whole recording from an index and a RUN_DIR, read back from the .rrd it writes."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import rerun as rr
from viz_fixtures import TASK, TEACH, World, blob, log_task_and_teaching, read_rrd

from ivos_bench import cli
from ivos_bench.errors import IvosError
from ivos_bench.viz import classes as C
from ivos_bench.viz import default_rrd_name, make_blueprint, write_recording
from ivos_bench.viz.blueprint import paths
from ivos_bench.viz.recording import selection_slug

RUN = "motadapt-run"
T = "/" + TEACH
K = "/" + TASK


def _seg(value: list, h: int = 24, w: int = 32) -> np.ndarray:
    return np.frombuffer(blob(value), np.uint16).reshape(h, w)


@pytest.fixture()
def recorded(world: World, tmp_path: Path) -> tuple[World, dict, list, list]:
    out = write_recording(world.index, tmp_path / "out" / "all.rrd", None, [world.run_dir])
    assert out == tmp_path / "out" / "all.rrd"
    assert [p.name for p in out.parent.iterdir()] == ["all.rrd"]  # no temp file left
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask
    ents, recs, bps = read_rrd(out)
    return world, ents, recs, bps


def test_frames_are_the_original_jpeg_bytes_on_both_timelines(recorded: tuple) -> None:
    world, ents, _, _ = recorded
    img = ents[f"{T}/image"]
    assert img.frames_with("EncodedImage:blob") == [0, 1, 2, 3]
    assert [blob(v) for v in img.values("EncodedImage:blob")] == \
        [world.jpeg_bytes[(TEACH, i)] for i in range(4)]
    assert img.time_ns == [round(f / 10.0 * 1e9) for f in img.frame if f is not None]
    # PNG frames are encoded to JPEG, at the robot-clock timestamps
    task = ents[f"{K}/image"]
    jpgs = [blob(v) for v in task.values("EncodedImage:blob")]
    assert all(j[:3] == b"\xff\xd8\xff" for j in jpgs)
    assert set(task.values("EncodedImage:media_type")[0]) == {"image/jpeg"}
    decoded = cv2.imdecode(np.frombuffer(jpgs[0], np.uint8), cv2.IMREAD_COLOR)
    assert decoded is not None and decoded.shape == (24, 32, 3)
    assert sorted(task.time_ns) == [round((2.0 + i / 5.0) * 1e9) for i in range(5)]


def test_ground_truth_uses_stable_class_ids_and_clears_unannotated_frames(recorded: tuple
                                                                          ) -> None:
    world, ents, _, _ = recorded
    gt = ents[f"{T}/ground_truth"]
    assert gt.frames_with("SegmentationImage:buffer") == [0, 1, 3]
    assert gt.frames_with("Clear:is_recursive") == [2]
    first = _seg(gt.values("SegmentationImage:buffer")[0])
    source = world.index.mask(TEACH, 0)
    assert first[0, 0] == C.VOID
    assert np.array_equal(first[1:] == C.instance_class_id("bottle2"), source[1:] == 1)
    task = _seg(ents[f"{K}/ground_truth"].values("SegmentationImage:buffer")[0])
    src = world.index.mask(TASK, 1)
    assert set(np.unique(task).tolist()) == {0, C.instance_class_id("bottle3"), C.ROLE_IDS["human"]}
    assert np.array_equal(task == C.ROLE_IDS["human"], src == 2)
    # Each sequence carries its own context; the same instance keeps its id everywhere.
    ctx = ents[K].values("AnnotationContext:context")[0][0]
    labels = {c["class_id"]: c["class_description"]["info"]["label"] for c in ctx}
    assert labels[C.instance_class_id("bottle3")] == "bottle3"
    assert labels[C.ROLE_IDS["human"]] == "human"


def test_polygons_are_labelled_outlines_of_their_frames(recorded: tuple) -> None:
    _, ents, _, _ = recorded
    poly = ents[f"{T}/polygons"]
    assert poly.frames_with("LineStrips2D:strips") == [0, 1]
    assert poly.frames_with("Clear:is_recursive") == [2]
    strips = poly.values("LineStrips2D:strips")
    assert strips[0] == [[[2.0, 2.0], [12.0, 2.0], [12.0, 9.0], [2.0, 2.0]]]
    assert strips[1] == [[[1.0, 2.0], [5.0, 2.0], [5.0, 5.0], [1.0, 5.0], [1.0, 2.0]]]  # rect
    assert poly.values("LineStrips2D:labels") == [["bottle2 (object)"], ["bottle2 (object)"]]
    assert poly.values("LineStrips2D:class_ids")[0] == [C.instance_class_id("bottle2")]


def test_run_predictions_probabilities_pseudo_labels_and_scores(recorded: tuple) -> None:
    world, ents, _, _ = recorded
    pred = ents[f"{K}/runs/{RUN}/prediction"]
    assert pred.frames_with("SegmentationImage:buffer") == [1, 2]
    assert pred.frames_with("Clear:is_recursive") == [3]
    p = _seg(pred.values("SegmentationImage:buffer")[0])
    assert set(np.unique(p).tolist()) == {0, C.instance_class_id("bottle3")}
    prob = ents[f"{K}/runs/{RUN}/probability/bottle3"]
    assert prob.frames_with("EncodedImage:blob") == [1, 2]  # the 8-bit grey PNGs, as saved
    png = blob(prob.values("EncodedImage:blob")[0])
    assert png == (world.run_dir / "probabilities" / TASK / "1" / "000001.png").read_bytes()
    assert prob.values("EncodedImage:media_type")[0] == ["image/png"]
    decoded = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_UNCHANGED)
    assert decoded is not None and set(np.unique(decoded).tolist()) == {0, 200}
    assert prob.frames_with("Clear:is_recursive") == [3]
    pl = ents[f"{T}/runs/{RUN}/pseudo_labels/bottle2"]
    assert pl.frames_with("SegmentationImage:buffer") == [0, 1]
    labels = _seg(pl.values("SegmentationImage:buffer")[0])
    assert set(np.unique(labels).tolist()) == {C.PSEUDO_NEGATIVE, C.PSEUDO_POSITIVE, C.VOID}
    assert (labels[:, 24:] == C.PSEUDO_NEGATIVE).all()
    j = ents[f"{K}/scores/J/{RUN}/bottle3"]
    assert j.frames_with("Scalars:scalars") == [1, 2]
    assert [v[0] for v in j.values("Scalars:scalars")] == pytest.approx([0.6, 0.7])
    f = ents[f"{K}/scores/F/{RUN}/bottle3"]
    assert [v[0] for v in f.values("Scalars:scalars")] == pytest.approx([0.5, 0.6])
    iou = ents[f"{K}/scores/IoU/{RUN}"]
    assert [v[0] for v in iou.values("Scalars:scalars")] == pytest.approx([0.6, 0.7])
    assert iou.values("SeriesLines:names") == [[f"{RUN} IoU"]]
    # nothing of the run where it has nothing
    assert not any(k.startswith(f"{T}/runs/{RUN}/prediction") for k in ents)


def test_robot_profiles_waypoints_and_recorded_trajectory(recorded: tuple) -> None:
    _, ents, _, _ = recorded
    pos = ents[f"{K}/robot/position/a3"]
    assert pos.frames_with("Scalars:scalars") == [0, 1, 2, 3, 4]
    assert [v[0] for v in pos.values("Scalars:scalars")] == \
        pytest.approx([0.3 + 2.0 + i / 5.0 + 1 for i in range(5)])
    vel = ents[f"{K}/robot/velocity/a7"].values("Scalars:scalars")
    assert [v[0] for v in vel] == [7.0] * 5
    acc = ents[f"{K}/robot/acceleration/a2"].values("Scalars:scalars")
    assert [v[0] for v in acc] == [-2.0] * 5
    wp = ents[f"{K}/robot/waypoints/a1"]
    # way-points at 2.0, 2.45, 2.8 s sit on the nearest frames (at 2.0 + i/5 s): 0, 2, 4
    assert wp.frames_with("Scalars:scalars") == [0, 2, 4]
    assert sorted(t for t in wp.time_ns if t is not None) == [2_000_000_000, 2_450_000_000,
                                                              2_800_000_000]
    assert wp.values("SeriesPoints:markers") == [[rr.components.MarkerShape.Diamond.value]]
    ex = ents[f"{K}/robot/recorded/a1"]
    assert ex.frames_with("Scalars:scalars") == []  # on the time timeline only
    assert len([t for t in ex.time_ns if t is not None]) == 10
    assert not any("/robot/" in k for k in ents if k.startswith(T))


def test_recording_has_a_blueprint_and_a_stable_recording_id(recorded: tuple,
                                                             tmp_path: Path) -> None:
    world, _, recs, bps = recorded
    assert len(recs) == 1 and len(bps) == 1
    from rerun.chunk import RrdReader

    views = set()
    for chunk in RrdReader(tmp_path / "out" / "all.rrd").stream(store=bps[0]).to_chunks():
        rb = chunk.to_record_batch()
        if "ViewBlueprint:display_name" in rb.schema.names:
            kinds = rb.column("ViewBlueprint:class_identifier").to_pylist()
            names = rb.column("ViewBlueprint:display_name").to_pylist()
            views |= {(k[0], n[0]) for k, n in zip(kinds, names, strict=True) if k and n}
    assert {("2D", "ground truth"), ("2D", f"{RUN}: prediction"),
            ("2D", f"{RUN}: pseudo-labels"), ("TimeSeries", "IoU"),
            ("TimeSeries", "joint velocity [rad/s]")} <= views
    again = write_recording(world.index, tmp_path / "again.rrd", None, [world.run_dir])
    assert read_rrd(again)[1][0].recording_id == recs[0].recording_id


def test_blueprint_lays_out_image_views_and_time_series(world: World, tmp_path: Path) -> None:
    lay_task, lay_teach = log_task_and_teaching(world, tmp_path / "bp.rrd")
    assert lay_task.robot and lay_task.ground_truth and not lay_task.polygons
    assert [(r.name, r.prediction, r.probabilities, r.scores, r.pseudo_labels)
            for r in lay_task.runs] == [(RUN, True, ["bottle3"], True, False)]
    assert lay_teach.polygons and [r.pseudo_labels for r in lay_teach.runs] == [True]
    root: Any = make_blueprint([lay_task, lay_teach]).root_container
    assert type(root).__name__ == "Tabs"
    task_view = next(iter(root.contents))
    images, scores, robot = task_view.contents
    views, legend = images.contents  # the image views, then the legend in a narrow column
    assert str(legend.name) == "legend"
    names = [str(v.name) for v in views.contents]
    assert names == ["ground truth", f"{RUN}: prediction", f"{RUN}: errors",
                     f"{RUN}: probability bottle3"]
    prediction = list(views.contents)[1]
    assert {str(c) for c in prediction.contents} >= {
        f"{paths(TASK).prediction(RUN)}", f"{paths(TASK).prediction_outline(RUN)}"}
    assert [str(v.name) for v in scores.contents] == ["J", "F", "IoU"]
    assert [str(v.name) for v in robot.contents] == [  # the arm in 3D beside the joint plots
        "robot arm (KUKA LBR iiwa 14 R820)", "joint position [rad]", "joint velocity [rad/s]",
        "joint acceleration [rad/s²]"]


def test_selection_picks_sequences_and_names_the_default_file(world: World,
                                                              tmp_path: Path) -> None:
    out = write_recording(world.index, tmp_path / "b.rrd", {"instance": "bottle2"},
                          [world.run_dir])
    ents = read_rrd(out)[0]
    assert any(k.startswith(T) for k in ents) and not any(k.startswith(K) for k in ents)
    assert default_rrd_name({"instance": "bottle2"}) == "ivos-view-instance-bottle2.rrd"
    assert selection_slug({"split": ["scale", "rotation"], "task": "a/b"}) == \
        "split-scale+rotation_task-a-b"
    assert default_rrd_name(None) == "ivos-view-all.rrd"
    with pytest.raises(IvosError, match="no sequence in the selection"):
        write_recording(world.index, tmp_path / "c.rrd", {"instance": "nothing9"})
    assert not (tmp_path / "c.rrd").exists()


def test_bad_run_folder_and_bad_pngs_are_located_errors(world: World, tmp_path: Path) -> None:
    with pytest.raises(IvosError, match=r"no run\.json"):
        write_recording(world.index, tmp_path / "x.rrd", None, [tmp_path])
    bad = next((world.run_dir / "predictions" / TASK).glob("*.png"))
    bad.write_bytes(b"not a png")
    with pytest.raises(IvosError, match=str(bad.name)):
        write_recording(world.index, tmp_path / "y.rrd", None, [world.run_dir])
    assert not list(tmp_path.glob("*.rrd")) and not list(tmp_path.glob(".*.tmp"))


def test_cli_view_saves_a_recording_named_after_the_selection(
        world: World, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    import ivos_bench

    monkeypatch.setattr(ivos_bench, "open_index", lambda path: world.index)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "idx").mkdir()
    with pytest.raises(SystemExit) as exc:
        cli.main(["view", "idx", "--instance", "bottle2", "--run", str(world.run_dir)])
    assert exc.value.code == 0
    out = tmp_path / "ivos-view-instance-bottle2.rrd"
    assert out.is_file()
    assert "wrote ivos-view-instance-bottle2.rrd" in capsys.readouterr().out
    assert f"{T}/runs/{RUN}/pseudo_labels/bottle2" in read_rrd(out)[0]
    with pytest.raises(SystemExit) as exc:
        cli.main(["view", "idx", "--save", "a.rrd", "--serve"])
    assert exc.value.code == 2
    assert "at most one of" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # headless: --spawn is refused, with the way out
        cli.main(["view", "idx", "--spawn"])
    assert exc.value.code == 1
    assert "use --save FILE.rrd or --serve" in capsys.readouterr().err
