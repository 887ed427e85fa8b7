"""The robot in 3D: the arm of the task sequence drawn by forward kinematics from its
joint samples, read back from the .rrd; the blueprint's 3D view; ``--robot-model``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import rerun as rr
from click.testing import CliRunner
from viz_fixtures import TASK, TEACH, World, blueprint_views, read_rrd

from ivos_bench import cli
from ivos_bench.errors import IvosError
from ivos_bench.trajectory.kinematics import IIWA7, IIWA14, flange_position, joint_positions
from ivos_bench.viz import log_sequence, make_blueprint, paths, write_recording
from ivos_bench.viz.blueprint import sequence_view
from ivos_bench.viz.robot_3d import log_arm, log_arm_table, trail_strips

K = "/" + TASK
T = "/" + TEACH
ARM = f"{K}/robot/arm"
Q = [f"q{j}" for j in range(1, 8)]
IIWA14_LINKS = [0.36, 0, 0.42, 0, 0.40, 0, 0.126]
IIWA7_LINKS = [0.34, 0, 0.40, 0, 0.40, 0, 0.126]


def _kind(world: World, kind: str) -> pd.DataFrame:
    t = world.index.trajectories(sequence=TASK)
    return t[t["kind"] == kind].sort_values("time_s").reset_index(drop=True)


def _strips(rows: Any, component: str = "LineStrips3D:strips") -> list[np.ndarray]:
    """One (P, 3) float32 array per frame: the frame's single strip (or its points)."""
    out = []
    for v in rows.values(component):
        arr = np.asarray(v[0] if component.endswith("strips") else v, dtype=np.float32)
        if component.endswith("strips"):
            assert len(v) == 1  # one strip per frame
        out.append(arr)
    return out


def _links(skeleton: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.diff(skeleton.astype(np.float64), axis=0), axis=1)


@pytest.fixture()
def arm_rrd(world: World, tmp_path: Path) -> tuple[World, dict, Path]:
    out = write_recording(world.index, tmp_path / "arm.rrd")
    return world, read_rrd(out)[0], out


def test_arm_entities_and_one_skeleton_per_sample_frame(arm_rrd: tuple) -> None:
    world, ents, _ = arm_rrd
    assert {f"{ARM}/{part}" for part in ("skeleton", "joints", "flange_trail", "flange_path",
                                         "waypoints", "recorded_path", "base")} | {ARM} \
        == {k for k in ents if k.startswith(ARM)}
    samples = _kind(world, "sample")
    skel = ents[f"{ARM}/skeleton"]
    assert skel.frames_with("LineStrips3D:strips") == samples["frame_index"].tolist()
    assert sorted(t for t in skel.time_ns if t is not None) == \
        [round(t * 1e9) for t in samples["time_s"]]  # the joint plots' and video's stamps
    assert ents[f"{ARM}/joints"].frames_with("Points3D:positions") == [0, 1, 2, 3, 4]
    assert ents[f"{ARM}/flange_trail"].frames_with("LineStrips3D:strips") == [0, 1, 2, 3, 4]
    assert ents[ARM].values("ViewCoordinates:xyz") == [[[3, 5, 1]]]  # right, forward, up
    assert len(ents[f"{ARM}/base"].values("Arrows3D:vectors")[0]) == 3
    assert not any("/robot/arm" in k for k in ents if k.startswith(T))


