"""The three kinds of synthetic video: teaching sessions, manipulation tasks, and the
DAVIS-style generic training videos. Each renders to in-memory :class:`Frame` s whose
``objects`` carry the exact visible mask of every annotated thing."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline

from ivos_bench.synth import robot as rb
from ivos_bench.synth.background import (
    encode_jpeg,
    expose,
    expose_styled,
    room,
    styled_background,
)
from ivos_bench.synth.hand import hand_entity, human_look
from ivos_bench.synth.render import (
    Entity,
    Part,
    Pose,
    affine,
    apply,
    compose,
    object_entity,
    shift_entity,
)
from ivos_bench.synth.shapes import (
    TEX,
    Appearance,
    Silhouette,
    appearance,
    face_texture,
    silhouette,
    stable_rng,
)
from ivos_bench.synth.styles import SequenceLook, WorldStyle

TRANSFORMATIONS = ("translation", "scale", "planar_rotation", "out_of_plane_rotation",
                   "non_rigid")
TASKS = ("cutting", "pouring", "stirring", "drinking")


@dataclass
class FrameObject:
    """One annotated thing in one frame: its visible pixels (bool H x W) and identity.
    ``object_id`` numbers the primary objects of DAVIS videos (1..N), else 0."""

    category: str
    instance: str
    role: str
    mask: np.ndarray
    object_id: int = 0


@dataclass
class Frame:
    """A rendered frame: RGB uint8 image, its JPEG bytes, and its annotated objects."""

    image: np.ndarray
    jpeg: bytes
    objects: list[FrameObject] = field(default_factory=list)


@dataclass
class TaskRender:
    """A task video plus, for robot tasks, its way-points and executed trajectory
    (rows ``time_s, a1..a7``, radians)."""

    frames: list[Frame]
    waypoints: np.ndarray | None = None
    trajectory: np.ndarray | None = None


def _object_height(h: int, w: int, aspect: float, frac: float, size: float) -> float:
    return min(frac * h, 0.42 * w / aspect) * size


def _finish(canvas: np.ndarray, ents: list[Entity], illumination: str,
            rng: np.random.Generator, quality: int, look: SequenceLook | None = None) -> Frame:
    visible = compose(canvas, ents)
    if look is None:
        img = expose(canvas, illumination, rng)
    else:
        img = expose_styled(canvas, illumination, rng, look)
        quality = quality if look.jpeg is None else look.jpeg
    objs = [FrameObject(e.category, e.instance, e.role, m)
            for e, m in zip(ents, visible, strict=True) if e.role is not None]
    return Frame(img, encode_jpeg(img, quality), objs)


def _look(style: WorldStyle | None, seed: int, *key: str) -> SequenceLook | None:
    """The sequence's drawn style, None for the standard style (the old code path)."""
    return None if style is None or style.is_standard else style.draw(seed, *key)


def _appearance(seed: int, category: str, instance: str,
                look: SequenceLook | None) -> Appearance:
    app = appearance(seed, category, instance)
    return app if look is None else look.object_look(app)


def _shaken(ents: list[Entity], dx: int, dy: int) -> list[Entity]:
    return [shift_entity(e, dx, dy) for e in ents]


def _finish_on(bg: np.ndarray, pad: int, offset: np.ndarray, ents: list[Entity],
               illumination: str, rng: np.random.Generator, quality: int,
               look: SequenceLook | None) -> Frame:
    """:func:`_finish` on background ``bg``: the standard style draws on a copy of it; a
    styled one cuts the frame from ``bg`` (padded by ``pad`` px) moved by the camera's
    ``offset`` (dx, dy) px and moves every entity with it."""
    if look is None:
        return _finish(bg.copy(), ents, illumination, rng, quality)
    dx, dy = int(offset[0]), int(offset[1])
    h, w = bg.shape[0] - 2 * pad, bg.shape[1] - 2 * pad
    canvas = bg[pad - dy:pad - dy + h, pad - dx:pad - dx + w].copy()
    return _finish(canvas, _shaken(ents, dx, dy), illumination, rng, quality, look)


