"""Forward kinematics of the 7-joint KUKA LBR iiwa arms (numpy only).

Geometry: the standard (distal) Denavit-Hartenberg convention, one joint ``i`` = 1..7
giving ``A_i = Rot_z(q_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i)``, and the pose of
DH frame ``i`` in the base frame ``T_i = A_1 ... A_i`` (``T_0`` the identity: the base frame
sits at the foot of the robot, ``z`` up along axis A1). Frame 7 is the flange.

Sources of the parameters: the link lengths are KUKA's, from its LBR iiwa specification
sheets (the dimension drawings of the LBR iiwa 14 R820 and 7 R800): base to
shoulder (axis A2) 360 mm, shoulder to elbow (A4) 420 mm, elbow to wrist (A6) 400 mm,
wrist to flange 126 mm for the LBR iiwa 14 R820; 340, 400, 400, 126 mm for the LBR iiwa
7 R800. All link offsets ``a_i`` are zero (the axes of the arm intersect pairwise) and the
twists ``alpha_i`` are ``-pi/2, pi/2, pi/2, -pi/2, -pi/2, pi/2, 0``: the DH table used
widely for these arms (the joint offsets of the iiwa_stack URDF models sum to the same
lengths). The joint limits are the axis ranges of the same sheets: ±170°, ±120°, ±170°,
±120°, ±170°, ±120°, ±175° (A1..A7) for both models.

At ``q = 0`` the arm stands straight up: the flange is at ``z = sum(d)``
(1.306 m for the iiwa 14). Units: metres and radians throughout.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ivos_bench.errors import IvosError
from ivos_bench.vocab import ROBOT_MODELS

#: Number of joints of an LBR iiwa.
NUM_JOINTS = 7
#: Points per pose returned by :func:`joint_positions`: the base and DH frames 1..7.
NUM_POINTS = NUM_JOINTS + 1


@dataclass(frozen=True)
class RobotModel:
    """One arm's standard DH table and joint limits.

    ``d`` and ``a`` are link offsets in metres, ``alpha`` link twists in radians (one per
    joint, A1..A7); ``limits_deg`` the (lower, upper) range of each joint in degrees;
    ``aliases`` short names that select the model as well as ``name``.
    """

    name: str
    d: tuple[float, ...]
    alpha: tuple[float, ...]
    a: tuple[float, ...]
    limits_deg: tuple[tuple[float, float], ...]
    aliases: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.d)
        if not (len(self.alpha) == len(self.a) == len(self.limits_deg) == n == NUM_JOINTS):
            raise IvosError(f"robot model {self.name!r}: the DH table needs {NUM_JOINTS} rows")

    @property
    def joint_limits(self) -> np.ndarray:
        """(7, 2) float64 joint limits in radians (lower, upper)."""
        return np.deg2rad(np.array(self.limits_deg, dtype=np.float64))

    @property
    def length(self) -> float:
        """Length of the arm from the base to the flange along its links, metres."""
        return float(self.link_lengths().sum())

    def link_lengths(self) -> np.ndarray:
        """(7,) distances between consecutive points of :func:`joint_positions`, metres
        (they do not depend on the joint angles): ``hypot(d_i, a_i)``."""
        return np.hypot(np.array(self.d, dtype=np.float64), np.array(self.a, dtype=np.float64))


_TWISTS = (-np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2, 0.0)
_LIMITS_DEG = ((-170.0, 170.0), (-120.0, 120.0), (-170.0, 170.0), (-120.0, 120.0),
               (-170.0, 170.0), (-120.0, 120.0), (-175.0, 175.0))

#: The LBR iiwa 14 R820 (14 kg payload, 820 mm reach): the robot of IVOS.
IIWA14 = RobotModel("KUKA LBR iiwa 14 R820", d=(0.36, 0.0, 0.42, 0.0, 0.40, 0.0, 0.126),
                    alpha=_TWISTS, a=(0.0,) * NUM_JOINTS, limits_deg=_LIMITS_DEG,
                    aliases=("iiwa14",))
#: The LBR iiwa 7 R800 (7 kg payload, 800 mm reach).
IIWA7 = RobotModel("KUKA LBR iiwa 7 R800", d=(0.34, 0.0, 0.40, 0.0, 0.40, 0.0, 0.126),
                   alpha=_TWISTS, a=(0.0,) * NUM_JOINTS, limits_deg=_LIMITS_DEG,
                   aliases=("iiwa7",))

#: Known models by full name, in the order of :data:`ivos_bench.vocab.ROBOT_MODELS`.
MODELS: dict[str, RobotModel] = {m.name: m for m in (IIWA14, IIWA7)}
#: The model assumed when none is named: the one IVOS's data layout documents
#: (docs/data-layout.md, ``session.json`` ``robot.model``).
DEFAULT_MODEL = ROBOT_MODELS[0]


def model_names() -> list[str]:
    """Every name :func:`robot_model` accepts: the full names, then the aliases."""
    return [*MODELS, *(alias for m in MODELS.values() for alias in m.aliases)]


def robot_model(name: str | RobotModel) -> RobotModel:
    """The model called ``name`` (a full name or an alias, case-insensitive); a
    :class:`RobotModel` is returned as it is. IvosError naming the known ones otherwise."""
    if isinstance(name, RobotModel):
        return name
    key = str(name).strip().lower()
    for m in MODELS.values():
        if key == m.name.lower() or key in (a.lower() for a in m.aliases):
            return m
    raise IvosError(f"unknown robot model {name!r} (known: {', '.join(model_names())})")


def _as_joints(q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != NUM_JOINTS:
        raise IvosError(f"joint angles must have shape (N, {NUM_JOINTS}), got {arr.shape}")
    return arr


def link_transforms(model: RobotModel, q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """(N, 7, 4, 4) DH link transforms ``A_i(q_i)`` for (N, 7) joint angles in radians."""
    q = _as_joints(q)
    ct, st = np.cos(q), np.sin(q)
    alpha = np.array(model.alpha, dtype=np.float64)
    ca, sa = np.cos(alpha), np.sin(alpha)
    d = np.array(model.d, dtype=np.float64)
    a = np.array(model.a, dtype=np.float64)
    t = np.zeros((*q.shape, 4, 4), dtype=np.float64)
    t[..., 0, 0], t[..., 0, 1], t[..., 0, 2], t[..., 0, 3] = ct, -st * ca, st * sa, a * ct
    t[..., 1, 0], t[..., 1, 1], t[..., 1, 2], t[..., 1, 3] = st, ct * ca, -ct * sa, a * st
    t[..., 2, 1], t[..., 2, 2], t[..., 2, 3] = sa, ca, d
    t[..., 3, 3] = 1.0
    return t


def frame_transforms(model: RobotModel, q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """(N, 8, 4, 4) poses in the base frame of DH frames 0..7 (``T_0`` the identity,
    ``T_7`` the flange) for (N, 7) joint angles in radians."""
    links = link_transforms(model, q)
    out = np.empty((links.shape[0], NUM_POINTS, 4, 4), dtype=np.float64)
    out[:, 0] = np.eye(4)
    for i in range(NUM_JOINTS):
        out[:, i + 1] = out[:, i] @ links[:, i]
    return out


def joint_positions(model: RobotModel, q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """(N, 8, 3) points of the arm in metres, base frame, for (N, 7) joint angles in rad.

    Point ``k`` is the origin of DH frame ``k``:

    - 0: the base (on axis A1, at the robot's foot, ``(0, 0, 0)``);
    - 1: frame 1, on axis A2 (the shoulder; ``d1`` above the base);
    - 2: frame 2, on axis A3 (coincides with point 1: ``d2 = 0``);
    - 3: frame 3, on axis A4 (the elbow; ``d3`` from the shoulder);
    - 4: frame 4, on axis A5 (coincides with point 3);
    - 5: frame 5, on axis A6 (the wrist; ``d5`` from the elbow);
    - 6: frame 6, on axis A7 (coincides with point 5);
    - 7: frame 7, the flange centre (``d7`` from the wrist).

    Consecutive points are :meth:`RobotModel.link_lengths` apart whatever ``q`` is.
    """
    return frame_transforms(model, q)[:, :, :3, 3]


def flange_pose(model: RobotModel, q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """(N, 4, 4) flange poses (DH frame 7) in the base frame for (N, 7) joint angles."""
    return frame_transforms(model, q)[:, NUM_JOINTS]


def flange_position(model: RobotModel,
                    q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """(N, 3) flange centres in metres (point 7 of :func:`joint_positions`)."""
    return flange_pose(model, q)[:, :3, 3]


def tool_position(model: RobotModel, q: np.ndarray | Sequence[Sequence[float]],
                  tool_length: float = 0.0) -> np.ndarray:
    """(N, 3) tool centre points in metres: ``tool_length`` metres out of the flange along
    its z axis (0: the flange centre)."""
    pose = flange_pose(model, q)
    return pose[:, :3, 3] + float(tool_length) * pose[:, :3, 2]