def test_skeleton_points_are_the_fk_of_the_logged_joint_angles(arm_rrd: tuple) -> None:
    world, ents, _ = arm_rrd
    q = _kind(world, "sample")[Q].to_numpy(np.float64)
    expected = joint_positions(IIWA14, q).astype(np.float32)
    skeletons = _strips(ents[f"{ARM}/skeleton"])
    joints = _strips(ents[f"{ARM}/joints"], "Points3D:positions")
    assert len(skeletons) == len(joints) == len(q) == 5
    for k in range(len(q)):
        np.testing.assert_array_equal(skeletons[k], expected[k])
        np.testing.assert_array_equal(joints[k], expected[k])
        # independent of the FK code: the iiwa 14's link lengths, the base at the origin
        np.testing.assert_allclose(_links(skeletons[k]), IIWA14_LINKS, atol=1e-6)
        np.testing.assert_array_equal(skeletons[k][0], [0, 0, 0])
    # the path travelled so far ends at the current flange
    trails = _strips(ents[f"{ARM}/flange_trail"])
    assert [len(tr) for tr in trails] == [1, 2, 3, 4, 5]
    np.testing.assert_array_equal(trails[-1], expected[:, -1])


def test_way_points_are_labelled_flange_positions(arm_rrd: tuple) -> None:
    world, ents, _ = arm_rrd
    way = _kind(world, "waypoint")
    wp = ents[f"{ARM}/waypoints"]
    assert wp.static == 1 and wp.frames_with("Points3D:positions") == []
    (positions,) = wp.values("Points3D:positions")
    assert len(positions) == len(way) == 3
    np.testing.assert_array_equal(
        np.asarray(positions, np.float32),
        flange_position(IIWA14, way[Q].to_numpy(np.float64)).astype(np.float32))
    assert wp.values("Points3D:labels") == [["wp 0 t=2.00s", "wp 1 t=2.45s", "wp 2 t=2.80s"]]


def test_flange_paths_are_static(arm_rrd: tuple) -> None:
    world, ents, _ = arm_rrd
    path = ents[f"{ARM}/flange_path"]
    assert path.static == 1 and set(path.frame) == {None} and set(path.time_ns) == {None}
    (strips,) = path.values("LineStrips3D:strips")
    q = _kind(world, "sample")[Q].to_numpy(np.float64)
    np.testing.assert_array_equal(np.asarray(strips[0], np.float32),
                                  flange_position(IIWA14, q).astype(np.float32))
    rec = ents[f"{ARM}/recorded_path"]
    assert rec.static == 1 and set(rec.frame) == {None}
    assert len(rec.values("LineStrips3D:strips")[0][0]) == 10  # the recorded rows


def _views(container: Any) -> list[Any]:
    if hasattr(container, "contents") and not hasattr(container, "origin"):
        return [v for c in container.contents for v in _views(c)]
    return [container]


def test_a_sequence_without_trajectories_has_no_arm_and_no_3d_view(world: World,
                                                                   tmp_path: Path) -> None:
    rec = rr.RecordingStream("t", recording_id="t", send_properties=False)
    rec.save(tmp_path / "bp.rrd")
    teach = log_sequence(rec, world.index, TEACH)
    task = log_sequence(rec, world.index, TASK)
    rec.disconnect()
    assert not teach.robot and teach.robot_3d is None
    assert task.robot and task.robot_3d == "KUKA LBR iiwa 14 R820"
    assert not [v for v in _views(sequence_view(teach)) if type(v).__name__ == "Spatial3DView"]
    arm_views = [v for v in _views(sequence_view(task)) if type(v).__name__ == "Spatial3DView"]
    assert [str(v.name) for v in arm_views] == ["robot arm (KUKA LBR iiwa 14 R820)"]
    assert str(arm_views[0].origin) == ARM
    ents = read_rrd(tmp_path / "bp.rrd")[0]
    assert not any(k.startswith(f"{T}/robot") for k in ents)
    make_blueprint([teach, task])  # builds


def test_the_blueprint_in_the_file_has_the_3d_view(arm_rrd: tuple) -> None:
    _, _, out = arm_rrd
    views = blueprint_views(out)
    assert ("3D", "robot arm (KUKA LBR iiwa 14 R820)") in views


