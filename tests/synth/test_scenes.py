"""What the synthetic scenes must show for the benchmark to mean something: the taught
object moves with an occluding hand, looks the same in every session, shares the scene
with plausible distractors, and the masks are exactly the pixels it was drawn on."""

from __future__ import annotations

import numpy as np
import pytest

from ivos_bench.synth.background import room
from ivos_bench.synth.hand import hand_entity, human_look
from ivos_bench.synth.render import Pose, compose, object_entity
from ivos_bench.synth.scenes import TRANSFORMATIONS, render_task, render_teaching
from ivos_bench.synth.shapes import appearance, silhouette, stable_rng

H, W = 96, 128


def _centroid(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


def _teach(transformation: str, illumination: str = "daylight", n: int = 6,
           instance: str = "bottle1"):  # type: ignore[no-untyped-def]
    cat = instance.rstrip("0123456789")
    return render_teaching(3, cat, instance, transformation, illumination, n, H, W,
                           [("apple", "apple1"), ("milk", "milk2")])


def _role(frame, role: str):  # type: ignore[no-untyped-def]
    return [o for o in frame.objects if o.role == role]


def test_masks_are_exactly_the_pixels_the_object_changes() -> None:
    """Independent of the tracer: draw the scene with and without the object; the pixels
    that change are its visible mask."""
    sil, look = silhouette("mug"), appearance(0, "mug", "mug1")
    pose = Pose(60.0, 45.0, 40.0, 0.4)
    bg = room(stable_rng(0, "t"), H, W)
    hand = hand_entity(pose, sil.aspect, np.array([10.0, 130.0]), human_look(stable_rng(0, "p")))
    with_obj = bg.copy()
    vis = compose(with_obj, [object_entity(sil, look, pose, "object"), hand])
    without = bg.copy()
    compose(without, [hand])
    changed = np.any(with_obj != without, axis=2)
    union = np.count_nonzero(changed | vis[0])
    assert np.count_nonzero(changed & vis[0]) / union >= 0.98
    assert not (vis[0] & vis[1]).any()  # the hand's pixels are not the object's


@pytest.mark.parametrize("transformation", TRANSFORMATIONS)
def test_taught_object_moves_with_the_hand_that_occludes_it(transformation: str) -> None:
    frames = _teach(transformation)
    obj = [_role(f, "object")[0].mask for f in frames]
    hand = [_role(f, "human")[0].mask for f in frames]
    assert all(m.any() for m in obj) and all(m.any() for m in hand)
    # the hand covers part of the object: the object's visible mask has a finger-shaped
    # bite, i.e. the hand touches it on every frame
    import cv2

    for o, hm in zip(obj, hand, strict=True):
        grown = cv2.dilate(o.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        assert (grown & hm).any()
    mo = np.array([_centroid(m) for m in obj])
    mh = np.array([_centroid(m) for m in hand])
    if transformation == "translation":
        assert np.ptp(mo[:, 0]) > 0.2 * W
        # the first two frames (what the hri protocol teaches on) already show motion
        assert np.hypot(*(mo[1] - mo[0])) > 0.02 * W
        # they move together: displacements point the same way
        do, dh = np.diff(mo, axis=0), np.diff(mh, axis=0)
        assert np.mean(np.sum(do * dh, axis=1) > 0) >= 0.8
    distractors = [o for f in frames for o in _role(f, "distractor")]
    assert {o.category for o in distractors} == {"apple", "milk"}
    assert all(o.mask.any() for o in distractors)


def test_transformations_change_what_they_name() -> None:
    area = [np.count_nonzero(_role(f, "object")[0].mask) for f in _teach("scale", n=9)]
    assert max(area) / min(area) > 2.0
    # out-of-plane rotation shows the other side: the object's colour changes
    frames = _teach("out_of_plane_rotation", n=9)
    cols = [f.image[_role(f, "object")[0].mask].mean(axis=0) for f in frames]
    assert max(np.abs(c - cols[0]).max() for c in cols) > 25
    # non-rigid: the lid swings open, so the silhouette grows beyond the closed jar's box
    frames = _teach("non_rigid", n=9, instance="jar1")
    widths = [np.ptp(np.nonzero(_role(f, "object")[0].mask.any(axis=0))[0]) for f in frames]
    assert max(widths) > 1.2 * widths[0]


def test_same_instance_looks_the_same_across_sessions_and_differs_from_others() -> None:
    def mean_colour(frames) -> np.ndarray:  # type: ignore[no-untyped-def]
        px = np.concatenate([f.image[_role(f, "object")[0].mask] for f in frames])
        return px.mean(axis=0)

    a = mean_colour(_teach("translation"))
    b = mean_colour(_teach("planar_rotation"))
    other = mean_colour(_teach("translation", instance="bottle2"))
    assert np.abs(a - b).max() < 20
    assert np.abs(a - other).max() > 30
    # illumination changes colour temperature and brightness
    c = mean_colour(_teach("translation", "indoor"))
    assert a[2] - c[2] > 20


def test_teaching_sessions_share_the_lab_and_other_worlds_do_not() -> None:
    """The robot's camera stands in one room: away from the objects and the hand, two
    sessions of a world differ only by sensor noise; another world seed is another room."""
    def scene(transformation: str, seed: int = 3):  # type: ignore[no-untyped-def]
        return render_teaching(seed, "bottle", "bottle1", transformation, "daylight", 2, H, W,
                               [])[0]

    def background(frame) -> np.ndarray:  # type: ignore[no-untyped-def]
        fg = np.zeros((H, W), bool)
        for o in frame.objects:
            fg |= o.mask
        return ~fg

    a, b, c = scene("translation"), scene("scale"), scene("translation", seed=4)
    both = background(a) & background(b)
    diff = np.abs(a.image.astype(np.float32) - b.image.astype(np.float32))[both]
    assert diff.mean() < 8  # daylight sensor noise: std 3 per image
    other = np.abs(a.image.astype(np.float32) - c.image.astype(np.float32))
    assert other[background(a) & background(c)].mean() > 20


def test_tasks_move_the_manipulated_object_and_leave_the_others_still() -> None:
    objects = [("bottle", "bottle1"), ("mug", "mug1"), ("bowl", "bowl1")]
    paths = {}
    for task in ("pouring", "stirring", "cutting", "drinking"):
        out = render_task(5, task, "human", "s01", objects, "bottle1", 12, H, W, 10.0, 0.0)
        moved = np.array([_centroid(_role(f, "object")[0].mask) for f in out.frames])
        assert np.ptp(moved, axis=0).max() > 0.1 * H
        for inst in ("mug1", "bowl1"):
            ms = [next(o.mask for o in f.objects if o.instance == inst) for f in out.frames]
            cs = np.array([_centroid(m) for m in ms if m.sum() > 20])
            # still objects stay put (their visible centroid moves only under occlusion)
            assert np.median(np.abs(cs - cs[0])) < 2.0
        assert all(_role(f, "human") for f in out.frames)
        paths[task] = moved - moved[0]
    # the four tasks are different motions
    keys = list(paths)
    for i in range(len(keys)):
        for j in range(i + 1, len(keys)):
            assert np.abs(paths[keys[i]] - paths[keys[j]]).max() > 5
    robot = render_task(5, "pouring", "robot", "s01", objects, "bottle1", 12, H, W, 10.0, 2.0)
    assert robot.waypoints is not None and robot.trajectory is not None
    assert not any(_role(f, "human") for f in robot.frames)  # the robot is not annotated
    assert np.all(np.diff(robot.trajectory[:, 0]) > 0)
