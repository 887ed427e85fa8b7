"""Workers keep one open index per path and dataset fingerprint: a rebuilt index at the
same path is opened afresh, never served stale."""

from __future__ import annotations

from pathlib import Path

from harness_data import davis_dataset, release_dataset

from ivos_bench.harness.index_cache import clear_index_cache, open_index_cached, share_index
from ivos_bench.index.build import build_index


def test_the_cache_reopens_an_index_rebuilt_from_other_data(tmp_path: Path) -> None:
    davis_dataset(tmp_path / "davis")
    release_dataset(tmp_path / "release")
    index = tmp_path / "index"
    clear_index_cache()
    build_index(tmp_path / "davis", index, progress=False)
    first = open_index_cached(str(index))
    before = set(first.table("sequences")["sequence_id"])
    assert open_index_cached(index) is first  # same path, same data: one open index
    build_index(tmp_path / "release", index, force=True, progress=False)
    second = open_index_cached(str(index))
    assert second is not first
    assert second.info.fingerprint != first.info.fingerprint
    assert set(second.table("sequences")["sequence_id"]) != before
    clear_index_cache()


def test_a_shared_open_index_is_the_one_workers_get(tmp_path: Path) -> None:
    from ivos_bench import open_index

    davis_dataset(tmp_path / "davis")
    build_index(tmp_path / "davis", tmp_path / "index", progress=False)
    clear_index_cache()
    idx = open_index(tmp_path / "index")
    share_index(idx)
    assert open_index_cached(tmp_path / "index") is idx
    clear_index_cache()