def _person(prng: np.random.Generator, look: SequenceLook | None
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The person's look; a styled sequence's skin tone and sleeve colour."""
    return human_look(prng) if look is None else human_look(prng, look.skin, look.sleeve)


def _place_static(seed: int, pool: list[tuple[str, str]], h: int, w: int, table_y: float,
                  xs: list[float], frac: float, style: SequenceLook | None = None) -> list[Entity]:
    ents = []
    for (cat, inst), x in zip(pool, xs, strict=False):
        sil, look = silhouette(cat), _appearance(seed, cat, inst, style)
        hh = _object_height(h, w, sil.aspect, frac, look.size)
        ents.append(object_entity(sil, look, Pose(x * w, table_y * h - hh / 2, hh), "distractor"))
    return ents


@lru_cache(maxsize=4)
def _lab(seed: int, height: int, width: int) -> np.ndarray:
    """The room of every teaching session of world ``seed`` (read-only: draw on a copy).
    Drawn once per world and frame size, not once per session."""
    bg = room(stable_rng(seed, "room"), height, width)
    bg.flags.writeable = False
    return bg


def _padded_table(table_top: float, h: int, pad: int) -> float:
    """The table-top fraction of a background padded by ``pad`` px that puts the table
    where ``table_top`` puts it in the frame."""
    return (table_top * h + pad) / (h + 2 * pad)


@lru_cache(maxsize=4)
def _styled_lab(seed: int, height: int, width: int, style: WorldStyle) -> np.ndarray:
    """The teaching room of world ``seed`` in ``style`` (one per world, like
    :func:`_lab`), padded by ``style.pad`` px on every side for the camera shake."""
    p = style.pad
    bg = styled_background(style.draw(seed, "lab"), stable_rng(seed, "style", "lab", "background"),
                           height + 2 * p, width + 2 * p, _padded_table(0.62, height, p), 14)
    bg.flags.writeable = False
    return bg


def teaching_pose(transformation: str, t: float, h: int, w: int, base: float,
                  phase: float, turn: float) -> Pose:
    """The taught object's pose at time fraction ``t`` in [0, 1] of a ``transformation``
    session (``phase``, ``turn`` = ±1 vary sessions)."""
    drift_x = 0.5 * w + 0.05 * w * np.sin(2 * np.pi * t + phase)
    drift_y = 0.42 * h + 0.03 * h * np.cos(2 * np.pi * t + phase)
    if transformation == "translation":
        # half a sweep across the frame (about 0.04 widths per frame at 16 frames), moving
        # from the first frame on: the teaching frames must show motion
        return Pose(0.5 * w + 0.22 * w * np.sin(np.pi * t + phase),
                    0.42 * h + 0.08 * h * np.sin(2 * np.pi * t + phase), base,
                    0.08 * np.sin(2 * np.pi * t))
    if transformation == "scale":
        return Pose(drift_x, drift_y, base * (0.6 + 0.75 * (0.5 - 0.5 * np.cos(2 * np.pi * t))),
                    0.05 * np.sin(2 * np.pi * t))
    if transformation == "planar_rotation":
        return Pose(drift_x, drift_y, base, turn * 0.9 * 2 * np.pi * t)
    if transformation == "out_of_plane_rotation":
        phi = 2 * np.pi * t + 0.2
        return Pose(drift_x, drift_y, base, 0.05 * np.sin(2 * np.pi * t),
                    max(abs(float(np.cos(phi))), 0.15), bool(np.cos(phi) < 0))
    if transformation == "non_rigid":
        opening = float(np.clip(np.sin(np.pi * min(t / 0.8, 1.0)), 0, 1))
        return Pose(drift_x, drift_y, base, 0.04 * np.sin(2 * np.pi * t), lid=1.9 * opening)
    raise ValueError(f"unknown transformation {transformation!r}")


def render_teaching(seed: int, category: str, instance: str, transformation: str,
                    illumination: str, num_frames: int, height: int, width: int,
                    distractors: list[tuple[str, str]], quality: int = 90,
                    style: WorldStyle | None = None) -> list[Frame]:
    """A teaching session: a hand moves ``instance`` with ``transformation`` in front of a
    cluttered room holding the static ``distractors`` (category, instance).

    Every teaching session of a world is recorded in the same room (one per ``seed``):
    the robot's camera stands in one lab, as IVOS's did; only the light (``illumination``),
    the distractors on the table and the sensor noise differ between sessions. A
    non-standard ``style`` draws the session's look (``WorldStyle.draw``)."""
    rng = stable_rng(seed, "teaching", instance, transformation, illumination)
    sl = _look(style, seed, "teaching", instance, transformation, illumination)
    if sl is None:
        bg, pad = _lab(seed, height, width), 0
    else:
        bg, pad = _styled_lab(seed, height, width, sl.style), sl.style.pad
    sil, look = silhouette(category), _appearance(seed, category, instance, sl)
    base = _object_height(height, width, sil.aspect, 0.34, look.size)
    xs = [0.12, 0.88, 0.3, 0.7][: len(distractors)]
    static = _place_static(seed, distractors, height, width, 0.8, xs, 0.26, sl)
    prng = stable_rng(seed, "person", illumination)
    person = _person(prng, sl)
    shake = np.zeros((num_frames, 2), np.int64) if sl is None else sl.offsets(num_frames)
    side = -1.0 if rng.random() < 0.5 else 1.0
    anchor = np.array([width * (0.5 + side * 0.45), height * 1.3])
    phase = float(rng.uniform(-0.6, 0.6)) + (np.pi if rng.random() < 0.5 else 0.0)
    turn = -1.0 if rng.random() < 0.5 else 1.0
    frames = []
    for i in range(num_frames):
        t = i / max(num_frames - 1, 1)
        pose = teaching_pose(transformation, t, height, width, base, phase, turn)
        obj = object_entity(sil, look, pose, "object")
        hand = hand_entity(pose, sil.aspect, anchor, person, side)
        frames.append(_finish_on(bg, pad, shake[i], [*static, obj, hand], illumination, rng,
                                 quality, sl))
    return frames


def _task_keys(task: str, x0: float, y0: float, xt: float, yt: float, oh: float,
               h: int, w: int) -> list[tuple[float, float, float, float]]:
    """Key poses (t, cx, cy, angle) of the manipulated object for ``task``."""
    side = 1.0 if xt >= x0 else -1.0
    rest = (0.0, x0, y0, 0.0)
    if task == "pouring":
        px, py = xt - side * 0.9 * oh, max(yt - 1.3 * oh, 0.45 * oh)
        keys = [rest, (0.2, x0, y0 - 0.9 * oh, 0.0), (0.4, px, py, 0.0),
                (0.6, px, py, side * 1.3), (0.75, px, py, 0.0)]
    elif task == "stirring":
        keys = [rest, (0.15, xt, yt - 1.1 * oh, 0.0)]
        for k in range(6):
            a = 2 * np.pi * k / 3
            keys.append((0.25 + 0.1 * k, xt + 0.35 * oh * np.cos(a),
                         yt - 1.0 * oh + 0.15 * oh * np.sin(a), 0.2 * np.sin(a)))
    elif task == "cutting":
        keys = [rest, (0.15, x0, y0 - 0.6 * oh, 0.0)]
        for k in range(7):
            sgn = 1.0 if k % 2 == 0 else -1.0
            keys.append((0.22 + 0.09 * k, x0 + sgn * 0.5 * oh, y0 - 0.5 * oh + 0.1 * oh * (k % 2),
                         0.15 * sgn))
    elif task == "drinking":
        mx, my = x0 + side * 0.1 * w, max(0.18 * h + 0.5 * oh, 0.55 * oh)
        keys = [rest, (0.3, mx, my, 0.0), (0.5, mx, my, -side * 0.7), (0.65, mx, my, 0.0)]
    else:
        raise ValueError(f"unknown task {task!r}")
    return [*keys, (1.0, x0, y0, 0.0)]


def _spline(times: np.ndarray, values: np.ndarray) -> CubicSpline:
    return CubicSpline(times, values, axis=0, bc_type="clamped")


def sample_clamped(spline: CubicSpline, times: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spline positions at ``t``, held at the end values outside [times[0], times[-1]]."""
    return np.asarray(spline(np.clip(t, times[0], times[-1])))


def robot_camera(height: int, width: int) -> rb.Camera:
    """The side-view camera of robot task scenes: the robot's base near the bottom-right
    corner, 0.9 frame widths per metre."""
    return rb.Camera(scale=0.9 * width, base_u=0.95 * width, base_v=0.95 * height)


def render_task(seed: int, task: str, actor: str, session: str,
                objects: list[tuple[str, str]], manipulated: str, num_frames: int,
                height: int, width: int, fps: float, start_time_s: float,
                quality: int = 90, style: WorldStyle | None = None) -> TaskRender:
    """A manipulation task: ``objects`` (category, instance) stand on a table; the human
    hand or the robot moves ``manipulated`` with the task's motion. Robot tasks return
    their way-points (at the key poses, by planar IK) and 100 Hz trajectory."""
    rng = stable_rng(seed, "task", task, actor, session)
    sl = _look(style, seed, "task", task, actor, session)
    if sl is None:
        bg, pad = room(stable_rng(seed, "kitchen", task, session), height, width, 0.5, 10), 0
        shake = np.zeros((num_frames, 2), np.int64)
    else:
        pad = sl.style.pad
        bg = styled_background(sl, stable_rng(seed, "style", "kitchen", task, actor, session),
                               height + 2 * pad, width + 2 * pad,
                               _padded_table(0.5, height, pad), 10)
        shake = sl.offsets(num_frames)

    def finish(ents: list[Entity], illumination: str, i: int) -> Frame:
        return _finish_on(bg, pad, shake[i], ents, illumination, rng, quality, sl)

    n_obj = len(objects)
    lo, hi = (0.22, 0.72) if actor == "robot" else (0.18, 0.82)
    xs = [lo + (hi - lo) * (k + 0.5) / n_obj for k in range(n_obj)]
    order = rng.permutation(n_obj)
    table_y = 0.8 * height
    placed = []
    for k, (cat, inst) in enumerate(objects):
        sil, look = silhouette(cat), _appearance(seed, cat, inst, sl)
        oh = _object_height(height, width, sil.aspect, 0.24, look.size)
        placed.append((cat, inst, sil, look, xs[order[k]] * width, table_y - oh / 2, oh))
    mi = next(k for k, p in enumerate(placed) if p[1] == manipulated)
    others = [p for k, p in enumerate(placed) if k != mi]
    _, _, msil, mlook, x0, y0, oh = placed[mi]
    tgt = min(others, key=lambda p: abs(p[4] - x0)) if others else (None, None, None, None,
                                                                    x0 + 0.2 * width, y0, oh)
    keys = np.array(_task_keys(task, x0, y0, tgt[4], tgt[5], oh, height, width))
    duration = (num_frames - 1) / fps
    key_times = start_time_s + 0.05 * duration + keys[:, 0] * 0.9 * duration
    frame_times = start_time_s + np.arange(num_frames) / fps
    static = [object_entity(p[2], p[3], Pose(p[4], p[5], p[6]), "distractor") for p in others]
    out = TaskRender([])
    if actor == "robot":
        cam = robot_camera(height, width)
        q = np.array([0.0, 0.5, 0.0, -1.4, 0.0, 0.9, 0.3])
        wps = []
        grip = oh * msil.aspect / 2
        for _, cx, cy, ang in keys:
            d = np.array([-np.sin(ang), np.cos(ang)])  # image direction of the object's "down"
            tip = np.array([cx, cy]) - d * (oh / 2 + 0.03 * cam.scale - rb.TOOL * cam.scale)
            q = rb.solve_ik(cam, tip, d, q)
            wps.append(q.copy())
        # the index fits its spline to the way-points as written (6 decimals): so do we
        wp = np.round(np.array(wps), 6)
        key_times = np.round(key_times, 6)
        spline = _spline(key_times, wp)
        tr_t = np.arange(key_times[0], key_times[-1] + 1e-9, 0.01)
        tr = sample_clamped(spline, key_times, tr_t)
        tr = tr + stable_rng(seed, "tracking", task, session).normal(0, 2e-4, tr.shape)
        tr = np.clip(tr, rb.JOINT_LIMITS[:, 0] + 1e-4, rb.JOINT_LIMITS[:, 1] - 1e-4)
        out.waypoints = np.column_stack([key_times, wp])
        out.trajectory = np.column_stack([tr_t, tr])
        qs = sample_clamped(spline, key_times, frame_times)
        for i in range(num_frames):
            arm, tip, tdir = rb.robot_entities(cam, qs[i], height, seed, grip)
            centre = tip + tdir * (oh / 2 + 0.03 * cam.scale - rb.TOOL * cam.scale)
            ang = float(np.arctan2(-tdir[0], tdir[1]))
            obj = object_entity(msil, mlook, Pose(centre[0], centre[1], oh, ang), "object")
            ents = [*static, arm[0], obj, arm[1]]
            out.frames.append(finish(ents, "indoor", i))
        return out
    pose_spline = _spline(key_times, keys[:, 1:])
    poses = sample_clamped(pose_spline, key_times, frame_times)
    prng = stable_rng(seed, "person", task, session)
    person = _person(prng, sl)
    side = -1.0 if x0 < 0.5 * width else 1.0
    anchor = np.array([x0 + side * 0.3 * width, height * 1.25])
    for i in range(num_frames):
        pose = Pose(float(poses[i, 0]), float(poses[i, 1]), oh, float(poses[i, 2]))
        obj = object_entity(msil, mlook, pose, "object")
        hand = hand_entity(pose, msil.aspect, anchor, person, side, 0.9 * oh)
        out.frames.append(finish([*static, obj, hand], "daylight", i))
    return out


def _blob(rng: np.random.Generator) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    r = np.ones_like(t)
    for k in (2, 3, 5):
        r += rng.uniform(0, 0.25) * np.cos(k * t + rng.uniform(0, 2 * np.pi))
    r = 0.5 * r / r.max()
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


@dataclass(frozen=True)
class _Mover:
    """A DAVIS primary object: a category shape (``sil``, ``look``) or a textured blob
    (``blob``, ``tex``), moving linearly, spinning and growing over the video."""

    key: str
    size: float
    start: np.ndarray
    vel: np.ndarray
    spin: float
    grow: float
    sil: Silhouette | None
    look: Appearance | None
    blob: np.ndarray | None
    tex: np.ndarray | None

    def entity(self, t: float, height: int, width: int) -> Entity:
        hh = self.size * height * (1 + (self.grow - 1) * t)
        cx, cy = self.start + self.vel * t
        ang = self.spin * t
        if self.sil is not None and self.look is not None:
            hh = min(hh, 0.5 * width / self.sil.aspect)
            return object_entity(self.sil, self.look, Pose(cx, cy, hh, ang), "object", self.key)
        assert self.blob is not None and self.tex is not None
        m = affine(cx, cy, ang, hh, hh)
        k = TEX - 1
        tex_from_local = np.array([[k, 0, k / 2], [0, k, k / 2], [0, 0, 1.0]])
        part = Part(apply(m, self.blob), self.tex, tex_from_local @ np.linalg.inv(m))
        return Entity(self.key, [part], "", "", "object")


_GENERIC = ("apple", "banana", "bottle", "bowl", "cereal", "coffee", "jar", "medicine", "milk",
            "mug", "plate", "yogurt")


def render_davis(seed: int, name: str, num_frames: int, height: int, width: int,
                 num_objects: int, quality: int = 90,
                 style: WorldStyle | None = None) -> list[Frame]:
    """A DAVIS-style video: ``num_objects`` primary objects (blobs or object shapes with
    looks of their own) move, turn and scale over a cluttered scene with static,
    unannotated clutter, while the camera pans. Objects get ids 1..num_objects."""
    rng = stable_rng(seed, "davis", name)
    sl = _look(style, seed, "davis", name)
    pan_pad = int(0.08 * width)
    if sl is None:
        pad = pan_pad
        bg = room(rng, height + 2 * pad, width + 2 * pad, float(rng.uniform(0.45, 0.8)), 20)
        shake = np.zeros((num_frames, 2), np.int64)
    else:
        pad = pan_pad + sl.style.pad
        table = _padded_table(float(rng.uniform(0.45, 0.8)), height + 2 * pan_pad,
                              sl.style.pad)
        bg = styled_background(sl, stable_rng(seed, "style", "background", "davis", name),
                               height + 2 * pad, width + 2 * pad, table, 20)
        shake = sl.offsets(num_frames)
    clutter = []
    for k in range(int(rng.integers(2, 5))):
        cat = _GENERIC[int(rng.integers(len(_GENERIC)))]
        sil = silhouette(cat)
        look = _appearance(seed, cat, f"davis-{name}-clutter{k}", sl)
        hh = _object_height(height, width, sil.aspect, float(rng.uniform(0.15, 0.3)), 1.0)
        clutter.append(object_entity(sil, look, Pose(float(rng.uniform(0, width + 2 * pad)),
                                                     float(rng.uniform(0, height + 2 * pad)), hh,
                                                     float(rng.normal(0, 0.3))), None))
    compose(bg, clutter)
    movers = []
    for k in range(num_objects):
        look_rng = stable_rng(seed, "davis", name, "object", k)
        size = float(rng.uniform(0.22, 0.45))
        start = rng.uniform([0.2 * width, 0.25 * height], [0.8 * width, 0.75 * height])
        vel = rng.normal(0, 0.25, 2) * [width, height]
        spin, grow = float(rng.normal(0, 0.6)), float(rng.uniform(0.75, 1.3))
        if rng.random() < 0.5:
            cat = _GENERIC[int(rng.integers(len(_GENERIC)))]
            look = _appearance(seed, cat, f"davis-{name}-{k}", sl)
            movers.append(_Mover(f"obj{k + 1}", size, start, vel, spin, grow, silhouette(cat),
                                 look, None, None))
        else:
            tex = face_texture(look_rng, look_rng.uniform(30, 230, 3).astype(np.float32),
                               (-0.2, 0.2) if look_rng.random() < 0.5 else None, True)
            movers.append(_Mover(f"obj{k + 1}", size, start, vel, spin, grow, None, None,
                                 _blob(look_rng), tex))
    pan = rng.uniform(-pan_pad, pan_pad, 2)
    frames = []
    for i in range(num_frames):
        t = i / max(num_frames - 1, 1)
        dx, dy = (int(v) for v in shake[i])
        ox, oy = round(pad + pan[0] * t) - dx, round(pad + pan[1] * t) - dy
        canvas = bg[oy:oy + height, ox:ox + width].copy()
        ents = _shaken([m.entity(t, height, width) for m in movers], dx, dy)
        frame = _finish(canvas, ents, "daylight", rng, quality, sl)
        for k, fo in enumerate(frame.objects):
            fo.object_id = k + 1
        frames.append(frame)
    return frames
