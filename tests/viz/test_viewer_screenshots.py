"""Recordings as researchers see them: each kind opened in the real rerun viewer (Xvfb +
Mesa's software Vulkan), its screenshot checked against what was logged.

The viewer opens a recording at its last frame. For that frame the checks find each 2D
view on the screenshot (a rectangle of the frame's aspect that correlates with the
frame), and compare each layer's colour where its class map puts it with the layer's
colour blended over the frame at the layer's opacity. Regenerate the pictures in
docs/viewer.md with ``python tests/viz/viewer_shots.py``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from viewer_shots import (
    ROBOT_SEQUENCE,
    TEACH_SEQUENCE,
    Rect,
    Scenes,
    blend,
    build_scenes,
    decode_jpeg,
    frame_colour,
    image_panels,
    layer_colour,
    not_blank,
    read_rgb,
    similarity,
)
from viz_fixtures import blob, read_rrd

from ivos_bench.viz import classes as C
from ivos_bench.viz.blueprint import paths
from ivos_bench.viz.overlays import LAYER_STYLES
from ivos_bench.viz.screenshot import screenshot, unavailable_reason

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(unavailable_reason() is not None,
                       reason=f"no headless rerun viewer here: {unavailable_reason()}"),
]
#: A screenshot of these small recordings takes 10-20 s on 2 loaded cores.
TIME_BOUND_S = 120.0
#: Per-channel tolerance between a layer's observed and expected colour (the viewer
#: blends in its own colour space and filters edges).
COLOUR_TOLERANCE = 30.0


@pytest.fixture(scope="module")
def scenes(tmp_path_factory: pytest.TempPathFactory) -> Scenes:
    return build_scenes(tmp_path_factory.mktemp("scenes"))


def shoot(source: Path, out: Path, **kw: Any) -> np.ndarray:
    t0 = time.monotonic()
    screenshot(source, out, timeout_s=TIME_BOUND_S + 60, **kw)
    elapsed = time.monotonic() - t0
    assert elapsed < TIME_BOUND_S, f"the viewer took {elapsed:.0f} s"
    shot = read_rgb(out)
    assert not_blank(shot), f"{out} is blank"
    return shot


def last(rows: Any, entity: str, component: str) -> Any:
    values = rows[entity].values(component)
    assert values, f"nothing logged at {entity} {component}"
    return values[-1]


def last_frame(rows: Any, sequence_id: str) -> np.ndarray:
    return decode_jpeg(blob(last(rows, paths(sequence_id).image, "EncodedImage:blob")))


def class_map(rows: Any, entity: str, shape: tuple[int, ...]) -> np.ndarray:
    """The last class map logged at ``entity`` (u8 or u16, by its size)."""
    data = blob(last(rows, entity, "SegmentationImage:buffer"))
    dtype = np.uint8 if len(data) == shape[0] * shape[1] else np.uint16
    return np.frombuffer(data, dtype).reshape(shape[:2])


def colours(rows: Any, entity: str) -> dict[int, tuple[int, int, int]]:
    """Class id -> RGB of the annotation context that applies at ``entity``: the one logged
    there or at its nearest ancestor, as the viewer looks it up."""
    path = entity
    while path and not (path in rows and rows[path].values("AnnotationContext:context")):
        path = path.rsplit("/", 1)[0]
    assert path, f"no annotation context applies at {entity}"
    (ctx,) = rows[path].values("AnnotationContext:context")
    out = {}
    for entry in ctx[0] if isinstance(ctx[0], list) else ctx:
        rgba = int(entry["class_description"]["info"]["color"])
        out[int(entry["class_id"])] = ((rgba >> 24) & 255, (rgba >> 16) & 255, (rgba >> 8) & 255)
    return out


def panels_showing(shot: np.ndarray, frame: np.ndarray, expected: int,
                   min_similarity: float = 0.6) -> list[Rect]:
    """The views that show ``frame`` (row by row), asserting there are ``expected``; a view
    whose layers cover much of the frame correlates less with it (``min_similarity``)."""
    found = [r for r in image_panels(shot, frame.shape[1] / frame.shape[0])
             if similarity(shot, r, frame) > min_similarity]
    assert len(found) == expected, f"{len(found)} views show the frame, expected {expected}"
    return found


def assert_layer(shot: np.ndarray, rect: Rect, frame: np.ndarray, mask: np.ndarray,
                 colour: tuple[int, int, int], layer: str) -> None:
    """Where ``mask`` holds, the view shows ``colour`` over the frame at ``layer``'s
    opacity, and it differs visibly from the frame alone."""
    seen = layer_colour(shot, rect, mask)
    under = frame_colour(frame, rect, mask)
    assert seen is not None and under is not None, "the layer covers too few pixels to check"
    opacity = LAYER_STYLES[layer].opacity
    assert opacity is not None
    want = blend(under, colour, opacity)
    assert np.abs(seen - want).max() < COLOUR_TOLERANCE, (layer, seen, want, under)
    assert np.abs(seen - under).max() > 25, f"{layer} is hard to tell from the frame"


def test_demo_recording_shows_ground_truth_prediction_and_errors(
        scenes: Scenes, tmp_path: Path) -> None:
    rows, _, _ = read_rrd(scenes.demo)
    # The demo's recording opens at its first tab (the first sequence logged).
    teach = min((k.split("/runs/")[0][1:] for k in rows if "/runs/" in k and "/errors" in k),
                key=lambda s: list(rows).index("/" + s + "/image"))
    p = paths(teach)
    frame = last_frame(rows, teach)
    shot = shoot(scenes.demo, tmp_path / "demo.png")
    gt_view, pred_view, err_view = panels_showing(shot, frame, 3)
    table = colours(rows, p.root)
    gt = class_map(rows, p.ground_truth, frame.shape)
    obj = max(set(np.unique(gt)) - {C.BACKGROUND, C.VOID}, key=lambda c: (gt == c).sum())
    assert_layer(shot, gt_view, frame, gt == obj, table[int(obj)], "ground_truth")
    run = next(k.split("/runs/")[1].split("/")[0] for k in rows if k.startswith(p.root + "/runs/"))
    errors = class_map(rows, p.errors(run), frame.shape)
    error_colours = colours(rows, p.errors(run))
    for cls in (C.CORRECT, C.FALSE_POSITIVE, C.FALSE_NEGATIVE):
        if (errors == cls).sum() > 150:
            assert_layer(shot, err_view, frame, errors == cls, error_colours[cls], "errors")
    pred = class_map(rows, p.prediction(run), frame.shape)
    if (pred != 0).sum() > 150:
        assert_layer(shot, pred_view, frame, pred != 0, table[int(pred.max())], "prediction")
    assert gt_view.x < pred_view.x < err_view.x  # side by side, in the blueprint's order


def test_two_runs_side_by_side_with_errors_and_disagreement(scenes: Scenes,
                                                            tmp_path: Path) -> None:
    rows, _, _ = read_rrd(scenes.compare)
    p = paths(TEACH_SEQUENCE)
    frame = last_frame(rows, TEACH_SEQUENCE)
    shot = shoot(scenes.compare, tmp_path / "compare.png")
    # ground truth, then per run its prediction and errors, then the disagreement row
    views = panels_showing(shot, frame, 6, min_similarity=0.35)
    names = [r.name for r in scenes.runs]
    err_a, err_b = views[2], views[4]
    for name, view in zip(names, (err_a, err_b), strict=True):
        errors = class_map(rows, p.errors(name), frame.shape)
        table = colours(rows, p.errors(name))
        checked = 0
        for cls in (C.CORRECT, C.FALSE_POSITIVE, C.FALSE_NEGATIVE):
            if (errors == cls).sum() > 150:
                assert_layer(shot, view, frame, errors == cls, table[cls], "errors")
                checked += 1
        assert checked, f"{name}: no error class large enough to check"
    disagreement = views[5]
    assert disagreement.y > err_b.y  # below the image grid and the J/F/IoU plots


def test_robot_task_shows_the_arm_in_3d(scenes: Scenes, tmp_path: Path) -> None:
    rows, _, _ = read_rrd(scenes.robot)
    frame = last_frame(rows, ROBOT_SEQUENCE)
    shot = shoot(scenes.robot, tmp_path / "robot.png")
    (video,) = panels_showing(shot, frame, 1)
    # The robot row is below the video, its first view the 3D arm: KUKA orange there.
    w = shot.shape[1]
    arm_view = shot[video.y + video.h:, : w // 4]
    orange = ((np.abs(arm_view.astype(int) - (235, 110, 20)) < 40).all(axis=2))
    assert orange.sum() > 500, "no arm drawn in the 3D view"


def at_frame(rows: Any, entity: str, component: str, frame: int) -> Any:
    r = rows[entity]
    hits = [v for f, v in zip(r.frame, r.columns[component], strict=True)
            if f == frame and v is not None]
    return hits[-1] if hits else None


def test_live_recording_shows_the_camera_prediction_and_probability(
        scenes: Scenes, tmp_path: Path) -> None:
    from ivos_bench.live.rerun_log import IMAGE, PREDICTION

    rows, _, _ = read_rrd(scenes.live)
    shot = shoot(scenes.live, tmp_path / "live.png")
    # A live recording may open playing: find the frame the views show.
    r = rows[IMAGE]
    logged = [(f, decode_jpeg(blob(v))) for f, v in zip(r.frame, r.columns["EncodedImage:blob"],
                                                         strict=True) if v is not None]
    aspect = logged[0][1].shape[1] / logged[0][1].shape[0]
    rects = image_panels(shot, aspect)
    shown, frame = max(logged, key=lambda fv: sum(similarity(shot, q, fv[1]) for q in rects))
    camera, prediction = panels_showing(shot, frame, 2)
    assert camera.x < prediction.x
    data = at_frame(rows, PREDICTION, "SegmentationImage:buffer", shown)
    if data is None:  # opened on a teaching frame: its pseudo-labels are logged instead
        from ivos_bench.live.rerun_log import PSEUDO

        assert at_frame(rows, PSEUDO, "SegmentationImage:buffer", shown) is not None
        return
    mask = np.frombuffer(blob(data), np.uint8).reshape(frame.shape[:2])
    assert (mask != 0).sum() > 150
    foreground = {c.id: c.color for c in C.fixed_classes()}[C.FOREGROUND]
    assert_layer(shot, prediction, frame, mask != 0, foreground, "prediction")


def test_an_index_opens_in_rerun_through_the_importer(scenes: Scenes, tmp_path: Path) -> None:
    from ivos_bench import open_index

    idx = open_index(scenes.index)
    first = str(idx.sequences()["sequence_id"].iloc[0])
    frames = idx.frames(sequence=first)
    last_file = Path(idx.root) / str(frames["file"].iloc[-1])
    frame = decode_jpeg(last_file.read_bytes())
    shot = shoot(scenes.index / "meta" / "info.json", tmp_path / "index.png",
                 path_prefix=[scenes.loader_bin])
    panels_showing(shot, frame, 1)
