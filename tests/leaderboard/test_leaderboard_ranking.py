"""Ranking rules: never mixing datasets/protocols/fingerprints; deterministic ties."""

from __future__ import annotations

import random
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from ivos_bench.leaderboard.ranking import rank, rank_table
from ivos_bench.leaderboard.schema import DatasetRef, Entry, SegmenterRef
from ivos_bench.leaderboard.store import StoredEntry, entry_id, load_entries
from ivos_bench.resources import data_dir

BOARD = data_dir("leaderboard")


def make(name: str, scores: dict[str, dict[str, float]], *, dataset: str = "ivos",
         protocol: str = "hri", kind: str = "measured", fp: str | None = "aaaa0000") -> StoredEntry:
    entry = Entry(name=name, kind=kind, protocol=protocol,
                  dataset=DatasetRef(dataset, fp if kind == "measured" else None),
                  scores=scores, date="2026-12-15",
                  segmenter=SegmenterRef("x") if kind == "measured" else None,
                  package_version="0.1.0" if kind == "measured" else None)
    eid = entry_id(entry)
    return StoredEntry(eid, Path(f"{eid}.json"), entry)


def names(table_rows: object) -> list[str]:
    return [r.item.entry.name for r in table_rows]  # type: ignore[attr-defined]


def test_never_mixes_datasets_or_protocols() -> None:
    items = [make("A", {"scale": {"mIoU": 50}}),
             make("B", {"scale": {"mIoU": 60}}, dataset="other"),
             make("C", {"scale": {"mIoU": 70}}, protocol="semi-supervised")]
    tables = rank(items)
    assert [(t.dataset, t.protocol, names(t.rows)) for t in tables] == [
        ("ivos", "hri", ["A"]), ("ivos", "semi-supervised", ["C"]), ("other", "hri", ["B"])]


def test_fingerprints_split_measured_and_reported_join_each() -> None:
    items = [make("A", {"scale": {"mIoU": 50}}, fp="aaaa0000"),
             make("B", {"scale": {"mIoU": 60}}, fp="bbbb0000"),
             make("Paper", {"scale": {"mIoU": 55}}, kind="reported")]
    tables = rank(items)
    assert [(t.fingerprint, names(t.rows)) for t in tables] == [
        ("aaaa0000", ["Paper", "A"]), ("bbbb0000", ["B", "Paper"])]
    assert [r.item.entry.kind for r in tables[0].rows] == ["reported", "measured"]


def test_ties_share_a_rank_and_order_deterministically() -> None:
    items = [make("zeta", {"s": {"mIoU": 40}}), make("Alpha", {"s": {"mIoU": 40}}),
             make("paper", {"s": {"mIoU": 40}}, kind="reported"), make("top", {"s": {"mIoU": 90}}),
             make("low", {"s": {"mIoU": 10}})]
    for seed in range(5):
        shuffled = items[:]
        random.Random(seed).shuffle(shuffled)
        _, rows = rank_table(shuffled, "s", "hri")
        assert [(r.rank, r.item.entry.name) for r in rows] == [
            (1, "top"), (2, "Alpha"), (2, "zeta"), (2, "paper"), (5, "low")]


def test_metric_choice_missing_values_and_lower_is_better() -> None:
    items = [make("jf", {"val": {"J-Mean": 70, "F-Mean": 80}}, protocol="unsupervised"),
             make("both", {"val": {"J&F-Mean": 76}}, protocol="unsupervised"),
             make("fbms-only", {"val": {"F": 99}}, protocol="unsupervised")]
    metric, rows = rank_table(items, "val", "unsupervised")
    assert metric == "J&F-Mean"
    assert [(r.rank, r.item.entry.name, r.value) for r in rows] == [
        (1, "both", 76), (2, "jf", 75.0), (None, "fbms-only", None)]
    decays = [make("a", {"v": {"J-Decay": 5.0}}), make("b", {"v": {"J-Decay": 1.0}})]
    metric, rows = rank_table(decays, "v", "hri", metric="J-Decay")
    assert names(rows) == ["b", "a"]


def test_split_filter_and_shipped_tables() -> None:
    tables = rank(load_entries(BOARD), dataset="ivos", protocol="hri", split=["scale", "tasks"])
    assert [(t.split, t.metric, names(t.rows)[0]) for t in tables] == [
        ("scale", "mIoU", "MotAdapt-2"), ("tasks", "mIoU", "MotAdapt-2")]
    davis = rank(load_entries(BOARD), dataset="davis-2016")
    assert len(davis) == 1 and davis[0].metric == "J&F-Mean"
    # J&F derived as (J + F) / 2: 77.3, 75.3, 74.2, then LVO 74.0 before ARP 73.4
    assert names(davis[0].rows)[:5] == ["MotAdapt-2", "MotAdapt-1", "Baseline", "LVO", "ARP"]


@given(st.lists(st.tuples(st.sampled_from(["a", "b", "c", "d"]),
                          st.sampled_from([10.0, 20.0, 20.0, 30.0]),
                          st.sampled_from(["measured", "reported"])), min_size=1, max_size=8))
def test_ranks_are_competition_ranks_sorted_by_value(spec: list[tuple[str, float, str]]) -> None:
    items = [make(f"{n}{i}", {"s": {"mIoU": v}}, kind=k) for i, (n, v, k) in enumerate(spec)]
    _, rows = rank_table(items, "s", "hri")
    values = [r.value for r in rows]
    assert values == sorted(values, reverse=True)  # type: ignore[type-var]
    for row in rows:
        assert row.rank == values.index(row.value) + 1
    _, again = rank_table(list(reversed(items)), "s", "hri")
    assert [r.item.id for r in again] == [r.item.id for r in rows]
