"""How the 2D layers are drawn so that they read at a glance over the frame.

- :data:`LAYER_STYLES`: opacity and draw order per layer (ground truth, prediction, errors,
  pseudo-labels, outlines), logged once per entity as static components.
- :func:`error_map`: a run's errors on one frame against the ground truth, as class ids
  :data:`~ivos_bench.viz.classes.CORRECT`, ``FALSE_POSITIVE``, ``FALSE_NEGATIVE``.
- :func:`outline_polygons`: the outline of each class of a class map (OpenCV contours).
- :func:`render_legend`: an RGB legend image, a swatch and a label per row.

The arrays here are plain numpy; only the ``log_*`` helpers touch rerun.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import rerun as rr

from ivos_bench.viz import classes as C
from ivos_bench.viz.log import Polygon, annotation_context

#: The ground truth's void value (docs/index-schema.md: 255 in the index's label maps).
VOID_VALUE = 255


@dataclass(frozen=True)
class LayerStyle:
    """Opacity (0..1) of a segmentation layer and its draw order (higher is on top; rerun
    draws images at -10 by default)."""

    opacity: float | None
    draw_order: float


LAYER_STYLES: dict[str, LayerStyle] = {
    "ground_truth": LayerStyle(0.45, 1.0),
    "pseudo_labels": LayerStyle(0.55, 1.0),
    "prediction": LayerStyle(0.55, 2.0),
    "errors": LayerStyle(0.75, 3.0),
    "polygons": LayerStyle(None, 4.0),
    "outline": LayerStyle(None, 5.0),
}
#: Line width of outlines, in UI points (independent of the zoom).
OUTLINE_UI_POINTS = 1.5


def _segmentation_style(layer: str) -> rr.SegmentationImage:
    style = LAYER_STYLES[layer]
    return rr.SegmentationImage.from_fields(opacity=style.opacity, draw_order=style.draw_order)


def log_segmentation_style(rec: rr.RecordingStream, entity: str, layer: str) -> None:
    """Log ``layer``'s opacity and draw order (static) at a ``SegmentationImage`` entity."""
    rec.log(entity, _segmentation_style(layer), static=True)


def log_outline_style(rec: rr.RecordingStream, entity: str, layer: str = "outline") -> None:
    """Log a line width and draw order (static) at a ``LineStrips2D`` entity."""
    rec.log(entity, rr.LineStrips2D.from_fields(radii=rr.Radius.ui_points(OUTLINE_UI_POINTS),
                                                draw_order=LAYER_STYLES[layer].draw_order,
                                                show_labels=False),
            static=True)


def layer_classes(*ids: int) -> list[C.ClassInfo]:
    """A small annotation context of fixed classes (background always included), for a
    layer that draws only these ids: the errors (``CORRECT, FALSE_POSITIVE,
    FALSE_NEGATIVE``), two runs' disagreement (``ONLY_A, ONLY_B``).

    Such a layer gets a context of its own at its entity: under the sequence's context
    (hundreds of ids) the rerun 0.41 viewer drew these small ids in other classes' colours
    when a ground-truth map was in the same view (seen in its screenshots; the screenshot
    tests check the colours)."""
    keep = {C.BACKGROUND, *ids}
    return [c for c in C.fixed_classes() if c.id in keep]


def log_layer_style_and_classes(rec: rr.RecordingStream, entity: str, layer: str,
                                *ids: int) -> None:
    """Log ``layer``'s style and the :func:`layer_classes` of ``ids`` at ``entity``, as one
    static row (two rows could reach the file in either order)."""
    rec.log(entity, _segmentation_style(layer), annotation_context(layer_classes(*ids)),
            static=True)


