"""Ranking rules: one table per (dataset, protocol, split), never mixing them.

- Entries are grouped by dataset name, protocol and split. Measured entries of the same
  dataset name but different fingerprints (different copies or versions of the data)
  are ranked in separate tables; reported entries (no fingerprint) appear in each table
  of their dataset name, and in a table of their own when no measured entry exists.
- The ranking metric of a table is the first of the protocol's preference list
  (:data:`PRIMARY`) that some entry has (``J&F-Mean`` counts as present when an entry
  gives J-Mean and F-Mean). Entries without it are listed last, unranked.
- Higher is better (lower for decays). Equal values share a rank (competition ranking:
  1, 1, 3); ties, and the order inside them, are broken by measured before reported,
  then name, then entry id, so the order is the same on every machine.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ivos_bench.leaderboard.store import StoredEntry
from ivos_bench.vocab import LOWER_IS_BETTER, SCORE_KEYS

#: Ranking metric preference per protocol (first one present wins).
PRIMARY: dict[str, tuple[str, ...]] = {
    "hri": ("mIoU", "J&F-Mean", "J-Mean", "F"),
    "unsupervised": ("J&F-Mean", "F", "mIoU", "J-Mean"),
    "semi-supervised": ("J&F-Mean", "mIoU", "J-Mean", "F"),
}
#: Column order of a table.
COLUMNS = SCORE_KEYS


@dataclass(frozen=True)
class Row:
    """One entry in one table: ``rank`` None when it lacks the ranking metric."""

    rank: int | None
    item: StoredEntry
    value: float | None


@dataclass(frozen=True)
class Table:
    """A ranking: one dataset (and fingerprint, None for reported-only), protocol, split."""

    dataset: str
    fingerprint: str | None
    protocol: str
    split: str
    metric: str
    columns: tuple[str, ...]
    rows: tuple[Row, ...]

    @property
    def key(self) -> str:
        """A stable id of the table (``ivos/hri/scale`` plus the fingerprint's start)."""
        fp = f"@{self.fingerprint[:12]}" if self.fingerprint else ""
        return f"{self.dataset}{fp}/{self.protocol}/{self.split}"


def _sort_key(item: StoredEntry) -> tuple[int, str, str]:
    return (0 if item.entry.kind == "measured" else 1, item.entry.name.casefold(), item.id)


def rank_table(items: Sequence[StoredEntry], split: str, protocol: str,
               metric: str | None = None) -> tuple[str, list[Row]]:
    """Rank ``items`` on ``split`` by ``metric`` (default: the protocol's preference)."""
    if metric is None:
        prefs = PRIMARY.get(protocol, ("J&F-Mean", "mIoU", "F"))
        metric = next((m for m in prefs if any(i.entry.score(split, m) is not None
                                                 for i in items)), prefs[0])
    sign = 1.0 if metric in LOWER_IS_BETTER else -1.0
    # rounded so that a derived (J + F) / 2 ties with an equal printed value
    scored = [(i, None if v is None else round(v, 9))
              for i, v in ((i, i.entry.score(split, metric)) for i in items)]
    with_value = sorted(((i, v) for i, v in scored if v is not None),
                        key=lambda iv: (sign * iv[1], *_sort_key(iv[0])))
    without = sorted((i for i, v in scored if v is None), key=_sort_key)
    rows: list[Row] = []
    for position, (item, value) in enumerate(with_value, start=1):
        shared = rows[-1].rank if rows and rows[-1].value == value else position
        rows.append(Row(shared, item, value))
    rows.extend(Row(None, item, None) for item in without)
    return metric, rows


def _matches(value: str, wanted: str | Sequence[str] | None) -> bool:
    if wanted is None:
        return True
    return value in ([wanted] if isinstance(wanted, str) else wanted)


def rank(items: Iterable[StoredEntry], *, dataset: str | Sequence[str] | None = None,
         protocol: str | Sequence[str] | None = None, split: str | Sequence[str] | None = None,
         metric: str | None = None) -> list[Table]:
    """All ranking tables of ``items`` (filtered by dataset name, protocol, split), sorted
    by dataset, fingerprint, protocol, split. See the module docstring for the rules."""
    selected = [i for i in items if _matches(i.entry.dataset.name, dataset)
                and _matches(i.entry.protocol, protocol)]
    groups: dict[tuple[str, str], list[StoredEntry]] = {}
    for item in selected:
        groups.setdefault((item.entry.dataset.name, item.entry.protocol), []).append(item)
    tables: list[Table] = []
    for (ds, proto), members in sorted(groups.items()):
        reported = [i for i in members if i.entry.dataset.fingerprint is None]
        fingerprints = sorted({i.entry.dataset.fingerprint for i in members
                               if i.entry.dataset.fingerprint is not None})
        variants: list[tuple[str | None, list[StoredEntry]]] = [
            (fp, [i for i in members if i.entry.dataset.fingerprint == fp] + reported)
            for fp in fingerprints] or [(None, reported)]
        for fp, group in variants:
            splits = sorted({s for i in group for s in i.entry.scores if _matches(s, split)})
            for sp in splits:
                in_split = [i for i in group if sp in i.entry.scores]
                used, rows = rank_table(in_split, sp, proto, metric)
                columns = tuple(c for c in COLUMNS
                                if any(r.item.entry.score(sp, c) is not None for r in rows))
                tables.append(Table(ds, fp, proto, sp, used, columns, tuple(rows)))
    return tables
