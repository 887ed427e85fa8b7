"""The viewer layout (rerun.blueprint): per sequence, image views side by side on top
(ground truth with polygons, each run's prediction, probabilities, pseudo-labels) and
time series below (J, F, IoU per run; robot joint position/velocity/acceleration).

:class:`SequenceLayout` records what was logged for one sequence; the logging functions
return it and :func:`make_blueprint` turns a list of them into a blueprint (one tab per
sequence when there are several). Entity paths are built by :func:`paths`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import rerun as rr
import rerun.blueprint as rrb

from ivos_bench.viz.compare_log import ComparisonLayout, comparison_rows
from ivos_bench.viz.log import entity_path


def _join(root: str, *names: str | None) -> str:
    """``root`` plus each non-empty name as ONE escaped path part (a ``/`` in a run name
    or label does not nest)."""
    return root + "".join("/" + rr.escape_entity_path_part(n) for n in names if n)


@dataclass(frozen=True)
class Paths:
    """Entity paths of one sequence (all absolute)."""

    root: str

    @property
    def image(self) -> str:
        return f"{self.root}/image"

    @property
    def ground_truth(self) -> str:
        return f"{self.root}/ground_truth"

    @property
    def polygons(self) -> str:
        return f"{self.root}/polygons"

    def run(self, run: str) -> str:
        return _join(self.root, "runs", run)

    def prediction(self, run: str) -> str:
        return f"{self.run(run)}/prediction"

    def prediction_outline(self, run: str) -> str:
        return f"{self.run(run)}/prediction_outline"

    def errors(self, run: str) -> str:
        """The run's errors against the ground truth (correct / false positive / negative)."""
        return f"{self.run(run)}/errors"

    @property
    def legend(self) -> str:
        return f"{self.root}/legend"

    def probability(self, run: str, label: str) -> str:
        return _join(self.run(run), "probability", label)

    def pseudo_labels(self, run: str) -> str:
        return f"{self.run(run)}/pseudo_labels"

    def soft_pseudo_labels(self, run: str) -> str:
        return f"{self.run(run)}/pseudo_labels_soft"

    def score(self, metric: str, run: str | None = None, label: str | None = None) -> str:
        """``<seq>/scores/<metric>[/<run>[/<object label>]]``."""
        return _join(self.root, "scores", metric, run, label)

    def robot(self, quantity: str, joint: str | None = None) -> str:
        """``<seq>/robot/<quantity>[/<joint>]``; quantities ``position velocity acceleration
        waypoints recorded``."""
        return _join(self.root, "robot", quantity, joint)

    def robot_3d(self, part: str | None = None) -> str:
        """``<seq>/robot/arm[/<part>]``: the arm drawn in 3D (:mod:`ivos_bench.viz.robot_3d`)."""
        return _join(self.root, "robot", "arm", part)


def paths(sequence_id: str) -> Paths:
    """Entity paths of a sequence: its id's parts, escaped, under ``/``."""
    return Paths(entity_path(sequence_id))


@dataclass
class RunLayout:
    """What was logged of one run on one sequence."""

    name: str
    prediction: bool = False
    errors: bool = False
    probabilities: list[str] = field(default_factory=list)  # object labels
    pseudo_labels: bool = False
    soft_pseudo_labels: bool = False
    scores: bool = False


@dataclass
class SequenceLayout:
    """What was logged of one sequence (returned by ``log_sequence``)."""

    sequence_id: str
    ground_truth: bool = False
    polygons: bool = False
    robot: bool = False
    legend: bool = False
    robot_3d: str | None = None  # the robot model of the arm drawn in 3D, None: no arm
    runs: list[RunLayout] = field(default_factory=list)
    #: runs compared (each later run against the first), ivos_bench.viz.compare_log
    comparisons: list[ComparisonLayout] = field(default_factory=list)

    @property
    def paths(self) -> Paths:
        return paths(self.sequence_id)


