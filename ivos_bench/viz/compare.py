"""Two runs compared on one sequence: per-frame J of each and their difference.

Pure pandas/numpy (no rerun): :func:`compare_scores` joins two runs' per-frame score
tables (``scores.parquet`` rows of one sequence, docs/runs.md) on ``(frame_index,
object_id)``; :func:`top_differences` picks the frames where they differ most;
:func:`summarize` condenses both into a :class:`CompareSummary`, which
:func:`format_summaries` turns into the lines ``ivos-bench view`` prints. Run A is the
first run of a pair, B the second; ``dJ = J_A - J_B`` (positive: A is better).
Logging to rerun is in :mod:`ivos_bench.viz.compare_log`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
import pandas as pd

from ivos_bench.errors import IvosError
from ivos_bench.viz.classes import object_label

T = TypeVar("T")

#: |dJ| at or below this counts as equal.
EQUAL_TOL = 1e-9
#: Frames kept in a summary's top list.
TOP_K = 10

_KEY = ["frame_index", "object_id"]


@dataclass(frozen=True)
class Comparison:
    """Run A against run B on one sequence.

    ``objects``: one row per (frame, object) both runs scored, sorted by ``frame_index,
    object_id``: columns ``frame_index, object_id, label, J_A, J_B, dJ``. ``frames``: one
    row per frame of ``objects``, sorted: ``frame_index, J_A, J_B, dJ`` (means over the
    frame's compared objects; NaN J are skipped, a frame of NaN only has NaN). ``only_a``
    / ``only_b``: frames scored by that run and not at all by the other; ``unmatched_a``
    / ``unmatched_b``: rows (object-frames) of that run with no partner in the other
    (those of ``only_a``/``only_b`` included).
    """

    run_a: str
    run_b: str
    objects: pd.DataFrame
    frames: pd.DataFrame
    only_a: tuple[int, ...]
    only_b: tuple[int, ...]
    unmatched_a: int
    unmatched_b: int


def _keyed(scores: pd.DataFrame, run: str) -> pd.DataFrame:
    missing = [c for c in (*_KEY, "J") if c not in scores.columns]
    if missing:
        raise IvosError(f"scores of run {run!r} lack column(s) {', '.join(missing)}")
    df = pd.DataFrame({
        "frame_index": scores["frame_index"].to_numpy(np.int64),
        "object_id": scores["object_id"].to_numpy(np.int64),
        "instance": (scores["instance"].to_numpy(object) if "instance" in scores.columns
                     else np.full(len(scores), None, dtype=object)),
        "J": scores["J"].to_numpy(np.float64)})
    dupes = df[df.duplicated(_KEY, keep=False)]
    if len(dupes):
        f, o = (int(v) for v in dupes.iloc[0][_KEY])
        raise IvosError(f"run {run!r} scores frame {f} object {o} more than once")
    return df


def compare_scores(scores_a: pd.DataFrame, scores_b: pd.DataFrame, run_a: str = "A",
                   run_b: str = "B") -> Comparison:
    """Join two runs' score rows of ONE sequence (columns ``frame_index, object_id, J``,
    optionally ``instance``; a ``sequence_id`` column is not checked) on the
    (frame, object) pairs both scored. A run scoring a pair twice is an IvosError."""
    a, b = _keyed(scores_a, run_a), _keyed(scores_b, run_b)
    both = a.merge(b, on=_KEY, how="inner", suffixes=("_A", "_B"))
    both = both.sort_values(_KEY, kind="stable").reset_index(drop=True)
    instance = both["instance_A"].where(both["instance_A"].notna(), both["instance_B"])
    objects = pd.DataFrame({
        "frame_index": both["frame_index"].astype(np.int64),
        "object_id": both["object_id"].astype(np.int64),
        "label": [object_label(o, i) for o, i in zip(both["object_id"], instance, strict=True)],
        "J_A": both["J_A"].astype(np.float64),
        "J_B": both["J_B"].astype(np.float64)})
    objects["dJ"] = objects["J_A"] - objects["J_B"]
    frames = (objects.groupby("frame_index", sort=True)[["J_A", "J_B", "dJ"]].mean()
              .reset_index())
    frames["frame_index"] = frames["frame_index"].astype(np.int64)
    fa, fb = set(a["frame_index"].tolist()), set(b["frame_index"].tolist())
    return Comparison(run_a, run_b, objects, frames,
                      only_a=tuple(sorted(fa - fb)), only_b=tuple(sorted(fb - fa)),
                      unmatched_a=len(a) - len(both), unmatched_b=len(b) - len(both))


@dataclass(frozen=True)
class TopFrame:
    """One frame of a top list: the frame's mean J of each run and their difference."""

    frame_index: int
    J_A: float
    J_B: float
    dJ: float

    @property
    def better(self) -> str:
        """``"A"``, ``"B"`` or ``"equal"`` (|dJ| <= :data:`EQUAL_TOL`)."""
        return _better(self.dJ)


