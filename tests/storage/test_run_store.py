"""`run` with RUN_DIR (and the index) in a store, on fsspec's in-memory filesystem: the
same bytes as a run on the local disk, --force and --resume on the store, and the refusal
of an index that worker processes cannot open."""

from __future__ import annotations

import uuid
from pathlib import Path

import pytest
from digests import run_digest

from ivos_bench import run_folder as rf
from ivos_bench.errors import IvosError
from ivos_bench.harness import run_segmenter
from ivos_bench.storage import StorePath, as_path

pytest.importorskip("fsspec")

SPEC = "motion"  # as the local_run fixture runs it


def _memory(stem: str) -> str:
    return f"memory://{stem}-{uuid.uuid4().hex[:8]}"


def _download(uri: str, dest: Path) -> Path:
    where = as_path(uri)
    assert isinstance(where, StorePath)
    where.fs.get(where.path, str(dest), recursive=True)
    return dest


def test_run_dir_in_a_store_has_the_bytes_of_a_local_run(
        tiny_world: tuple[Path, Path], local_run: Path,
        tmp_path: Path) -> None:
    uri = _memory("run")
    result = run_segmenter(tiny_world[1], SPEC, "hri", uri, progress=False,
                           save_probabilities=True)
    assert result.ok and str(result.run_dir) == uri
    got = _download(uri, tmp_path / "got")
    assert run_digest(got) == run_digest(local_run)
    # the same files, bookkeeping included (staged probabilities dropped at the end)
    assert sorted(p.relative_to(got).as_posix() for p in got.rglob("*") if p.is_file()) == \
        sorted(p.relative_to(local_run).as_posix()
               for p in local_run.rglob("*") if p.is_file())
    run = rf.read_run_json(uri)
    local = rf.read_run_json(local_run)
    assert run["sequences"] == local["sequences"]  # frames counted without a listing each
    assert run["status"] == "complete"


def test_an_index_in_memory_is_run_in_process_and_refused_for_worker_processes(
        tiny_world: tuple[Path, Path], local_run: Path,
        tmp_path: Path) -> None:
    from ivos_bench.index.build import build_index

    index = _memory("index")
    build_index(tiny_world[0], index, progress=False)
    result = run_segmenter(index, SPEC, "hri", tmp_path / "run", progress=False,
                           save_probabilities=True)
    assert result.run["dataset"]["index_path"] == index
    assert run_digest(tmp_path / "run") == run_digest(local_run)
    with pytest.raises(IvosError, match="lives in the memory of this process") as exc:
        run_segmenter(index, SPEC, "hri", tmp_path / "run2", progress=False, workers=2)
    assert index in str(exc.value)
    assert not (tmp_path / "run2").exists()


def test_force_replaces_a_run_in_a_store_and_never_a_folder_that_is_not_one(
        tiny_world: tuple[Path, Path], local_run: Path,
        tmp_path: Path) -> None:
    uri = _memory("forced")
    stray = as_path(uri) / "notes.txt"
    stray.write_text("mine")
    with pytest.raises(IvosError, match="not a run"):
        run_segmenter(tiny_world[1], SPEC, "hri", uri, progress=False, force=True)
    assert stray.read_text() == "mine"
    stray.unlink()
    run_segmenter(tiny_world[1], "all-foreground", "hri", uri, progress=False)
    with pytest.raises(IvosError, match="exists and is not empty: use --resume"):
        run_segmenter(tiny_world[1], SPEC, "hri", uri, progress=False)
    stale = as_path(uri) / "predictions" / "stale.png"
    stale.write_bytes(b"old")
    result = run_segmenter(tiny_world[1], SPEC, "hri", uri, progress=False, force=True,
                           save_probabilities=True)
    assert result.ok and not stale.exists()
    assert run_digest(_download(uri, tmp_path / "got")) == run_digest(local_run)


def test_a_run_dir_in_a_store_is_never_read_from_the_storage_cache(
        tiny_world: tuple[Path, Path], tmp_path: Path) -> None:
    """--storage-cache keeps the first copy of each file it reads, right for a dataset;
    run.json changes, and a resume must read the one there now."""
    from ivos_bench import storage

    uri = _memory("cached")
    storage.configure(cache_dir=tmp_path / "cache")
    try:
        run_segmenter(tiny_world[1], "all-foreground", "hri", uri, progress=False)
        assert rf.read_run_json(uri)["segmenter"]["name"] == "all-foreground"  # now cached
        # another client, with no cache, replaces the run
        run_segmenter(tiny_world[1], SPEC, "hri", as_path(uri, cached=False),
                      progress=False, force=True)
        again = run_segmenter(tiny_world[1], SPEC, "hri", uri, progress=False, resume=True)
    finally:
        storage.configure(cache_dir="")
    assert again.ok and again.run["segmenter"]["name"] == SPEC