def test_iiwa7_changes_the_link_lengths(world: World, tmp_path: Path) -> None:
    out = write_recording(world.index, tmp_path / "i7.rrd", robot_model="iiwa7")
    ents = read_rrd(out)[0]
    for skel in _strips(ents[f"{ARM}/skeleton"]):
        np.testing.assert_allclose(_links(skel), IIWA7_LINKS, atol=1e-6)
    q = _kind(world, "sample")[Q].to_numpy(np.float64)
    np.testing.assert_array_equal(_strips(ents[f"{ARM}/skeleton"])[2],
                                  joint_positions(IIWA7, q).astype(np.float32)[2])
    with pytest.raises(IvosError, match="unknown robot model 'ur5'"):
        write_recording(world.index, tmp_path / "bad.rrd", robot_model="ur5")
    assert not (tmp_path / "bad.rrd").exists()


def test_tables_the_arm_cannot_be_drawn_from(world: World, tmp_path: Path) -> None:
    rec = rr.RecordingStream("t", recording_id="t", send_properties=False)
    rec.save(tmp_path / "t.rrd")
    p = paths(TASK)
    table = world.index.trajectories(sequence=TASK)
    assert log_arm_table(rec, p, None) is None
    assert log_arm_table(rec, p, table[table["kind"] != "sample"]) is None  # no samples
    assert log_arm_table(rec, p, table.drop(columns=["q7"])) is None  # six joints
    nan = table.copy()
    nan.loc[nan["kind"] == "sample", "q3"] = np.nan
    assert log_arm_table(rec, p, nan) is None
    assert log_arm_table(rec, p, table, IIWA7) == "KUKA LBR iiwa 7 R800"
    with pytest.raises(IvosError, match=r"shape \(N, 7\)"):
        log_arm(rec, p, IIWA14, np.zeros(2), None, np.zeros((2, 6)))
    with pytest.raises(IvosError, match="one per pose"):
        log_arm(rec, p, IIWA14, np.zeros(3), None, np.zeros((2, 7)))
    rec.disconnect()


def test_trail_strips_subsample_long_paths() -> None:
    path = np.arange(3000, dtype=np.float64)[:, None] * np.ones((1, 3))
    trails = trail_strips(path, max_points=100)
    assert len(trails) == 3000 and max(len(t) for t in trails) <= 101
    assert trails[0].tolist() == [[0, 0, 0]]
    assert trails[-1][-1].tolist() == [2999] * 3 and trails[-1][:3, 0].tolist() == [0, 30, 60]


def test_cli_view_robot_model(world: World, tmp_path: Path,
                              monkeypatch: pytest.MonkeyPatch) -> None:
    import ivos_bench

    monkeypatch.setattr(ivos_bench, "open_index", lambda path: world.index)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "idx").mkdir()
    res = CliRunner().invoke(cli.cli, ["view", "idx", "--robot-model", "iiwa7",
                                       "--save", "i7.rrd"])
    assert res.exit_code == 0, res.output
    skel = _strips(read_rrd(tmp_path / "i7.rrd")[0][f"{ARM}/skeleton"])[0]
    np.testing.assert_allclose(_links(skel), IIWA7_LINKS, atol=1e-6)
    res = CliRunner().invoke(cli.cli, ["view", "idx", "--robot-model", "KUKA LBR iiwa 14 R820",
                                       "--save", "i14.rrd"])
    assert res.exit_code == 0, res.output
    skel = _strips(read_rrd(tmp_path / "i14.rrd")[0][f"{ARM}/skeleton"])[0]
    np.testing.assert_allclose(_links(skel), IIWA14_LINKS, atol=1e-6)
    res = CliRunner().invoke(cli.cli, ["view", "idx", "--robot-model", "ur5", "--save", "x.rrd"])
    assert res.exit_code == 2
    assert "Invalid value for '--robot-model'" in res.output and "iiwa7" in res.output
    assert not (tmp_path / "x.rrd").exists()
    help_text = CliRunner().invoke(cli.cli, ["view", "--help"]).output
    assert "--robot-model" in help_text and "KUKA LBR iiwa 14" in help_text