def _better(dj: float) -> str:
    return "A" if dj > EQUAL_TOL else "B" if dj < -EQUAL_TOL else "equal"


def top_differences(frames: pd.DataFrame, k: int = TOP_K) -> list[TopFrame]:
    """The ``k`` frames of a per-frame table (``frame_index, J_A, J_B, dJ``, as
    :attr:`Comparison.frames`) with the largest |dJ|, largest first; equal |dJ| in frame
    order. Frames of NaN dJ are left out."""
    if k <= 0 or frames.empty:
        return []
    df = frames[np.isfinite(frames["dJ"].to_numpy(np.float64))]
    order = np.lexsort((df["frame_index"].to_numpy(np.int64),
                        -np.abs(df["dJ"].to_numpy(np.float64))))[:k]
    rows = df.iloc[order]
    return [TopFrame(int(f), float(ja), float(jb), float(dj)) for f, ja, jb, dj in
            zip(rows["frame_index"], rows["J_A"], rows["J_B"], rows["dJ"], strict=True)]


@dataclass(frozen=True)
class CompareSummary:
    """Run A against run B on one sequence, per frame (each frame's mean over the objects
    both scored). ``frames_compared``: frames both scored; ``mean_dJ``: mean of the
    frames' dJ (NaN when none); ``a_better``/``b_better``/``equal``: frames whose dJ is
    above / below / within :data:`EQUAL_TOL` of 0 (frames of NaN dJ in none);
    ``only_a``/``only_b``: frames one run scored and the other did not; ``top``: as
    :func:`top_differences`."""

    sequence_id: str
    run_a: str
    run_b: str
    frames_compared: int
    mean_dJ: float
    a_better: int
    b_better: int
    equal: int
    only_a: tuple[int, ...]
    only_b: tuple[int, ...]
    top: tuple[TopFrame, ...]


def summarize(sequence_id: str, comparison: Comparison, k: int = TOP_K) -> CompareSummary:
    """The :class:`CompareSummary` of a comparison."""
    dj = comparison.frames["dJ"].to_numpy(np.float64)
    finite = dj[np.isfinite(dj)]
    return CompareSummary(
        sequence_id, comparison.run_a, comparison.run_b,
        frames_compared=len(dj),
        mean_dJ=float(finite.mean()) if finite.size else math.nan,
        a_better=int((finite > EQUAL_TOL).sum()), b_better=int((finite < -EQUAL_TOL).sum()),
        equal=int((np.abs(finite) <= EQUAL_TOL).sum()),
        only_a=comparison.only_a, only_b=comparison.only_b,
        top=tuple(top_differences(comparison.frames, k)))


def run_pairs(runs: Sequence[T]) -> list[tuple[T, T]]:
    """The pairs compared among runs (names or runs) in ``--run`` order: each later run
    against the first (A = the first run); none for fewer than two runs."""
    return [(runs[0], r) for r in runs[1:]]


def _signed(x: float) -> str:
    return "nan" if math.isnan(x) else f"{x:+.4f}"


def _frame_list(frames: tuple[int, ...], most: int = 20) -> str:
    shown = ", ".join(str(f) for f in frames[:most])
    return shown + (f", ... ({len(frames)} in all)" if len(frames) > most else "")


