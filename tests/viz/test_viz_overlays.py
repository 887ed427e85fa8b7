"""Overlays: a run's errors against the ground truth, outlines, role colours, the legend,
and what the recording carries of them (read back from the .rrd)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from viz_fixtures import TASK, World, blob, log_task_and_teaching, read_rrd

from ivos_bench.viz import classes as C
from ivos_bench.viz import load_run
from ivos_bench.viz.blueprint import paths
from ivos_bench.viz.overlays import (
    LAYER_STYLES,
    VOID_VALUE,
    error_map,
    layer_classes,
    legend_rows,
    outline_polygons,
    render_legend,
)

labels = st.sampled_from([0, 1, 2, 3, VOID_VALUE])


def reference_errors(gt: np.ndarray, pred: np.ndarray, targets: set[int]) -> np.ndarray:
    """The documented rule, pixel by pixel."""
    out = np.zeros(gt.shape, np.uint8)
    for (y, x), g in np.ndenumerate(gt):
        p = pred[y, x]
        if g in targets:
            out[y, x] = C.CORRECT if p == g else C.FALSE_NEGATIVE
        if p in targets and p != g and g != VOID_VALUE:
            out[y, x] = C.FALSE_POSITIVE
    return out


@settings(max_examples=150, deadline=None)
@given(arrays(np.uint8, (6, 7), elements=labels), arrays(np.uint8, (6, 7), elements=labels),
       st.sets(st.sampled_from([1, 2, 3]), min_size=1), st.booleans())
def test_error_map_follows_the_documented_rule(gt: np.ndarray, pred: np.ndarray,
                                               targets: set[int], wide: bool) -> None:
    if wide:  # label maps of other integer types take the general path
        gt, pred = gt.astype(np.int32), pred.astype(np.uint16)
    got = error_map(gt, pred, targets)
    assert got.dtype == np.uint8 and np.array_equal(got, reference_errors(gt, pred, targets))


def test_error_map_ignores_other_objects_and_void() -> None:
    gt = np.array([[1, 1, 2, 255, 0]], np.uint8)
    pred = np.array([[1, 0, 1, 1, 2]], np.uint8)
    # object 2 is not a target: its pixel predicted as 2 is no error, void never is
    assert error_map(gt, pred, [1]).tolist() == [[C.CORRECT, C.FALSE_NEGATIVE,
                                                  C.FALSE_POSITIVE, 0, 0]]


def test_outlines_trace_each_class_at_pixel_centres() -> None:
    m = np.zeros((20, 30), np.uint16)
    m[2:8, 3:12] = 1301
    m[10:18, 15:25] = C.FOREGROUND
    polys = outline_polygons(m, labels={1301: "bottle1"})
    assert sorted(p.class_id for p in polys) == sorted([1301, C.FOREGROUND])
    for p in polys:
        filled = np.zeros(m.shape, np.uint8)
        cv2.fillPoly(filled, [np.round(p.points - 0.5).astype(np.int32)], 1)
        assert np.array_equal(filled.astype(bool), m == p.class_id)
    assert {p.label for p in polys} == {"bottle1", ""}
    # uint8 label values through a look-up table give the same outlines
    values = np.where(m == 1301, 1, np.where(m > 0, 2, 0)).astype(np.uint8)
    lut = np.zeros(256, np.uint16)
    lut[1], lut[2] = 1301, C.FOREGROUND
    same = outline_polygons(values, lut, {1301: "bottle1"})
    assert sorted((p.class_id, p.label, p.points.tolist()) for p in same) == \
        sorted((p.class_id, p.label, p.points.tolist()) for p in polys)


def test_distractors_are_greyed_and_labelled_in_their_sequence_only() -> None:
    plain = {c.id: c for c in C.class_table(["bottle1", "jar2"])}
    seq = {c.id: c for c in C.class_table(["bottle1", "jar2"], distractors=frozenset({"jar2"}))}
    jar, bottle = C.instance_class_id("jar2"), C.instance_class_id("bottle1")
    assert seq[jar].label == "jar2 (distractor)" and plain[jar].label == "jar2"
    assert seq[bottle] == plain[bottle]
    saturation = [max(c) - min(c) for c in (seq[jar].color, plain[jar].color)]
    assert saturation[0] < saturation[1] / 2  # mostly grey


def test_instance_colours_are_vivid_enough_to_read_over_a_frame() -> None:
    for name in ("bottle1", "bottle6", "mug3", "apple0", "widget7"):
        assert max(C.instance_color(name)) >= 0.75 * 255


def test_small_layer_contexts_hold_only_their_classes() -> None:
    ids = [c.id for c in layer_classes(C.CORRECT, C.FALSE_POSITIVE, C.FALSE_NEGATIVE)]
    assert ids == [C.BACKGROUND, C.CORRECT, C.FALSE_POSITIVE, C.FALSE_NEGATIVE]


def test_legend_lists_objects_then_the_layers_logged() -> None:
    table = C.class_table(["bottle1"])
    rows = legend_rows(table, [C.instance_class_id("bottle1"), C.ROLE_IDS["human"]],
                       predictions=True, errors=True, pseudo_labels=False, void=True)
    texts = [r.text for r in rows]
    assert texts[1:3] == ["bottle1", "human"]
    assert "false positive" in texts and "positive" not in texts and "void (not scored)" in texts
    pair = legend_rows(table, [], predictions=False, errors=False, pseudo_labels=False,
                       void=False, disagreements=[("motion", "mine")])
    assert [r.text for r in pair][1:] == ["motion vs mine", "only motion", "only mine"]
    assert pair[2].color == {c.id: c.color for c in table}[C.ONLY_A]
    img = render_legend(rows)
    assert img.shape == (12 + 26 * len(rows), 300, 3) and img.dtype == np.uint8
    red = {c.id: c.color for c in table}[C.FALSE_POSITIVE]
    assert ((img == red).all(axis=2)).sum() >= 16 * 16  # its swatch


def test_recording_carries_errors_outlines_styles_and_legend(world: World,
                                                            tmp_path: Path) -> None:
    layout, teach = log_task_and_teaching(world, tmp_path / "o.rrd")
    run = load_run(world.run_dir)
    rows, _, _ = read_rrd(tmp_path / "o.rrd")
    p = paths(TASK)
    (r,) = layout.runs
    assert r.errors and layout.legend and teach.legend
    errors = rows[p.errors(r.name)]
    pred = rows[p.prediction(r.name)]
    gt = rows[p.ground_truth]
    err_frames = errors.frames_with("SegmentationImage:buffer")
    # errors on the predicted frames that have ground truth, nowhere else
    assert err_frames and set(err_frames) == (set(pred.frames_with("SegmentationImage:buffer"))
                                              & set(gt.frames_with("SegmentationImage:buffer")))
    scores = run.sequence_scores(TASK)
    targets = sorted({int(o) for o in scores["object_id"]})
    names = {int(f): str(n) for f, n in zip(world.index.frames(sequence=TASK)["frame_index"],
                                            world.index.frames(sequence=TASK)["name"],
                                            strict=True)}
    from ivos_bench.masks import read_label_png

    for f, data in zip(err_frames, errors.values("SegmentationImage:buffer"), strict=True):
        truth = world.index.mask(TASK, f)
        predicted = read_label_png(run.prediction_files(TASK)[names[f]])
        logged = np.frombuffer(blob(data), np.uint8).reshape(truth.shape)
        assert np.array_equal(logged, error_map(truth, predicted, targets))
    assert errors.values("SegmentationImage:opacity") == [[LAYER_STYLES["errors"].opacity]]
    assert pred.values("SegmentationImage:opacity") == [
        [np.float32(LAYER_STYLES["prediction"].opacity)]]
    (ctx,) = errors.values("AnnotationContext:context")
    assert len(ctx[0] if isinstance(ctx[0], list) else ctx) == 4
    outline = rows[p.prediction_outline(r.name)]
    assert outline.frames_with("LineStrips2D:strips") == pred.frames_with(
        "SegmentationImage:buffer")
    assert rows[p.legend].values("Image:buffer")
