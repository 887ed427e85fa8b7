"""The selection language every command shares: which sequences to work on.

A :class:`Selection` maps keys (:data:`KEYS`) to allowed values: a sequence is selected
when, for every key that is given, its value is one of the allowed ones (OR within a key,
AND across keys). ``split`` matches a sequence's own ``split`` column and any split it
belongs to in the ``splits`` table (a value ``SET:SPLIT`` names one split set, e.g.
``davis-2016:val``). ``sequence`` matches a sequence id exactly or, when the value ends
with ``/``, every id under that prefix. Pure data + pandas; no I/O.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

#: Selection keys, in the order commands list them.
KEYS = ("split", "setting", "transformation", "illumination", "category", "instance",
        "task", "actor", "sequence")

#: Keys that are plain columns of the sequences table (``split``/``sequence`` are special).
COLUMN_KEYS = ("setting", "transformation", "illumination", "category", "instance", "task",
               "actor")


def _as_tuple(value: str | Iterable[str] | None) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, str):
        return (value,)
    return tuple(str(v) for v in value)


@dataclass(frozen=True)
class Selection:
    """A typed selection. Empty tuples mean "no constraint on this key".

    ``splits_files`` are extra split-definition files or folders (docs/protocols.md)
    whose splits ``split`` may name besides those stored in the index.
    """

    split: tuple[str, ...] = ()
    setting: tuple[str, ...] = ()
    transformation: tuple[str, ...] = ()
    illumination: tuple[str, ...] = ()
    category: tuple[str, ...] = ()
    instance: tuple[str, ...] = ()
    task: tuple[str, ...] = ()
    actor: tuple[str, ...] = ()
    sequence: tuple[str, ...] = ()
    splits_files: tuple[str, ...] = field(default=())

    @classmethod
    def from_mapping(cls, values: Mapping[str, str | Iterable[str] | None]) -> Selection:
        """Build from keyword values (a str or iterable of str each); unknown keys: IvosError."""
        from ivos_bench.errors import IvosError

        allowed = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - allowed)
        if unknown:
            raise IvosError(f"unknown selection key(s) {', '.join(unknown)}; "
                            f"known: {', '.join(KEYS)}")
        return cls(**{k: _as_tuple(v) for k, v in values.items()})

    @classmethod
    def coerce(cls, value: Selection | Mapping[str, Any] | None) -> Selection:
        """``value`` as a Selection: None is everything, a mapping goes through
        :meth:`from_mapping`; anything else is an IvosError."""
        from ivos_bench.errors import IvosError

        if value is None:
            return cls()
        if isinstance(value, Selection):
            return value
        if isinstance(value, Mapping):
            return cls.from_mapping(value)
        raise IvosError(f"a selection is a Selection or a mapping of keywords, got {value!r}")

    def is_empty(self) -> bool:
        """True when nothing is constrained."""
        return not any(getattr(self, k) for k in KEYS)

    def merged(self, other: Selection) -> Selection:
        """Both constraints at once: per key, the intersection where both give values."""
        out: dict[str, Any] = {}
        for k in KEYS:
            a, b = getattr(self, k), getattr(other, k)
            out[k] = tuple(v for v in a if v in b) if a and b else (a or b)
            if a and b and not out[k]:
                out[k] = ("\0none",)  # contradictory: selects nothing
        out["splits_files"] = self.splits_files + other.splits_files
        return Selection(**out)

    def as_dict(self) -> dict[str, list[str]]:
        """The constrained keys only, as lists (for JSON, e.g. run.json)."""
        d = {k: list(getattr(self, k)) for k in KEYS if getattr(self, k)}
        if self.splits_files:
            d["splits_files"] = list(self.splits_files)
        return d

    def describe(self) -> str:
        """One line for messages: ``split=scale,rotation instance=bottle2`` or ``everything``."""
        parts = [f"{k}={','.join(getattr(self, k))}" for k in KEYS if getattr(self, k)]
        return " ".join(parts) if parts else "everything"


def sequence_mask(sequences: pd.DataFrame, selection: Selection,
                  splits: pd.DataFrame | None = None) -> pd.Series:
    """Boolean Series over ``sequences`` rows: which are selected.

    ``splits`` is a table with columns ``split_set, split, sequence_id`` (the index's
    splits table plus any user split files).
    """
    import pandas as pd

    keep = pd.Series(True, index=sequences.index)
    for key in COLUMN_KEYS:
        allowed = getattr(selection, key)
        if allowed:
            keep &= sequences[key].isin(list(allowed))
    if selection.split:
        in_split = sequences["split"].isin(list(selection.split))
        if splits is not None and len(splits):
            plain = splits["split"].isin(list(selection.split))
            qualified = (splits["split_set"] + ":" + splits["split"]).isin(list(selection.split))
            ids = set(splits.loc[plain | qualified, "sequence_id"])
            in_split |= sequences["sequence_id"].isin(ids)
        keep &= in_split
    if selection.sequence:
        exact = [s for s in selection.sequence if not s.endswith("/")]
        prefixes = tuple(s for s in selection.sequence if s.endswith("/"))
        seq_ids = sequences["sequence_id"]
        hit = seq_ids.isin(exact)
        if prefixes:
            hit |= seq_ids.map(lambda s: s.startswith(prefixes)).astype(bool)
        keep &= hit
    return keep