def summary_markdown(summary: CompareSummary) -> str:
    """The summary as a markdown document: which run is A and B, the counts, the frames
    scored by one run only, and the top frames (frame, J_A, J_B, dJ, better)."""
    s = summary
    lines = [f"# {s.run_a} vs {s.run_b}", "",
             f"`{s.sequence_id}`: A = **{s.run_a}** (the first `--run`), "
             f"B = **{s.run_b}**; dJ = J_A - J_B per frame (mean over the objects both "
             "runs scored).", "",
             "| frames compared | mean dJ | A better | B better | equal |",
             "|---:|---:|---:|---:|---:|",
             f"| {s.frames_compared} | {_signed(s.mean_dJ)} | {s.a_better} | {s.b_better} "
             f"| {s.equal} |", ""]
    for run, frames in (("A", s.only_a), ("B", s.only_b)):
        if frames:
            lines += [f"Frames scored by {run} only ({len(frames)}): {_frame_list(frames)}", ""]
    if s.top:
        lines += [f"## Top {len(s.top)} frames by |dJ|", "",
                  "| frame | J_A | J_B | dJ | better |", "|---:|---:|---:|---:|:---|"]
        name = {"A": f"A ({s.run_a})", "B": f"B ({s.run_b})", "equal": "equal"}
        lines += [f"| {t.frame_index} | {t.J_A:.4f} | {t.J_B:.4f} | {_signed(t.dJ)} "
                  f"| {name[t.better]} |" for t in s.top]
    else:
        lines.append("No frame scored by both runs has a finite J.")
    return "\n".join(lines) + "\n"


def format_summaries(summaries: Iterable[CompareSummary], k: int = 5) -> list[str]:
    """Lines for the terminal, per pair of runs (in first-seen order): the totals over its
    sequences, then its ``k`` frames of largest |dJ| over all of them (``k`` at most each
    summary's top length; equal |dJ| in sequence order, then frame order)."""
    pairs: dict[tuple[str, str], list[CompareSummary]] = {}
    for s in summaries:
        pairs.setdefault((s.run_a, s.run_b), []).append(s)
    lines: list[str] = []
    for (a, b), group in pairs.items():
        n = sum(s.frames_compared for s in group)
        counted = [(s.mean_dJ, s.a_better + s.b_better + s.equal) for s in group]
        weight = sum(c for m, c in counted if not math.isnan(m))
        mean = (sum(m * c for m, c in counted if not math.isnan(m)) / weight
                if weight else math.nan)
        lines.append(f"{a} (A) vs {b} (B): {len(group)} sequence(s), {n} frame(s) compared, "
                     f"mean dJ = J_A - J_B {_signed(mean)}")
        lines.append(f"  A better on {sum(s.a_better for s in group)}, B better on "
                     f"{sum(s.b_better for s in group)}, equal on {sum(s.equal for s in group)}"
                     f"; scored by A only {sum(len(s.only_a) for s in group)}, by B only "
                     f"{sum(len(s.only_b) for s in group)} frame(s)")
        ranked = sorted(((t, i, s.sequence_id) for i, s in enumerate(group) for t in s.top),
                        key=lambda x: (-abs(x[0].dJ), x[1], x[0].frame_index))[:k]
        if ranked:
            width = max(len("sequence"), *(len(sid) for _, _, sid in ranked))
            lines.append(f"  {'sequence':<{width}}  {'frame':>5}  {'J_A':>6}  {'J_B':>6}  "
                         f"{'dJ':>7}  better")
            lines.extend(f"  {sid:<{width}}  {t.frame_index:>5}  {t.J_A:>6.3f}  {t.J_B:>6.3f}"
                         f"  {_signed(t.dJ):>7}  {t.better}" for t, _, sid in ranked)
    return lines


def disagreement_map(pred_a: np.ndarray, pred_b: np.ndarray, only_a: int,
                     only_b: int) -> np.ndarray:
    """A uint16 map of two label maps of one frame: ``only_a`` where A predicts foreground
    (any non-zero value) and B does not, ``only_b`` the other way round, 0 elsewhere
    (both or neither). Maps of different shapes are an IvosError."""
    a, b = np.asarray(pred_a), np.asarray(pred_b)
    if a.shape != b.shape or a.ndim != 2:
        raise IvosError(f"predictions of shapes {a.shape} and {b.shape} cannot be compared")
    fa, fb = a != 0, b != 0
    out = np.zeros(a.shape, dtype=np.uint16)
    out[fa & ~fb] = only_a
    out[fb & ~fa] = only_b
    return out