def _member(values: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """``np.isin(values, ids)``; a few ids (the usual one to three objects) are compared
    one by one, which is several times faster on a frame."""
    if ids.size > 4:
        return np.isin(values, ids)
    out = np.zeros(values.shape, bool)
    for i in ids.tolist():  # a Python int keeps the comparison in the map's own dtype
        out |= values == i
    return out


def error_map(ground_truth: np.ndarray, prediction: np.ndarray,
              targets: Iterable[int]) -> np.ndarray:
    """A run's errors on one frame, as a uint8 class map (its classes are all < 256).

    ``ground_truth`` holds the index's object ids (255 void), ``prediction`` the run's
    object ids (docs/runs.md), both (H, W). Only ``targets`` (the objects the run was
    scored on) count: a pixel of a target in the ground truth is CORRECT when the
    prediction names the same object there, else FALSE_NEGATIVE; a pixel where the
    prediction names a target the ground truth does not have is FALSE_POSITIVE (a wrong
    object counts as a false positive), except on void pixels. Everything else is 0.
    """
    gt = np.asarray(ground_truth)
    pred = np.asarray(prediction)
    if gt.shape != pred.shape or gt.ndim != 2:
        raise ValueError(f"ground truth {gt.shape} and prediction {pred.shape} differ")
    ids = np.fromiter((int(t) for t in targets), dtype=np.int64)
    same = gt == pred
    gt_target = _member(gt, ids)
    out = np.zeros(gt.shape, dtype=np.uint8)
    out[gt_target] = C.FALSE_NEGATIVE
    out[gt_target & same] = C.CORRECT
    out[_member(pred, ids) & ~same & (gt != VOID_VALUE)] = C.FALSE_POSITIVE
    return out


def outline_polygons(label_map: np.ndarray, class_of: np.ndarray | None = None,
                     labels: dict[int, str] | None = None, *,
                     min_points: int = 3) -> list[Polygon]:
    """The outlines (outer and holes) of each non-zero value of ``label_map``: one closed
    :class:`~ivos_bench.viz.log.Polygon` per contour, vertices at pixel centres (x + 0.5,
    y + 0.5, rerun's pixel coordinates). A value's class id is ``class_of[value]`` (a
    look-up table), else the value itself; its label ``labels[class id]``."""
    import cv2

    m = np.asarray(label_map)
    present = (np.flatnonzero(np.bincount(m.ravel(), minlength=256)) if m.dtype == np.uint8
               else np.unique(m))
    out: list[Polygon] = []
    for value in present:
        cid = int(class_of[value]) if class_of is not None else int(value)
        if value == 0 or cid == C.BACKGROUND:
            continue
        mask = (m == value).astype(np.uint8)
        contours, _ = cv2.findContours(mask, cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
        label = (labels or {}).get(cid, "")
        for c in contours:
            if len(c) >= min_points:
                out.append(Polygon(c.reshape(-1, 2).astype(np.float32) + 0.5, label, cid))
    return out


@dataclass(frozen=True)
class LegendRow:
    """One legend row: a colour swatch (or none for a heading) and its text."""

    text: str
    color: tuple[int, int, int] | None = None


_LEGEND_BG = (24, 24, 28)
_ROW_PX = 26
_SWATCH_PX = 16
_LEGEND_WIDTH = 300


def render_legend(rows: Sequence[LegendRow]) -> np.ndarray:
    """An (H, 300, 3) uint8 RGB image: headings in grey, then a swatch and a label per row
    (OpenCV's Hershey font; non-ASCII characters are replaced by ``?``)."""
    import cv2

    height = 12 + _ROW_PX * max(1, len(rows))
    img = np.empty((height, _LEGEND_WIDTH, 3), dtype=np.uint8)
    img[:] = _LEGEND_BG
    for i, row in enumerate(rows):
        y0 = 8 + i * _ROW_PX
        text = row.text.encode("ascii", "replace").decode("ascii")
        if row.color is None:
            cv2.putText(img, text, (8, y0 + 17), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                        (170, 170, 170), 1, cv2.LINE_AA)
            continue
        cv2.rectangle(img, (12, y0 + 3), (12 + _SWATCH_PX, y0 + 3 + _SWATCH_PX),
                      tuple(int(v) for v in row.color), thickness=-1)
        cv2.putText(img, text, (40, y0 + 17), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (235, 235, 235), 1, cv2.LINE_AA)
    return img


def legend_rows(table: Sequence[C.ClassInfo], object_ids: Sequence[int], *,
                predictions: bool, errors: bool, pseudo_labels: bool,
                void: bool, disagreements: Sequence[tuple[str, str]] = ()) -> list[LegendRow]:
    """The legend of one sequence: its annotated objects (``object_ids`` are class ids, in
    their order), then the layers that were logged; ``disagreements`` are the (A, B) run
    names of the disagreement layers, so their colours are named after the runs."""
    by_id = {c.id: c for c in table}
    rows = [LegendRow("ground truth / prediction")]
    seen: set[int] = set()
    for cid in object_ids:
        if cid in by_id and cid not in seen:
            seen.add(cid)
            rows.append(LegendRow(by_id[cid].label, by_id[cid].color))
    if void:
        rows.append(LegendRow("void (not scored)", by_id[C.VOID].color))
    if predictions:
        rows.append(LegendRow("prediction: fill + outline"))
    if errors:
        rows += [LegendRow("errors vs ground truth"),
                 LegendRow("correct", by_id[C.CORRECT].color),
                 LegendRow("false positive", by_id[C.FALSE_POSITIVE].color),
                 LegendRow("false negative", by_id[C.FALSE_NEGATIVE].color)]
    if pseudo_labels:
        rows += [LegendRow("teacher's pseudo-labels"),
                 LegendRow("positive", by_id[C.PSEUDO_POSITIVE].color),
                 LegendRow("negative", by_id[C.PSEUDO_NEGATIVE].color),
                 LegendRow("ignored", by_id[C.VOID].color)]
    for run_a, run_b in disagreements:
        rows += [LegendRow(f"{run_a} vs {run_b}"),
                 LegendRow(f"only {run_a}", by_id[C.ONLY_A].color),
                 LegendRow(f"only {run_b}", by_id[C.ONLY_B].color)]
    return rows


def log_legend(rec: rr.RecordingStream, entity: str, rows: Sequence[LegendRow]) -> None:
    """Log the legend image (static) at ``entity``."""
    rec.log(entity, rr.Image(render_legend(rows), color_model="RGB"), static=True)
