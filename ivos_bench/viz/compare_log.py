"""Two runs compared, in rerun: per-frame J difference, a summary document, and where their
predictions disagree (the numbers come from :mod:`ivos_bench.viz.compare`).

Entities, for a sequence root ``S`` and runs A (the first ``--run``) and B, under
``S/compare/<A> vs <B>`` (one escaped path part):

- ``dJ``: ``Scalars``, the frame's dJ = J_A - J_B (mean over the objects both scored), on
  ``frame`` and ``time``; ``dJ/<object>`` per object when several objects are compared;
- ``summary``: a static markdown ``TextDocument`` (counts and the top frames by |dJ|);
- ``disagreement``: a ``SegmentationImage`` on every frame both runs predicted, class
  :data:`~ivos_bench.viz.classes.ONLY_A` where only A predicts foreground,
  :data:`~ivos_bench.viz.classes.ONLY_B` where only B does, 0 elsewhere.

With more than two runs each later run is compared against the first.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ivos_bench.errors import IvosError
from ivos_bench.masks import read_label_png
from ivos_bench.storage import AnyPath
from ivos_bench.viz import classes as C
from ivos_bench.viz import overlays
from ivos_bench.viz.compare import (
    CompareSummary,
    Comparison,
    compare_scores,
    disagreement_map,
    run_pairs,
    summarize,
    summary_markdown,
)
from ivos_bench.viz.log import (
    DEFAULT_BATCH,
    SequenceTimeline,
    log_scalars,
    log_segmentations,
    log_series_style,
)
from ivos_bench.viz.runs import Run


@dataclass(frozen=True)
class ComparisonLayout:
    """What was logged of one pair of runs on one sequence (``SequenceLayout.comparisons``):
    the runs, the objects with a dJ series of their own, whether a disagreement layer
    was logged, and the summary."""

    run_a: str
    run_b: str
    summary: CompareSummary
    objects: tuple[str, ...] = ()
    disagreement: bool = False


def pair_root(root: str, run_a: str, run_b: str) -> str:
    """``<root>/compare/<A> vs <B>`` (the pair's name is one escaped path part)."""
    return f"{root}/compare/{rr.escape_entity_path_part(f'{run_a} vs {run_b}')}"


def log_dj(rec: rr.RecordingStream, root: str, timeline: SequenceTimeline,
           comparison: Comparison) -> tuple[str, ...]:
    """Log the frame dJ series and, when several objects are compared, one per object.
    Returns the object labels that got a series."""
    pair = pair_root(root, comparison.run_a, comparison.run_b)
    a, b = comparison.run_a, comparison.run_b
    frames = comparison.frames["frame_index"].to_numpy(np.int64)
    log_series_style(rec, f"{pair}/dJ", f"{a} − {b}")
    log_scalars(rec, f"{pair}/dJ", frames, timeline.times_of(frames),
                comparison.frames["dJ"].to_numpy(np.float64))
    objects = comparison.objects
    labels = tuple(dict.fromkeys(objects.sort_values("object_id", kind="stable")["label"]))
    if len(labels) < 2:
        return ()
    for label in labels:
        rows = objects[objects["label"] == label]
        entity = f"{pair}/dJ/{rr.escape_entity_path_part(label)}"
        f = rows["frame_index"].to_numpy(np.int64)
        log_series_style(rec, entity, f"{a} − {b} {label}")
        log_scalars(rec, entity, f, timeline.times_of(f), rows["dJ"].to_numpy(np.float64))
    return labels


def log_summary(rec: rr.RecordingStream, root: str, summary: CompareSummary) -> None:
    """The summary as a static markdown document at ``<pair>/summary``."""
    rec.log(f"{pair_root(root, summary.run_a, summary.run_b)}/summary",
            rr.TextDocument(summary_markdown(summary), media_type=rr.MediaType.MARKDOWN),
            static=True)


def log_disagreement(rec: rr.RecordingStream, root: str, timeline: SequenceTimeline,
                     run_a: Run, run_b: Run, sequence_id: str, frame_of: dict[str, int],
                     *, batch: int = DEFAULT_BATCH) -> int:
    """Log the disagreement map of every frame both runs predicted (frame names in
    ``frame_of``); returns the frames logged."""
    files_a, files_b = run_a.prediction_files(sequence_id), run_b.prediction_files(sequence_id)
    names = sorted((n for n in files_a.keys() & files_b.keys() if n in frame_of),
                   key=lambda n: frame_of[n])
    if not names:
        return 0
    pairs: list[tuple[AnyPath, AnyPath]] = [(files_a[n], files_b[n]) for n in names]

    def maps() -> Iterator[np.ndarray]:
        for fa, fb in pairs:
            pa, pb = read_label_png(fa), read_label_png(fb)
            try:
                yield disagreement_map(pa, pb, C.ONLY_A, C.ONLY_B)
            except IvosError as exc:
                raise IvosError(f"{exc.message} (the prediction of {run_b.name} is {fb})",
                                file=fa) from exc
    entity = f"{pair_root(root, run_a.name, run_b.name)}/disagreement"
    n = log_segmentations(rec, entity, timeline, [frame_of[n] for n in names], maps(),
                          batch=batch)
    overlays.log_layer_style_and_classes(rec, entity, "errors", C.ONLY_A, C.ONLY_B)
    return n


def log_comparisons(rec: rr.RecordingStream, root: str, timeline: SequenceTimeline,
                    runs: Sequence[Run], sequence_id: str, frame_of: dict[str, int],
                    *, batch: int = DEFAULT_BATCH) -> list[ComparisonLayout]:
    """Compare each later run with the first on one sequence, where both have scores of
    it: the dJ series, the summary and the disagreement layer. Returns one layout per
    pair compared."""
    out = []
    for a, b in run_pairs(list(runs)):
        sa, sb = a.sequence_scores(sequence_id), b.sequence_scores(sequence_id)
        if sa.empty or sb.empty:
            continue
        comparison = compare_scores(sa, sb, a.name, b.name)
        summary = summarize(sequence_id, comparison)
        objects = log_dj(rec, root, timeline, comparison)
        log_summary(rec, root, summary)
        shown = log_disagreement(rec, root, timeline, a, b, sequence_id, frame_of,
                                 batch=batch) > 0
        out.append(ComparisonLayout(a.name, b.name, summary, objects, shown))
    return out


def comparison_rows(root: str, comparisons: Sequence[ComparisonLayout]) -> list[rrb.Container]:
    """One blueprint row per pair: the dJ time series, the summary document and (where
    logged) the disagreement over the frame."""
    rows: list[rrb.Container] = []
    for c in comparisons:
        pair = pair_root(root, c.run_a, c.run_b)
        views: list[rrb.View] = [
            rrb.TimeSeriesView(name=f"J difference ({c.run_a} − {c.run_b})", origin=f"{pair}/dJ"),
            rrb.TextDocumentView(name=f"{c.run_a} vs {c.run_b}: summary",
                                 origin=f"{pair}/summary")]
        if c.disagreement:
            views.append(rrb.Spatial2DView(
                name=f"{c.run_a} vs {c.run_b}: disagreement", origin=root,
                contents=[f"{root}/image", f"{pair}/disagreement"]))
        rows.append(rrb.Horizontal(*views))
    return rows