def _image_view(name: str, p: Paths, *layers: str) -> rrb.Spatial2DView:
    return rrb.Spatial2DView(name=name, origin=p.root, contents=[p.image, *layers])


def sequence_view(layout: SequenceLayout) -> rrb.Container:
    """The layout of one sequence: image views in a row, time series rows below."""
    p = layout.paths
    images: list[rrb.View] = [
        _image_view("ground truth" if layout.ground_truth else "frames", p,
                    *([p.ground_truth] if layout.ground_truth else []),
                    *([p.polygons] if layout.polygons else []))]
    for r in layout.runs:
        if r.prediction:
            images.append(_image_view(f"{r.name}: prediction", p, p.prediction(r.name),
                                      p.prediction_outline(r.name)))
        if r.errors:
            images.append(_image_view(f"{r.name}: errors", p, p.errors(r.name)))
        for label in r.probabilities:
            images.append(rrb.Spatial2DView(name=f"{r.name}: probability {label}", origin=p.root,
                                            contents=[p.probability(r.name, label)]))
        if r.pseudo_labels:
            images.append(_image_view(f"{r.name}: pseudo-labels", p,
                                      f"{p.pseudo_labels(r.name)}/**"))
        if r.soft_pseudo_labels:
            images.append(rrb.Spatial2DView(name=f"{r.name}: soft pseudo-labels", origin=p.root,
                                            contents=[f"{p.soft_pseudo_labels(r.name)}/**"]))
    # More than three views read better as a grid than as one thin row.
    top: rrb.Container = (rrb.Horizontal(*images) if len(images) <= 3 else
                          rrb.Grid(*images, grid_columns=max(2, math.ceil(math.sqrt(len(images))))))
    if layout.legend:  # a narrow column at the right of the image views
        top = rrb.Horizontal(top, rrb.Spatial2DView(name="legend", origin=p.legend,
                                                    contents=[p.legend]),
                             column_shares=[5.0, 1.0])
    rows: list[rrb.Container | rrb.View] = [top]
    if any(r.scores for r in layout.runs):
        rows.append(rrb.Horizontal(*[
            rrb.TimeSeriesView(name=metric, origin=p.score(metric))
            for metric in ("J", "F", "IoU")]))
    rows.extend(comparison_rows(p.root, layout.comparisons))
    if layout.robot:
        arm: list[rrb.View] = [rrb.Spatial3DView(
            name=f"robot arm ({layout.robot_3d})", origin=p.robot_3d(),
            contents=[f"{p.robot_3d()}/**"])] if layout.robot_3d else []
        rows.append(rrb.Horizontal(
            *arm,
            rrb.TimeSeriesView(name="joint position [rad]", origin=p.robot("position"),
                               contents=[f"{p.robot('position')}/**", f"{p.robot('waypoints')}/**",
                                         f"{p.robot('recorded')}/**"]),
            rrb.TimeSeriesView(name="joint velocity [rad/s]", origin=p.robot("velocity")),
            rrb.TimeSeriesView(name="joint acceleration [rad/s²]",
                               origin=p.robot("acceleration"))))
    shares = [2.0] + [1.0] * (len(rows) - 1)
    return rrb.Vertical(*rows, row_shares=shares, name=layout.sequence_id)


def make_blueprint(layouts: list[SequenceLayout]) -> rrb.Blueprint:
    """One blueprint for a recording: a tab per sequence, the ``frame`` timeline active."""
    views = [sequence_view(lay) for lay in layouts]
    if not views:
        root: rrb.Container | rrb.View = rrb.Spatial2DView(name="empty", origin="/")
    elif len(views) == 1:
        root = views[0]
    else:
        root = rrb.Tabs(*views, active_tab=0)
    # The views get the window: the blueprint and selection panels start hidden and the
    # time panel collapsed to its play bar (each reopens from the viewer's top bar).
    return rrb.Blueprint(root, rrb.BlueprintPanel(state="hidden"),
                         rrb.SelectionPanel(state="hidden"),
                         rrb.TimePanel(timeline="frame", state="collapsed"))
