"""What ``ivos-bench info`` reports: counts of an index (or a selection of it)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ivos_bench.index.selection import Selection

if TYPE_CHECKING:
    from ivos_bench.index.api import Index

#: Sequence columns ``info`` breaks the counts down by.
GROUPS = ("setting", "split", "transformation", "illumination", "category", "task", "actor")


def summarize(idx: Index, selection: Selection | None = None) -> dict[str, Any]:
    """Counts for the selected sequences: totals, then per value of each of :data:`GROUPS`
    ``{value: {"sequences", "frames", "annotated_frames"}}`` (values that do not apply are
    left out), objects per role, and robot trajectories (sequences, way-points, samples,
    recorded rows). JSON-ready; keys sorted for stable output."""
    sel = selection or Selection()
    seqs = idx.sequences(sel)
    out: dict[str, Any] = {
        "index": str(idx.path), "name": idx.info.name, "layout": idx.info.layout,
        "fingerprint": idx.info.fingerprint, "selection": sel.describe(),
        "totals": {"sequences": len(seqs), "frames": int(seqs["num_frames"].sum()),
                   "annotated_frames": int(seqs["num_annotated"].sum())},
    }
    for key in GROUPS:
        groups: dict[str, dict[str, int]] = {}
        for value, part in seqs.groupby(seqs[key].astype(object).where(seqs[key].notna(), None),
                                        dropna=True, sort=True):
            groups[str(value)] = {"sequences": len(part), "frames": int(part["num_frames"].sum()),
                                  "annotated_frames": int(part["num_annotated"].sum())}
        if groups:
            out[key] = groups
    objs = idx.objects(sel)
    out["objects"] = {str(r): int(n) for r, n in objs["role"].fillna("none").value_counts()
                      .sort_index().items()}
    traj = idx.trajectories(sel)
    out["trajectories"] = {
        "sequences": int(traj["sequence_id"].nunique()),
        **{k: int((traj["kind"] == k).sum()) for k in ("waypoint", "sample", "recorded")},
    }
    return out
