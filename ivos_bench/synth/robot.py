"""The robot: a 7-joint KUKA LBR iiwa 14 R820 (forward kinematics, planar IK, drawing).

Joint angles are radians. Forward kinematics uses the standard Denavit-Hartenberg table
of the LBR iiwa 14 (link offsets 0.36, 0.42, 0.40, 0.126 m) of
:mod:`ivos_bench.trajectory.kinematics`. The camera sees the robot's
x-z plane from the side (orthographic): image u = base_u + facing * scale * x,
v = base_v - scale * z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ivos_bench.synth.render import Entity, Part, flat_texture
from ivos_bench.synth.shapes import ellipse
from ivos_bench.trajectory.kinematics import IIWA14

MODEL = IIWA14.name
JOINT_NAMES = ("a1", "a2", "a3", "a4", "a5", "a6", "a7")
#: Joint limits of the LBR iiwa 14 R820, radians (±170, ±120, ±170, ±120, ±170, ±120, ±175 deg).
JOINT_LIMITS = IIWA14.joint_limits
# The DH table of ivos_bench.trajectory.kinematics (its a_i are all zero).
_D = IIWA14.d
_ALPHA = IIWA14.alpha
#: Length of the gripper from the flange to the fingertips, metres.
TOOL = 0.16


def forward(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint-frame origins (base, shoulder, elbow, wrist, flange, tool tip) as a (6, 3)
    array in metres, and the tool's unit z axis, for joint angles ``q`` (7,)."""
    t = np.eye(4)
    origins = [t[:3, 3].copy()]
    for i in range(7):
        ct, st = np.cos(q[i]), np.sin(q[i])
        ca, sa = np.cos(_ALPHA[i]), np.sin(_ALPHA[i])
        a = np.array([[ct, -st * ca, st * sa, 0.0], [st, ct * ca, -ct * sa, 0.0],
                      [0.0, sa, ca, _D[i]], [0.0, 0.0, 0.0, 1.0]])
        t = t @ a
        if i in (0, 2, 4, 6):
            origins.append(t[:3, 3].copy())
    z = t[:3, 2]
    origins.append(t[:3, 3] + TOOL * z)
    return np.array(origins), z


@dataclass(frozen=True)
class Camera:
    """Side-view projection of the robot: pixels per metre, base position, facing (+1: the
    robot reaches to the right of the image, -1: to the left)."""

    scale: float
    base_u: float
    base_v: float
    facing: float = -1.0

    def project(self, p: np.ndarray) -> np.ndarray:
        """(N, 3) metres -> (N, 2) image x/y."""
        p = np.atleast_2d(p)
        return np.stack([self.base_u + self.facing * self.scale * p[:, 0],
                         self.base_v - self.scale * p[:, 2]], axis=1)

    def unproject(self, uv: np.ndarray) -> np.ndarray:
        """Image x/y -> (x, z) metres in the robot's plane."""
        return np.array([(uv[0] - self.base_u) / (self.facing * self.scale),
                         (self.base_v - uv[1]) / self.scale])


def solve_ik(cam: Camera, tip_uv: np.ndarray, tool_dir_uv: np.ndarray,
             guess: np.ndarray) -> np.ndarray:
    """Joint angles putting the tool tip at image point ``tip_uv`` with the tool pointing
    along image direction ``tool_dir_uv``, moving a2, a4, a6 (the others stay at
    ``guess``); the closest reachable pose within the joint limits."""
    target = cam.unproject(tip_uv)
    d = np.array([tool_dir_uv[0] * cam.facing, -tool_dir_uv[1]])
    d = d / np.linalg.norm(d)

    def residual(x: np.ndarray) -> np.ndarray:
        q = guess.copy()
        q[[1, 3, 5]] = x
        pts, z = forward(q)
        return np.array([pts[-1, 0] - target[0], pts[-1, 2] - target[1],
                         0.3 * (z[0] - d[0]), 0.3 * (z[2] - d[1])])

    lo, hi = JOINT_LIMITS[[1, 3, 5], 0] + 1e-3, JOINT_LIMITS[[1, 3, 5], 1] - 1e-3
    x0 = np.clip(guess[[1, 3, 5]], lo, hi)
    sol = least_squares(residual, x0, bounds=(lo, hi), xtol=1e-10, ftol=1e-10)
    q = guess.copy()
    q[[1, 3, 5]] = sol.x
    return q


def _quad(a: np.ndarray, b: np.ndarray, wa: float, wb: float) -> np.ndarray:
    d = b - a
    n = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
    return np.array([a + n * wa / 2, b + n * wb / 2, b - n * wb / 2, a - n * wa / 2])


def robot_entities(cam: Camera, q: np.ndarray, height: int, rng_seed: int,
                   grip_halfwidth: float) -> tuple[list[Entity], np.ndarray, np.ndarray]:
    """The robot's drawing at joint angles ``q`` (unannotated entities: arm behind the held
    object, gripper fingers in front), and the tool tip (image x/y) and tool direction
    (unit image vector) that place the held object."""
    pts, _ = forward(q)
    uv = cam.project(pts)
    s = cam.scale
    rng = np.random.default_rng(rng_seed)
    orange = flat_texture(np.array([235, 110, 20]), rng, 4, 0.5)
    grey = flat_texture(np.array([170, 172, 178]), rng, 4, 0.3)
    dark = flat_texture(np.array([55, 55, 60]), rng, 3, 0.2)
    ident = np.array([[0.0, 0.0, 32.0], [0.0, 0.0, 32.0], [0.0, 0.0, 1.0]])
    base, shoulder, elbow, wrist, flange, tip = uv
    bottom = height + 10.0
    pedestal = np.array([[base[0] - 0.11 * s, base[1]], [base[0] + 0.11 * s, base[1]],
                         [base[0] + 0.13 * s, bottom], [base[0] - 0.13 * s, bottom]])
    arm = [Part(pedestal, grey, ident),
           Part(_quad(base, shoulder, 0.14 * s, 0.12 * s), orange, ident)]
    for a, b, wa, wb in ((shoulder, elbow, 0.11 * s, 0.095 * s),
                         (elbow, wrist, 0.095 * s, 0.08 * s), (wrist, flange, 0.07 * s, 0.06 * s)):
        arm.append(Part(_quad(a, b, wa, wb), orange, ident))
    for p, r in ((shoulder, 0.065), (elbow, 0.055), (wrist, 0.045)):
        arm.append(Part(ellipse(p[0], p[1], r * s, r * s, 20), grey, ident))
    tdir = tip - flange
    tdir = tdir / max(float(np.hypot(*tdir)), 1e-9)
    normal = np.array([-tdir[1], tdir[0]])
    palm_c = flange + tdir * 0.03 * s
    reach = grip_halfwidth + 0.02 * s
    arm.append(Part(_quad(palm_c - normal * reach, palm_c + normal * reach, 0.035 * s, 0.035 * s),
                    dark, ident))
    fingers = []
    for side in (-1.0, 1.0):
        root = palm_c + normal * side * (grip_halfwidth + 0.008 * s)
        fingers.append(Part(_quad(root, root + tdir * (TOOL - 0.03) * s, 0.025 * s, 0.02 * s),
                            dark, ident))
    return ([Entity("robot-arm", arm), Entity("robot-gripper", fingers)], tip, tdir)
