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


def format_summary(s: dict[str, Any]) -> str:
    """The readable form of :func:`summarize`'s result (what ``ivos-bench info`` prints)."""
    lines: list[str] = []
    t = s["totals"]
    lines.append(f"{s['index']}: {s['layout']} dataset {s['name']!r} "
                 f"(fingerprint {s['fingerprint'][:16]}), selection: {s['selection']}")
    lines.append(f"  {t['sequences']} sequences, {t['frames']} frames, "
                 f"{t['annotated_frames']} annotated")
    width = max([len(v) for key in GROUPS for v in s.get(key, {})] or [1])
    for key in GROUPS:
        if key not in s:
            continue
        lines.append(f"{key}:")
        for value, c in s[key].items():
            lines.append(f"  {value:<{width}}  {c['sequences']:>5} seq  {c['frames']:>7} frames"
                         f"  {c['annotated_frames']:>7} annotated")
    lines.append("objects: " + (", ".join(f"{n} {r}" for r, n in s["objects"].items()) or "none"))
    tr = s["trajectories"]
    lines.append(f"trajectories: {tr['sequences']} sequences, {tr['waypoint']} way-points, "
                 f"{tr['sample']} spline samples, {tr['recorded']} recorded rows")
    return "\n".join(lines)
