"""Forward kinematics of the LBR iiwa arms: known poses, the DH product written out per
pose, link lengths for random angles, the model registry, and synth's robot on top."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ivos_bench.errors import IvosError
from ivos_bench.trajectory.kinematics import (
    DEFAULT_MODEL,
    IIWA7,
    IIWA14,
    MODELS,
    RobotModel,
    flange_pose,
    flange_position,
    frame_transforms,
    joint_positions,
    model_names,
    robot_model,
    tool_position,
)
from ivos_bench.vocab import ROBOT_MODEL_ALIASES, ROBOT_MODELS

PI = np.pi
ANGLES = arrays(np.float64, (7,), elements=st.floats(-2 * PI, 2 * PI, allow_nan=False))
POSES = st.integers(1, 6).flatmap(
    lambda n: arrays(np.float64, (n, 7), elements=st.floats(-2 * PI, 2 * PI, allow_nan=False)))


def _q(**joints: float) -> np.ndarray:
    """One pose (1, 7): ``a2=pi/2`` sets joint A2, the others are 0."""
    q = np.zeros((1, 7))
    for name, value in joints.items():
        q[0, int(name[1:]) - 1] = value
    return q


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """The standard DH link transform Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha),
    written as the product of its four elementary matrices."""
    ct, st_, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    rot_z = np.array([[ct, -st_, 0, 0], [st_, ct, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    trans_z = np.eye(4)
    trans_z[2, 3] = d
    trans_x = np.eye(4)
    trans_x[0, 3] = a
    rot_x = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
    return rot_z @ trans_z @ trans_x @ rot_x


def _reference_points(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """(8, 3) frame origins of one pose by a plain loop of 4x4 products."""
    t = np.eye(4)
    pts = [t[:3, 3].copy()]
    for i in range(7):
        t = t @ _dh(q[i], model.d[i], model.a[i], model.alpha[i])
        pts.append(t[:3, 3].copy())
    return np.array(pts)


def test_q_zero_is_a_straight_vertical_arm() -> None:
    pts = joint_positions(IIWA14, np.zeros((1, 7)))
    assert pts.shape == (1, 8, 3)
    np.testing.assert_allclose(pts[0, :, :2], 0.0, atol=1e-15)
    np.testing.assert_allclose(pts[0, :, 2], [0, 0.36, 0.36, 0.78, 0.78, 1.18, 1.18, 1.306],
                               atol=1e-12)
    np.testing.assert_allclose(flange_position(IIWA14, np.zeros((1, 7))), [[0, 0, 1.306]],
                               atol=1e-12)
    np.testing.assert_allclose(flange_position(IIWA7, np.zeros((1, 7))), [[0, 0, 1.266]],
                               atol=1e-12)
    assert IIWA14.length == pytest.approx(1.306) and IIWA7.length == pytest.approx(1.266)


def test_a2_puts_the_upper_arm_horizontal() -> None:
    pts = joint_positions(IIWA14, _q(a2=PI / 2))[0]
    np.testing.assert_allclose(pts[3], [0.42, 0, 0.36], atol=1e-12)  # elbow
    np.testing.assert_allclose(pts[7], [0.946, 0, 0.36], atol=1e-12)  # flange
    # A1 turns that about the vertical
    for a1 in (PI / 2, -PI / 3, 2.0):
        flange = flange_position(IIWA14, _q(a1=a1, a2=PI / 2))[0]
        np.testing.assert_allclose(flange, [0.946 * np.cos(a1), 0.946 * np.sin(a1), 0.36],
                                   atol=1e-12)


def test_a4_bends_the_elbow() -> None:
    # alone: the forearm turns about -y, to -x
    np.testing.assert_allclose(flange_position(IIWA14, _q(a4=PI / 2))[0], [-0.526, 0, 0.78],
                               atol=1e-12)
    # upper arm along +x, elbow at a right angle: the forearm points up again
    pts = joint_positions(IIWA14, _q(a2=PI / 2, a4=PI / 2))[0]
    np.testing.assert_allclose(pts[5], [0.42, 0, 0.76], atol=1e-12)  # wrist
    np.testing.assert_allclose(pts[7], [0.42, 0, 0.886], atol=1e-12)
    # A3, A5 and A7 turn about the links they sit on: nothing moves on a straight arm
    np.testing.assert_allclose(joint_positions(IIWA14, _q(a3=1.0, a5=-0.7, a7=2.5)),
                               joint_positions(IIWA14, np.zeros((1, 7))), atol=1e-12)


def test_a6_bends_the_wrist_and_the_tool_follows_the_flange_axis() -> None:
    q = _q(a6=PI / 2)
    pts = joint_positions(IIWA14, q)[0]
    np.testing.assert_allclose(pts[5], [0, 0, 1.18], atol=1e-12)
    assert abs(pts[7, 2] - 1.18) < 1e-12 and abs(np.hypot(pts[7, 0], pts[7, 1]) - 0.126) < 1e-12
    z = flange_pose(IIWA14, q)[0, :3, 2]
    np.testing.assert_allclose(tool_position(IIWA14, q, 0.16)[0], pts[7] + 0.16 * z)
    np.testing.assert_allclose(tool_position(IIWA14, q)[0], pts[7])


@settings(max_examples=60, deadline=None)
@given(POSES)
def test_vectorised_fk_equals_the_per_pose_matrix_product(q: np.ndarray) -> None:
    got = joint_positions(IIWA14, q)
    assert got.shape == (q.shape[0], 8, 3)
    for k in range(q.shape[0]):
        np.testing.assert_allclose(got[k], _reference_points(IIWA14, q[k]), atol=1e-12)
    np.testing.assert_allclose(frame_transforms(IIWA7, q)[:, :, :3, 3],
                               np.stack([_reference_points(IIWA7, p) for p in q]), atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(ANGLES, arrays(np.float64, (7,), elements=st.floats(-0.5, 0.5)))
def test_nonzero_link_offsets_follow_the_same_convention(q: np.ndarray, a: np.ndarray) -> None:
    model = RobotModel("test arm", d=IIWA14.d, alpha=IIWA14.alpha, a=tuple(a),
                       limits_deg=IIWA14.limits_deg)
    np.testing.assert_allclose(joint_positions(model, q[None])[0], _reference_points(model, q),
                               atol=1e-12)
    lengths = np.linalg.norm(np.diff(joint_positions(model, q[None])[0], axis=0), axis=1)
    np.testing.assert_allclose(lengths, model.link_lengths(), atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(ANGLES)
def test_link_lengths_do_not_depend_on_the_angles(q: np.ndarray) -> None:
    for model, expected in ((IIWA14, [0.36, 0, 0.42, 0, 0.40, 0, 0.126]),
                            (IIWA7, [0.34, 0, 0.40, 0, 0.40, 0, 0.126])):
        pts = joint_positions(model, q[None])[0]
        np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), expected,
                                   atol=1e-12)
        np.testing.assert_allclose(pts[0], 0.0)
        # the flange frame stays a rotation
        r = flange_pose(model, q[None])[0, :3, :3]
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_registry_names_aliases_and_limits() -> None:
    assert DEFAULT_MODEL == "KUKA LBR iiwa 14 R820"
    assert set(MODELS) == {"KUKA LBR iiwa 14 R820", "KUKA LBR iiwa 7 R800"}
    assert model_names() == ["KUKA LBR iiwa 14 R820", "KUKA LBR iiwa 7 R800", "iiwa14", "iiwa7"]
    assert model_names() == [*ROBOT_MODELS, *ROBOT_MODEL_ALIASES]  # the CLI's choices
    assert [robot_model(a).name for a in ROBOT_MODEL_ALIASES] == list(ROBOT_MODELS)
    assert robot_model("iiwa7") is IIWA7 and robot_model("IIWA14") is IIWA14
    assert robot_model("kuka lbr iiwa 7 r800") is IIWA7 and robot_model(IIWA14) is IIWA14
    with pytest.raises(IvosError, match=r"unknown robot model 'ur5' \(known: KUKA LBR iiwa 14"):
        robot_model("ur5")
    np.testing.assert_allclose(np.rad2deg(IIWA14.joint_limits[:, 1]),
                               [170, 120, 170, 120, 170, 120, 175])
    np.testing.assert_array_equal(IIWA14.joint_limits[:, 0], -IIWA14.joint_limits[:, 1])
    np.testing.assert_array_equal(IIWA7.joint_limits, IIWA14.joint_limits)


def test_bad_shapes_and_tables_are_refused() -> None:
    with pytest.raises(IvosError, match=r"shape \(N, 7\)"):
        joint_positions(IIWA14, np.zeros(7))
    with pytest.raises(IvosError, match=r"shape \(N, 7\)"):
        joint_positions(IIWA14, np.zeros((2, 6)))
    with pytest.raises(IvosError, match="7 rows"):
        RobotModel("short", d=(0.1,), alpha=(0.0,), a=(0.0,), limits_deg=((-1.0, 1.0),))
    assert joint_positions(IIWA14, np.zeros((0, 7))).shape == (0, 8, 3)


@settings(max_examples=30, deadline=None)
@given(ANGLES)
def test_synth_robot_draws_the_same_arm(q: np.ndarray) -> None:
    from ivos_bench.synth import robot as rb

    origins, z = rb.forward(q)
    pts = joint_positions(IIWA14, q[None])[0]
    np.testing.assert_allclose(origins[:5], pts[[0, 1, 3, 5, 7]], atol=1e-12)
    np.testing.assert_allclose(origins[5], tool_position(IIWA14, q[None], rb.TOOL)[0],
                               atol=1e-12)
    np.testing.assert_allclose(z, flange_pose(IIWA14, q[None])[0, :3, 2], atol=1e-12)
    assert rb.MODEL == "KUKA LBR iiwa 14 R820"
    np.testing.assert_array_equal(rb.JOINT_LIMITS, IIWA14.joint_limits)
