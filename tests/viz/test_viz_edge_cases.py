"""What other people's runs and indexes may hold: 0/255 masks, non-grey probability PNGs,
soft pseudo-labels, several objects, every shape kind, malformed tables."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import rerun as rr
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image
from viz_fixtures import TASK, TEACH, World, blob, read_rrd

from ivos_bench.errors import IvosError
from ivos_bench.viz import classes as C
from ivos_bench.viz import paths, write_recording
from ivos_bench.viz.log import SequenceTimeline
from ivos_bench.viz.regions_table import ELLIPSE_VERTICES, region_polygons
from ivos_bench.viz.robot_table import log_trajectory_table
from ivos_bench.viz.sequence import ObjectClasses, _apply_lut
from ivos_bench.viz.series import log_scores

RUN = "motadapt-run"


def _seg(value: list) -> np.ndarray:
    return np.frombuffer(blob(value), np.uint16).reshape(24, 32)


def test_single_object_255_mask_means_that_object(world: World, tmp_path: Path) -> None:
    seq_dir = world.run_dir / "predictions" / TEACH
    seq_dir.mkdir(parents=True)
    m = np.zeros((24, 32), np.uint8)
    m[4:10, 4:10] = 255
    Image.fromarray(m, mode="L").save(seq_dir / "000003.png")
    ents = read_rrd(write_recording(world.index, tmp_path / "a.rrd", {"sequence": TEACH},
                                    [world.run_dir]))[0]
    pred = _seg(ents[f"/{TEACH}/runs/{RUN}/prediction"].values("SegmentationImage:buffer")[0])
    assert np.array_equal(pred == C.instance_class_id("bottle2"), m == 255)
    assert set(np.unique(pred).tolist()) == {0, C.instance_class_id("bottle2")}


def test_non_grey_probability_png_is_decoded_and_soft_pseudo_labels_kept(
        world: World, tmp_path: Path) -> None:
    prob_dir = world.run_dir / "probabilities" / TASK / "1"
    for f in prob_dir.glob("*.png"):  # rewrite as 16-bit grey: not the documented format
        v = np.asarray(Image.open(f)).astype(np.uint16) * 257
        Image.fromarray(v).save(f)
    soft = np.linspace(0, 254, 24 * 32).reshape(24, 32).astype(np.uint8)
    Image.fromarray(soft, mode="L").save(world.run_dir / "pseudo_labels" / "bottle2" /
                                         "000000.png")
    ents = read_rrd(write_recording(world.index, tmp_path / "b.rrd", None, [world.run_dir]))[0]
    prob = ents[f"/{TASK}/runs/{RUN}/probability/bottle3"]
    assert prob.frames_with("Image:buffer") == [1, 2]
    assert set(blob(prob.values("Image:buffer")[0])) == {0, 200}  # 200 * 257 -> 200
    hard = ents[f"/{TEACH}/runs/{RUN}/pseudo_labels/bottle2"]
    assert hard.frames_with("SegmentationImage:buffer") == [1]
    soft_rows = ents[f"/{TEACH}/runs/{RUN}/pseudo_labels_soft/bottle2"]
    assert soft_rows.frames_with("Image:buffer") == [0]
    assert blob(soft_rows.values("Image:buffer")[0]) == soft.tobytes()


def test_iou_is_the_frame_mean_over_objects(tmp_path: Path) -> None:
    rec = rr.RecordingStream("t", recording_id="t", send_properties=False)
    rec.save(tmp_path / "s.rrd")
    tl = SequenceTimeline.from_fps(3, 1.0)
    scores = pd.DataFrame({"frame_index": [0, 1, 0, 1], "object_id": [1, 1, 2, 2],
                           "instance": ["mug1", "mug1", None, None],
                           "J": [0.2, 0.4, 0.6, 1.0], "F": [0.1, 0.2, 0.3, 0.4]})
    assert log_scores(rec, paths("v"), tl, "r", scores) == 4
    rec.disconnect()
    ents = read_rrd(tmp_path / "s.rrd")[0]
    assert [v[0] for v in ents["/v/scores/IoU/r"].values("Scalars:scalars")] == \
        pytest.approx([0.4, 0.7])
    assert [v[0] for v in ents["/v/scores/F/r/object2"].values("Scalars:scalars")] == \
        pytest.approx([0.3, 0.4])
    assert ents["/v/scores/J/r/mug1"].values("SeriesLines:names") == [["r mug1"]]


def test_every_shape_kind_becomes_an_outline() -> None:
    rows = pd.DataFrame([
        dict(frame_index=0, region_index=0, shape_kind="circle", points_x=[], points_y=[],
             params=json.dumps({"cx": 5, "cy": 5, "r": 2}), instance="mug1", category="mug",
             role="object", object_id=1),
        dict(frame_index=0, region_index=1, shape_kind="polyline", points_x=[0, 1, 2],
             points_y=[0, 1, 0], params="{}", instance=None, category=None, role="human",
             object_id=2),
        dict(frame_index=0, region_index=2, shape_kind="ellipse", points_x=[], points_y=[],
             params=json.dumps({"cx": 5, "cy": 5, "rx": 3, "ry": 1, "theta": np.pi / 2}),
             instance=None, category=None, role="object", object_id=3),
        dict(frame_index=None, region_index=0, shape_kind="polygon", points_x=[0, 1, 1],
             points_y=[0, 0, 1], params="{}", instance=None, category=None, role=None,
             object_id=None),
    ])
    polys = region_polygons(rows)
    assert list(polys) == [0]
    circle, line, ellipse = polys[0]
    assert circle.strip().shape == (ELLIPSE_VERTICES + 1, 2)
    assert np.allclose(np.hypot(*(circle.points - 5).T), 2)
    assert (circle.label, circle.class_id) == ("mug1 (object)", C.instance_class_id("mug1"))
    assert not line.closed and line.strip().shape == (3, 2)
    assert (line.label, line.class_id) == ("human", C.ROLE_IDS["human"])
    # theta = 90 degrees: the long axis is vertical
    assert np.ptp(ellipse.points[:, 1]) == pytest.approx(6) and \
        np.ptp(ellipse.points[:, 0]) == pytest.approx(2)
    assert ellipse.class_id == 23  # unnamed object 3


def test_malformed_tables_and_runs_are_refused(world: World, tmp_path: Path) -> None:
    rec = rr.RecordingStream("t", recording_id="t", send_properties=False)
    rec.save(tmp_path / "m.rrd")
    tl = SequenceTimeline.from_fps(2, 1.0)
    with pytest.raises(IvosError, match="q<j>"):
        log_trajectory_table(rec, paths("s"), tl, pd.DataFrame({"kind": ["sample"],
                                                                "time_s": [0.0]}))
    with pytest.raises(IvosError, match="lack column"):
        log_scores(rec, paths("s"), tl, "r", pd.DataFrame({"frame_index": [0], "J": [1.0]}))
    rec.disconnect()
    with pytest.raises(IvosError, match="two runs are named"):
        write_recording(world.index, tmp_path / "d.rrd", None, [world.run_dir, world.run_dir])
    (world.run_dir / "run.json").write_text("{not json")
    with pytest.raises(IvosError, match=r"cannot read run\.json"):
        write_recording(world.index, tmp_path / "e.rrd", None, [world.run_dir])


def test_the_view_verb_does_not_import_rerun_or_numpy_at_start_up() -> None:
    code = ("import sys, ivos_bench.cli.view; "
            "print(sorted(m for m in ('rerun', 'numpy', 'pandas') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_a_run_of_another_dataset_or_unknown_frames_is_refused(world: World,
                                                               tmp_path: Path) -> None:
    info = json.loads((world.run_dir / "run.json").read_text())
    info["dataset"] = {"fingerprint": "beef" * 16}
    (world.run_dir / "run.json").write_text(json.dumps(info))
    with pytest.raises(IvosError, match="another dataset") as exc:
        write_recording(world.index, tmp_path / "f.rrd", None, [world.run_dir])
    assert "run.json" in str(exc.value)
    info["dataset"] = {"fingerprint": "f00d"}  # the fake index's: accepted
    (world.run_dir / "run.json").write_text(json.dumps(info))
    scores = pd.read_parquet(world.run_dir / "scores.parquet")
    scores.loc[0, "frame_index"] = 99
    scores.to_parquet(world.run_dir / "scores.parquet")
    with pytest.raises(IvosError, match="frame 99 is not a frame") as exc:
        write_recording(world.index, tmp_path / "g.rrd", None, [world.run_dir])
    assert "scores.parquet" in str(exc.value)
    (world.run_dir / "scores.parquet").unlink()
    stray = world.run_dir / "predictions" / TASK / "frame_0007.png"
    stray.write_bytes((world.run_dir / "predictions" / TASK / "000001.png").read_bytes())
    with pytest.raises(IvosError, match="no frame named 'frame_0007'") as exc:
        write_recording(world.index, tmp_path / "h.rrd", None, [world.run_dir])
    assert str(stray) in str(exc.value)


@st.composite
def _objects_and_labels(draw: st.DrawFn) -> tuple[pd.DataFrame, np.ndarray]:
    n = draw(st.integers(1, 6))
    rows = [dict(object_id=i,
                 instance=draw(st.sampled_from([None, f"mug{i}", f"thing{i}"])),
                 category=draw(st.sampled_from([None, "mug", "widget"])),
                 role=draw(st.sampled_from([None, "object", "human", "distractor"])))
            for i in range(1, n + 1)]
    values = draw(st.lists(st.sampled_from([0, 255, *range(1, n + 1)]), min_size=12,
                           max_size=12))
    return pd.DataFrame(rows), np.array(values, np.uint8).reshape(3, 4)


@settings(deadline=None)  # a loaded 2-core CI machine must not fail on timing
@given(_objects_and_labels())
def test_ground_truth_pixels_take_their_objects_class(case: tuple[pd.DataFrame, np.ndarray]
                                                      ) -> None:
    objects, labels = case
    oc = ObjectClasses(objects)
    got = _apply_lut(oc.lut(void_value=255), labels, "x")
    by_id = {int(r["object_id"]): C.object_class_id(r["instance"], r["category"], r["role"],
                                                    int(r["object_id"]))
             for r in objects.to_dict("records")}
    for v, cid in zip(labels.ravel().tolist(), got.ravel().tolist(), strict=True):
        assert cid == {0: C.BACKGROUND, 255: C.VOID}.get(v, by_id.get(v))


def test_an_unwritable_destination_is_a_located_error(world: World, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(IvosError, match="cannot write the recording") as exc:
        write_recording(world.index, blocker / "x.rrd", None)
    assert str(blocker / "x.rrd") in str(exc.value)
