"""The units of a run as the harness sees them: stable ids and seeds, how each unit is
taught (once, or once per object), which predictions it makes and so which sequences
several units share (and must be merged)."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from typing import Any


def unit_seed(run_seed: int, unit_id: str) -> int:
    """The seed of one unit: a hash of the run's seed and the unit id, in [0, 2**31)."""
    digest = hashlib.sha256(f"{run_seed}\0{unit_id}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


def unit_ids(units: Sequence[Any]) -> list[str]:
    """Stable, unique ids: the instance in hri, else the sequence (docs/runs.md)."""
    instances = [u.instance for u in units]
    seqs = [u.teach_sequence_id for u in units]
    ids = []
    for u in units:
        if u.instance is not None and instances.count(u.instance) == 1:
            ids.append(str(u.instance))
        elif seqs.count(u.teach_sequence_id) == 1:
            ids.append(str(u.teach_sequence_id))
        elif u.instance is not None:
            ids.append(f"{u.teach_sequence_id}/{u.instance}")
        else:
            first = min((int(o) for e in u.evaluations for o in e.object_ids), default=0)
            ids.append(f"{u.teach_sequence_id}/{first}")
    seen: dict[str, int] = {}
    out = []
    for i in ids:
        seen[i] = seen.get(i, 0) + 1
        out.append(i if seen[i] == 1 else f"{i}#{seen[i]}")
    return out


def taught_objects(unit: Any) -> list[int | None]:
    """How a unit is taught: ``[None]`` once for the whole unit, or, for a mask-given unit
    of several objects (``semi-supervised`` on a multi-object video), once per object id
    with that object's own mask (a segmenter segments one object)."""
    ids = sorted({int(o) for e in unit.evaluations for o in e.object_ids})
    if unit.masks_given and unit.instance is None and len(ids) > 1:
        return list(ids)
    return [None]


def prediction_labels_of(unit: Any) -> list[tuple[str, int]]:
    """(sequence_id, label) of every prediction a unit makes, in order."""
    out = []
    for obj in taught_objects(unit):
        for ev in unit.evaluations:
            ids = sorted(int(o) for o in ev.object_ids)
            if obj is None:
                out.append((ev.sequence_id, ids[0] if ids else 1))
            elif obj in ids:
                out.append((ev.sequence_id, obj))
    return out


def coverage(units: Sequence[Any]) -> dict[str, list[tuple[int, int]]]:
    """sequence_id -> (unit ordinal, label) of every prediction of it, in unit order; a
    sequence with more than one is merged (``ivos_bench.harness.merge``)."""
    out: dict[str, list[tuple[int, int]]] = {}
    for i, u in enumerate(units):
        for seq, label in prediction_labels_of(u):
            out.setdefault(seq, []).append((i, label))
    return out
